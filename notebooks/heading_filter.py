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
# # Heading: compass vs movement model vs Kalman filter
#
# The slides' *Angle Comparison*. In C4 the compass has Gaussian noise σ = 2° (and reads whole
# degrees); the movement model integrates the rotation the commands should produce, so it drifts
# with the 1.5 % motor noise. The agent's 3-state Kalman filter (``baselines/classical/heading.py``)
# fuses both. All errors are wrapped to [−180°, 180°), so a heading near ±180° is not a 360° error.

# %%
import matplotlib.pyplot as plt
import numpy as np
from _common import FAST, MAZE, MovementModel, budget, make_env, rms, run_traced, save, wrap_deg

from baselines.classical.control import MAX_POWER
from baselines.classical.heading import HeadingFilter

SEED = 0
trace = run_traced(MAZE, seed=SEED, max_cycles=900 if FAST else None)
t = trace["t"]
HEADINGS = {  # column: (label, style)
    "compass": ("compass", dict(color="tab:green", lw=0.8, alpha=0.7)),
    "model_deg": ("movement model", dict(color="tab:red", lw=1.0)),
    "est_deg": ("Kalman filter", dict(color="tab:blue", lw=1.2)),
}
errors = {key: trace.heading_error(key) for key in HEADINGS}
for key, (label, _) in HEADINGS.items():
    print(f"RMS heading error {label:<15} {rms(errors[key]):6.2f}°   max |error| {np.abs(errors[key]).max():6.2f}°")


def broken(a: np.ndarray) -> np.ndarray:
    """A wrapped angle series with NaN where it jumps across ±180°, so plots draw no vertical lines."""
    a = np.asarray(a, dtype=float).copy()
    a[1:][np.abs(np.diff(a)) > 180.0] = np.nan
    return a


# %%
fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
ax.plot(t, broken(trace["true_deg"]), color="black", lw=2.5, alpha=0.3, label="true")
for key, (label, style) in HEADINGS.items():
    ax.plot(t, broken(trace[key]), label=label, **style)
ax.set_ylabel("heading (degrees)")
ax.set_yticks(range(-180, 181, 90))
ax.set_title(f"Angle comparison — {MAZE}, seed {SEED}")
ax.legend(fontsize=8, loc="upper right", ncol=4)
ax.grid(alpha=0.3)
for key, (label, style) in HEADINGS.items():
    ax2.plot(t, errors[key], label=f"{label} (RMS {rms(errors[key]):.2f}°)", **style)
ax2.set_ylabel("error (degrees, wrapped)")
ax2.set_xlabel("cycle (50 ms)")
ax2.legend(fontsize=8, loc="upper left", ncol=3)
ax2.grid(alpha=0.3)
save(fig, "heading_vs_time")

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
for ax, (key, (label, style)) in zip(axes, HEADINGS.items()):
    e = errors[key]
    ax.hist(e, bins=40, color=style["color"], alpha=0.8)
    ax.axvline(0, color="black", lw=0.8)
    ax.set_title(f"{label}: RMS {rms(e):.2f}°, mean {e.mean():+.2f}°")
    ax.set_xlabel("heading error (degrees)")
axes[0].set_ylabel("cycles")
fig.suptitle("Heading error histograms")
fig.tight_layout()
save(fig, "heading_error_hist")

# %% [markdown]
# ## Heading west: the ±180° seam
# The longest stretch of the run with the robot facing west (|heading| > 135°). The compass flips
# between about +180° and −180° there; a plain difference sees 360° errors (grey), whereas the
# filter wraps its innovation and its state, so its error stays as small as anywhere else.

# %%
west = np.abs(trace["true_deg"]) > 135.0
edges = np.flatnonzero(np.diff(np.r_[0, west.astype(int), 0]))
starts, ends = edges[::2], edges[1::2]
if len(starts):
    k = int(np.argmax(ends - starts))
    first, last = int(starts[k]), int(ends[k]) - 1
    print(f"longest westward stretch: cycles {first}–{last} ({last - first + 1} cycles)")
else:  # a short run may never face west: show the cycles around its most westward heading
    first = last = int(np.argmax(np.abs(trace["true_deg"])))
    print(f"the robot never faced west; most westward heading {trace['true_deg'][first]:.1f}° at cycle {first}")
