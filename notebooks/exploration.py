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
# # Exploration, mapping and planning
#
# The classical agent votes each cell side wall/open from the IR sensors, goes breadth-first to
# the nearest cell that still has something to learn (the *frontier*: a side unknown, or never
# visited while targets are missing), returns home when time runs short or nothing is left, and
# plans the shortest closed tour over the targets it found. Here we watch the map being built,
# score it officially as it grows, and show a rendered env frame with the agent's estimated pose
# (the hollow "ghost").

# %%
import matplotlib.pyplot as plt
import numpy as np
from _common import FAST, MAZE, draw_walls, official_scores, run_traced, save, snapshot
from matplotlib.collections import LineCollection
from matplotlib.patches import Rectangle

from baselines.classical.mapping import DIRS, OPEN, WALL

SEED = 0
EVERY = 25  # cycles between map snapshots
FRAME_AT = 300  # cycle of the mid-run rendered frame
MAX_CYCLES = 500 if FAST else None
snapshots, frames = [], {}


def record(t, env, agent, obs, info):
    if t % EVERY == 0 or agent.phase.value == "done":
        snapshots.append(snapshot(agent))
    if t in (FRAME_AT, MAX_CYCLES) or agent.phase.value == "done":  # "end" is overwritten until the last cycle
        frames["mid" if t == FRAME_AT else "end"] = (t, env.unwrapped.render())


trace = run_traced(MAZE, seed=SEED, max_cycles=MAX_CYCLES, render_mode="rgb_array", ghost=True, on_step=record)
print(f"{MAZE}, seed {SEED}: {len(trace['t']) - 1} cycles, {len(snapshots)} snapshots, finished={trace.terminated}")


# %%
def centres(cells):
    return np.array([(2.0 * i, 2.0 * j) for i, j in cells])


def draw_snapshot(ax, snap, show_plan=False):
    """The agent's map over the true maze (light grey), in the agent's frame (start = (0, 0))."""
    draw_walls(ax, trace.lab, trace.start[:2], color="0.85")
    m = snap.map
    cells = m.reachable() | m.visited
    for i, j in m.visited:
        ax.add_patch(Rectangle((2 * i - 1, 2 * j - 1), 2, 2, color="#cfe3f7", alpha=0.6, lw=0))
    for i, j in snap.frontier():
        ax.add_patch(Rectangle((2 * i - 0.8, 2 * j - 0.8), 1.6, 1.6, fill=False, ec="tab:orange", lw=1.5, hatch="//"))
    walls, opens = [], []
    for i, j in cells:
        for d, (dx, dy) in enumerate(DIRS):
            state = m.side((i, j), d)
            mx, my = 2 * i + dx, 2 * j + dy  # middle of the side
            segment = [(mx - dy, my - dx), (mx + dy, my + dx)]
            if state == WALL:
                walls.append(segment)
            elif state == OPEN:
                opens.append(segment)
    ax.add_collection(LineCollection(walls, colors="black", linewidths=2.5))
    ax.add_collection(LineCollection(opens, colors="tab:green", linewidths=0.8, linestyles=":"))
    for k, (i, j) in snap.targets.items():  # grey: located from beacon bearings, not yet seen on the ground
        color = "#8a5a00" if k in m.targets else "0.5"
        ax.text(2 * i + 0.55, 2 * j + 0.45, f"T{k}", color=color, fontsize=8, weight="bold")
    if show_plan and len(snap.plan) > 1:
        p = centres(snap.plan) + 0.15
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:purple", lw=2, label=f"planned tour ({len(snap.plan) - 1} moves)")
    if snap.route:
        r = centres([snap.cell, *snap.route])
        ax.plot(r[:, 0], r[:, 1], "-o", color="tab:blue", ms=3, lw=1.5, label="current route")
    x, y, deg = snap.pose
    ax.plot(x, y, "o", color="tab:red", ms=7, label="agent's estimate")
    ax.arrow(x, y, 0.8 * np.cos(np.radians(deg)), 0.8 * np.sin(np.radians(deg)), color="tab:red", width=0.06)
    ax.set_title(f"cycle {snap.time} ({snap.phase}): {len(m.visited)} cells visited, {len(m.targets)} targets found")
    ax.set_xticks([])
    ax.set_yticks([])


