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
# # Position: GPS vs movement model vs recalibration
#
# The slides' *Position Comparison*: a seeded noisy C4 run of the classical agent in the RMI 2024/25
# C4 lab with the GPS switched on **for ground truth only** (the agent never reads it). We compare,
# relative to the start (the agent's frame):
#
# * **true** — the simulator's pose minus the start pose;
# * **GPS** — GPS minus its first reading (C4 has no GPS noise, but readings are rounded to 0.1, so
#   the difference is off by up to ±0.1: one rounding at the start, one now);
# * **movement model** — dead reckoning from the commands only, heading integrated from them too;
# * **odometry, no recalibration** — the same movement model but with the agent's Kalman-filtered
#   heading (what the agent would have without its IR recalibration);
# * **agent** — the agent's own estimate: filtered heading + IR recalibration (``pose_estimate``).
#
# The last three are all driven by the very commands the agent sent in this run (see
# ``notebooks/_common.py``). ``CIBERRATO_NB_FAST=1`` shortens everything.

# %%
import matplotlib.pyplot as plt
import numpy as np
from _common import FAST, MAZE, budget, draw_walls, rms, run_traced, save

from ciberrato_gym.mazesets import NAMED_C4

SEED = 0
trace = run_traced(MAZE, seed=SEED, max_cycles=600 if FAST else None)
t = trace["t"]
print(f"{MAZE}, seed {SEED}: {len(t) - 1} cycles, finished={trace.terminated}, collisions={trace.info['collisions']}")

# %%
ESTIMATES = {  # prefix: (label, style)
    "gps": ("GPS − first reading", dict(color="tab:green", lw=1.0, alpha=0.8)),
    "model": ("movement model (heading from commands)", dict(color="tab:red", lw=1.0)),
    "odo": ("odometry, Kalman heading, no recalibration", dict(color="tab:orange", lw=1.0)),
    "est": ("agent: Kalman heading + IR recalibration", dict(color="tab:blue", lw=1.2, ls="--")),
}

fig, axes = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
for ax, axis in zip(axes, "xy"):
    ax.plot(t, trace[f"true_{axis}"], color="black", lw=2.2, alpha=0.35, label="true")
    for prefix, (label, style) in ESTIMATES.items():
        ax.plot(t, trace[f"{prefix}_{axis}"], label=label, **style)
    ax.set_ylabel(f"{axis} relative to start (units)")
    ax.grid(alpha=0.3)
axes[0].set_title(f"Position comparison — {MAZE}, seed {SEED}")
axes[0].legend(loc="best", fontsize=8)
axes[1].set_xlabel("cycle (50 ms)")
save(fig, "position_xy")

# %% [markdown]
# ## Trajectories over the maze
# The same estimates drawn in the plane (walls shifted to the start frame).

# %%
fig, ax = plt.subplots(figsize=(11, 6))
draw_walls(ax, trace.lab, trace.start[:2])
ax.plot(trace["true_x"], trace["true_y"], color="black", lw=3, alpha=0.3, label="true")
for prefix, (label, style) in ESTIMATES.items():
    if prefix != "gps":
        ax.plot(trace[f"{prefix}_x"], trace[f"{prefix}_y"], label=label, **style)
ax.plot(0, 0, "k*", ms=12, label="start")
ax.set_xlabel("x relative to start (units)")
ax.set_ylabel("y relative to start (units)")
ax.set_title("Trajectories: truth vs estimates")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
save(fig, "position_trajectories")

# %% [markdown]
# ## Errors and the recalibration events
# A recalibration moves the agent's estimate by more than its odometric increment: the
# difference between the agent's step and the (identically driven) odometry's step is the IR
# correction applied that cycle.

# %%
errors = {prefix: trace.position_error(prefix) for prefix in ESTIMATES}
step = np.hypot(*(np.diff(trace[f"est_{a}"]) - np.diff(trace[f"odo_{a}"]) for a in "xy"))
corrections = np.flatnonzero(step > 1e-9) + 1

fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True, height_ratios=(2, 1))
for prefix, (label, style) in ESTIMATES.items():
    thin = dict(style, lw=0.6, alpha=0.5) if prefix == "gps" else style  # GPS error is rounding noise
    ax.plot(t, errors[prefix], label=f"{label} (RMS {rms(errors[prefix]):.3f})", **thin)
ax.set_yscale("log")
ax.set_ylim(1e-3, None)
ax.set_ylabel("position error (units, log)")
ax.set_title("Position error against the truth", pad=58)
ax.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2)
ax.grid(alpha=0.3, which="both")
ax2.vlines(t[corrections], 0, step[corrections - 1], color="tab:blue")
ax2.set_ylabel("IR correction (units)")
ax2.set_xlabel("cycle (50 ms)")
ax2.set_title(f"{len(corrections)} recalibrations")
ax2.grid(alpha=0.3)
save(fig, "position_error")

print("RMS / max / final position error (units):")
for prefix, (label, _) in ESTIMATES.items():
    e = errors[prefix]
    print(f"  {label:<45} {rms(e):.3f} / {e.max():.3f} / {e[-1]:.3f}")

# %% [markdown]
# ## Effect of recalibration over several mazes and seeds
# RMS position error of the odometry without recalibration vs the agent's recalibrated estimate,
# for full runs of the six named C4 mazes.

# %%
mazes = NAMED_C4[:1] if FAST else NAMED_C4
seeds = range(budget(3, 1))
rows = []
for maze in mazes:
    for seed in seeds:
        tr = run_traced(maze, seed=seed, max_cycles=300 if FAST else None)
        rows.append((maze, seed, rms(tr.position_error("odo")), rms(tr.position_error("est")), len(tr["t"]) - 1))
        print(f"{maze:<12} seed {seed}: no recal {rows[-1][2]:.3f}, recal {rows[-1][3]:.3f} ({rows[-1][4]} cycles)")
without = np.array([r[2] for r in rows])
with_ = np.array([r[3] for r in rows])
print(f"mean RMS error: without recalibration {without.mean():.3f}, with {with_.mean():.3f} units")

fig, ax = plt.subplots(figsize=(9, 4))
x = np.arange(len(rows))
ax.bar(x - 0.2, without, 0.4, color="tab:orange", label="odometry, no recalibration")
ax.bar(x + 0.2, with_, 0.4, color="tab:blue", label="agent, IR recalibration")
ax.set_xticks(x, [f"{m}\nseed {s}" for m, s, *_ in rows], fontsize=7, rotation=90 if len(rows) > 6 else 0)
ax.set_ylabel("RMS position error (units)")
ax.set_title("Recalibration keeps the position error near GPS resolution")
ax.legend()
ax.grid(alpha=0.3, axis="y")
save(fig, "recalibration_effect")