window = slice(max(0, first - 30), min(len(t), last + 31))
west_rms = {key: rms(errors[key][first : last + 1]) for key in HEADINGS}
print("RMS heading error there: " + ", ".join(f"{HEADINGS[k][0]} {v:.2f}°" for k, v in west_rms.items()))
fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
# Drawn in [0°, 360°): west (±180°) is continuous there, the seam moves to east.
ax.plot(t[window], broken(trace["true_deg"][window] % 360), color="black", lw=2.5, alpha=0.3, label="true")
for key, (label, style) in HEADINGS.items():
    marker = ".-" if key == "compass" else "-"
    ax.plot(t[window], broken(trace[key][window] % 360), marker, ms=3, label=label, **style)
ax.set_ylabel("heading mod 360 (degrees)")
ax.set_title("Heading near ±180° (robot facing west), drawn in [0°, 360°)")
ax.legend(fontsize=8, ncol=4)
ax.grid(alpha=0.3)
naive = trace["compass"][window] - trace["true_deg"][window]
ax2.plot(t[window], naive, color="0.6", label="compass − true, not wrapped")
ax2.plot(t[window], errors["compass"][window], color="tab:green", label="compass error, wrapped")
ax2.plot(t[window], errors["est_deg"][window], color="tab:blue", label="Kalman error, wrapped")
ax2.set_ylabel("error (degrees)")
ax2.set_xlabel("cycle (50 ms)")
ax2.legend(fontsize=8)
ax2.grid(alpha=0.3)
save(fig, "heading_west")

# %% [markdown]
# ## A scripted spin
# Constant opposite wheel commands (here ±0.5 of full power: about 8.6° per cycle) turn the robot
# on the spot through ±180° several times. The filter and the movement model are run exactly as
# the agent runs them: predict with the command sent, then update with the compass.

# %%
SPIN_CYCLES = budget(300, 120)
env = make_env(MAZE)
obs, info = env.reset(seed=SEED)
command = np.array([-0.5, 0.5, -1.0], dtype=np.float32)
left, right = float(command[0]) * MAX_POWER, float(command[1]) * MAX_POWER
kalman, model = HeadingFilter(), MovementModel(float(obs["compass"][0]))
kalman.reset(np.radians(float(obs["compass"][0])))
spin = [(info["pose"][2], float(obs["compass"][0]), np.degrees(kalman.theta), np.degrees(model.theta))]
for _ in range(SPIN_CYCLES):
    theta_old = np.degrees(kalman.theta)
    obs, _, _, _, info = env.step(command)
    kalman.predict(left, right)
    kalman.update(float(obs["compass"][0]))
    model.step(left, right, theta_old, bool(obs["collision"]))
    spin.append((info["pose"][2], float(obs["compass"][0]), np.degrees(kalman.theta), np.degrees(model.theta)))
env.close()
spin = wrap_deg(np.array(spin))
spin_t = np.arange(len(spin))
spin_err = {name: wrap_deg(spin[:, k] - spin[:, 0]) for k, name in ((1, "compass"), (2, "Kalman"), (3, "model"))}
for name, e in spin_err.items():
    print(f"spin: RMS heading error {name:<8} {rms(e):6.2f}°")

fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
ax.plot(spin_t, broken(spin[:, 0]), color="black", lw=2.5, alpha=0.3, label="true")
ax.plot(spin_t, spin[:, 1], ".", color="tab:green", ms=3, label="compass")
ax.plot(spin_t, broken(spin[:, 3]), color="tab:red", lw=1, label="movement model")
ax.plot(spin_t, broken(spin[:, 2]), color="tab:blue", lw=1.2, label="Kalman filter")
ax.set_yticks(range(-180, 181, 90))
ax.set_ylabel("heading (degrees)")
ax.set_title("Scripted spin on the spot: wrapping through ±180°")
ax.legend(fontsize=8, ncol=4, loc="upper right")
ax.grid(alpha=0.3)
colors = {"compass": "tab:green", "Kalman": "tab:blue", "model": "tab:red"}
for name, e in spin_err.items():
    ax2.plot(spin_t, e, color=colors[name], label=f"{name} (RMS {rms(e):.2f}°)")
ax2.set_ylabel("error (degrees, wrapped)")
ax2.set_xlabel("cycle (50 ms)")
ax2.legend(fontsize=8, ncol=3)
ax2.grid(alpha=0.3)
save(fig, "heading_spin")