# %%
n_targets = trace.agent.n_targets
picks = sorted({snapshots[int(round(f * (len(snapshots) - 1)))].time for f in (0.1, 0.3, 0.6, 1.0)})
chosen = [s for s in snapshots if s.time in picks]
fig, axes = plt.subplots(2, 2, figsize=(14, 7.5))
for ax, snap in zip(axes.flat, chosen):
    draw_snapshot(ax, snap)
for ax in axes.flat[len(chosen) :]:
    ax.axis("off")
handles = [
    Rectangle((0, 0), 1, 1, color="#cfe3f7", label="visited cell"),
    Rectangle((0, 0), 1, 1, fill=False, ec="tab:orange", hatch="//", label="BFS frontier"),
    plt.Line2D([], [], color="black", lw=2.5, label="wall (voted)"),
    plt.Line2D([], [], color="tab:green", ls=":", label="open (voted)"),
    plt.Line2D([], [], color="tab:blue", marker="o", ms=3, label="current route"),
    plt.Line2D([], [], color="tab:red", marker="o", ls="", label="agent's estimate"),
]
fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=9)
fig.suptitle(f"The map as it is built — {MAZE}, seed {SEED} (true maze in light grey)")
fig.tight_layout(rect=(0, 0.04, 1, 0.97))
save(fig, "exploration_snapshots")

# %% [markdown]
# ## The official scores as the map grows
# Every snapshot's map text and tour scored against the reference ``planning.out``.

# %%
scores = [official_scores(trace, s) for s in snapshots]
times = [s.time for s in snapshots]
final = official_scores(trace)
fig, ax = plt.subplots(figsize=(10, 3.8))
ax.plot(times, [s["map_score"] for s in scores], "-", color="tab:blue", label="map score")
ax.axhline(final["map_max"], color="tab:blue", ls=":", label=f"map max ({final['map_max']})")
ax.set_xlabel("cycle (50 ms)")
ax.set_ylabel("map score")
ax2 = ax.twinx()
ax2.plot(times, [s["path_score"] for s in scores], "-", color="tab:purple", label="path score")
found = [len(s.map.targets) / n_targets for s in snapshots]
ax2.plot(times, found, "--", color="#c08000", label="targets found on the ground")
ax2.set_ylim(-0.05, 1.05)
ax2.set_ylabel("path score / fraction of targets")
lines = ax.get_legend_handles_labels(), ax2.get_legend_handles_labels()
ax.legend(lines[0][0] + lines[1][0], lines[0][1] + lines[1][1], loc="lower right", fontsize=8)
ax.set_title("Official scores of the agent's map and tour during the run")
ax.grid(alpha=0.3)
save(fig, "exploration_scores")
print(f"final: map {final['map_score']:g}/{final['map_max']}, path score {final['path_score']:.3f}", end="")
print(f" ({final['path_error']})" if final["path_error"] else "")

# %% [markdown]
# ## Final map and planned tour

# %%
final_snap = snapshot(trace.agent)
fig, ax = plt.subplots(figsize=(12, 6.5))
draw_snapshot(ax, final_snap, show_plan=True)
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
ax.set_title(f"Final map and tour: map {final['map_score']:g}/{final['map_max']}, path score {final['path_score']:.3f}")
save(fig, "exploration_final")
print(trace.agent.map_text())
print(trace.agent.path_text())

# %% [markdown]
# ## The env's own rendering, with the agent's ghost
# ``env.render()`` (``rgb_array``): walls, targets and beacons with their ids, IR rays, the trail
# and, hollow, the agent's estimated pose set with ``env.unwrapped.set_ghost``.

# %%
fig, axes = plt.subplots(1, len(frames), figsize=(8 * len(frames), 4.5), squeeze=False)
for ax, (t, frame) in zip(axes[0], sorted(frames.values(), key=lambda tf: tf[0])):
    ax.imshow(frame)
    ax.set_title(f"env.render() at cycle {t}")
    ax.axis("off")
fig.suptitle("Blue: the robot (IR rays in red, trail in light blue); magenta ring: the agent's estimated pose")
fig.tight_layout()
save(fig, "exploration_frame")
