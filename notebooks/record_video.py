# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Recording a video of the classical agent
#
# ``gymnasium.wrappers.RecordVideo`` around the C4 env (``render_mode="rgb_array"``) records one
# episode of the classical agent, with the agent's estimated pose drawn as the hollow ghost. The
# wrapper needs ``moviepy`` (``pip install moviepy``); without it this notebook writes the frames
# to an animated GIF with Pillow instead. Either way it also saves a strip of stills as a PNG.
#
# Note: the wrapper renders inside ``env.step``, before the agent has seen that cycle's measures,
# so the ghost in the video lags the robot by one cycle (at most 0.15 units).
#
# The recorder keeps every frame of an episode in memory until it ends (688 × 352 × 3 bytes per
# cycle: about 1.8 GB for a 2500-cycle run).

# %%
import importlib.util

import matplotlib.pyplot as plt
from _common import FAST, FIGURES, MAZE, run_traced, save
from gymnasium.wrappers import RecordVideo
from PIL import Image

SEED = 0
MAX_CYCLES = 200 if FAST else None
VIDEO_DIR = FIGURES / "video"
HAVE_MOVIEPY = importlib.util.find_spec("moviepy") is not None
GIF_EVERY = 2 if FAST else 6  # GIF fallback: keep every n-th frame, played at twice real time
STILL_EVERY = 50
stills, gif_frames = {}, []


def grab(t, env, agent, obs, info):
    """Keep stills (and, without moviepy, GIF frames) of what the env renders after the agent acted."""
    if t % STILL_EVERY == 0 or (not HAVE_MOVIEPY and t % GIF_EVERY == 0):
        frame = env.unwrapped.render()
        if t % STILL_EVERY == 0:
            stills[t] = frame
        if not HAVE_MOVIEPY and t % GIF_EVERY == 0:
            gif_frames.append(Image.fromarray(frame).quantize(colors=64))


def recorder(env):
    if not HAVE_MOVIEPY:
        return env
    fps = None if FAST else 2 * env.metadata["render_fps"]  # the full run at twice real time
    return RecordVideo(env, str(VIDEO_DIR), episode_trigger=lambda e: True, name_prefix="classical-c4", fps=fps)


trace = run_traced(MAZE, seed=SEED, max_cycles=MAX_CYCLES, render_mode="rgb_array", wrap=recorder, ghost=True,
                   on_step=grab)  # fmt: skip
print(f"{len(trace['t']) - 1} cycles, finished={trace.terminated}")
if HAVE_MOVIEPY:
    videos = sorted(VIDEO_DIR.glob("classical-c4*.mp4"))
    print("RecordVideo wrote", *(f"{v.name} ({v.stat().st_size // 1024} kB)" for v in videos))
else:
    print("moviepy is not installed: RecordVideo cannot encode, writing an animated GIF with Pillow instead")
    FIGURES.mkdir(parents=True, exist_ok=True)
    gif = FIGURES / "classical-c4.gif"
    duration = GIF_EVERY * 25  # ms per kept frame: 50 ms cycles played at twice real time
    gif_frames[0].save(gif, save_all=True, append_images=gif_frames[1:], duration=duration, loop=0)
    print(f"wrote {gif.name} ({gif.stat().st_size // 1024} kB, {len(gif_frames)} frames)")

# %%
times = sorted(stills)
picks = [times[round(k * (len(times) - 1) / 3)] for k in range(4)] if len(times) >= 4 else times
fig, axes = plt.subplots(2, 2, figsize=(14, 7.4))
for ax, t in zip(axes.flat, picks):
    ax.imshow(stills[t])
    ax.set_title(f"cycle {t}")
    ax.axis("off")
for ax in axes.flat[len(picks) :]:
    ax.axis("off")
fig.suptitle("Frames of the recorded episode (blue: robot, IR rays in red; magenta ring: the agent's estimate)")
fig.tight_layout()
save(fig, "video_stills")
