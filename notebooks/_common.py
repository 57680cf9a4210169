"""Helpers shared by the notebooks: budgets, figure output, and one traced run of the classical agent.

``run_traced`` drives ``ClassicalAgent`` in a GPS-enabled env (GPS is ground truth only: the agent
never reads it) and records, every cycle, the true pose, the GPS, the agent's own estimate and two
movement-model estimates run side by side from the very commands the agent sent:

* ``odo_*``: odometry with the agent's Kalman-filtered heading but *without* IR recalibration;
* ``model_*``: the pure movement model, heading integrated from the commands too (no compass).

Positions are relative to the start (the agent's frame); angles are degrees in (−180, 180].
``CIBERRATO_NB_FAST=1`` (the tests) asks for small budgets; ``CIBERRATO_NB_FIGURES`` overrides the
figure folder (default ``notebooks/figures``).
"""

from __future__ import annotations

import copy
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

NOTEBOOKS = Path(__file__).resolve().parent
ROOT = NOTEBOOKS.parent
if str(ROOT) not in sys.path:  # ``baselines`` is importable from a checkout even if not installed
    sys.path.insert(0, str(ROOT))

import ciberrato_gym  # noqa: E402, F401 - registers the envs
from baselines.classical.agent import ClassicalAgent  # noqa: E402
from baselines.classical.control import MAX_POWER  # noqa: E402
from baselines.classical.exploration import worth_visiting  # noqa: E402
from baselines.classical.mapping import MazeMap  # noqa: E402
from baselines.classical.odometry import Odometry  # noqa: E402
from ciberrato_gym.mazesets import default_params  # noqa: E402
from ciberrato_gym.formats import Lab, parse_lab  # noqa: E402
from ciberrato_gym.mazegen import grid_for, named_mazes  # noqa: E402

FAST = os.environ.get("CIBERRATO_NB_FAST") == "1"
FIGURES = Path(os.environ.get("CIBERRATO_NB_FIGURES") or NOTEBOOKS / "figures")
MAZE = "rmi-2425-C4"


def budget(full: int, fast: int) -> int:
    """``fast`` under ``CIBERRATO_NB_FAST=1``, else ``full``."""
    return fast if FAST else full


def save(fig: Any, name: str) -> Path:
    """Save a matplotlib figure as ``FIGURES/name.png`` and return the path."""
    FIGURES.mkdir(parents=True, exist_ok=True)
    path = FIGURES / f"{name}.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path


def wrap_deg(a: Any) -> np.ndarray:
    """Angles in degrees wrapped to [−180, 180)."""
    return (np.asarray(a, dtype=float) + 180.0) % 360.0 - 180.0


def rms(a: Any) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def lab_path(maze: str | Path = MAZE) -> Path:
    """A named maze (``rmi-2425-C4``, ``seed-1`` …) or a lab file."""
    names = named_mazes()
    return names[maze] if maze in names else Path(maze)


def make_env(maze: str | Path = MAZE, render_mode: str | None = None, **kwargs: Any) -> gym.Env:
    """The C4 env exactly as ``baselines.classical.run`` builds it, with the GPS switched on."""
    lab = lab_path(maze)
    return gym.make(
        "ciberrato_gym:CiberRato-v0",
        lab=lab,
        grid=grid_for(lab),
        params=default_params(lab),
        leds=("end",),
        gps=True,
        render_mode=render_mode,
        ir_angles=ClassicalAgent.ir_angles,
        **kwargs,
    )


class MovementModel:
    """Dead reckoning from the commands: position with a given heading, and the model's own heading."""

    def __init__(self, theta0_deg: float) -> None:
        self.odometry = Odometry()  # driven by the heading it is given (the agent's filtered one)
        self.model = Odometry()  # driven by its own integrated heading
        self.theta = math.radians(theta0_deg)

    def step(self, left: float, right: float, theta_old_deg: float, collided: bool) -> None:
        self.odometry.step(left, right, math.radians(theta_old_deg), collided)
        self.model.step(left, right, self.theta, collided)
        self.theta += self.model.motors.rotation  # wheel base 1: rotation = outR − outL (collisions keep it)


@dataclass
class Snapshot:
    """The agent's map and intentions at one cycle (a deep copy of the map)."""

    time: int
    map: MazeMap
    cell: tuple[int, int]
    route: list[tuple[int, int]]
    plan: list[tuple[int, int]]
    phase: str
    pose: tuple[float, float, float]
    targets: dict[int, tuple[int, int]]  # found on the ground or located from beacon bearings
    n_targets: int | None

    def frontier(self) -> list[tuple[int, int]]:
        """Cells reachable from the agent's cell that the agent's BFS still finds worth exploring."""
        m = self.map
        need_visits = self.n_targets is None or len(self.targets) < self.n_targets
        unconfirmed = frozenset(c for k, c in self.targets.items() if k not in m.targets)
        return [c for c in m.reachable(self.cell) if worth_visiting(m, c, need_visits, unconfirmed)]


def snapshot(agent: ClassicalAgent) -> Snapshot:
    return Snapshot(
        agent.time, copy.deepcopy(agent.map), agent.cell, list(agent.route), list(agent.plan), agent.phase.value,
        agent.pose_estimate, dict(agent.targets()), agent.n_targets,
    )  # fmt: skip


@dataclass
class Trace:
    """Per-cycle arrays of one run (index = cycle) plus the agent, the lab and the final info."""

    maze: Path
    seed: int
    lab: Lab
    agent: ClassicalAgent
    start: tuple[float, float, float]  # true start pose (world)
    info: dict[str, Any]
    terminated: bool
    data: dict[str, np.ndarray] = field(default_factory=dict)
    reference: str | None = None  # planning.out text, computed on first use

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]

    def position_error(self, prefix: str) -> np.ndarray:
        """Euclidean error of ``prefix``_x/_y (``est``, ``odo``, ``model``, ``gps``) against the truth."""
        return np.hypot(self[f"{prefix}_x"] - self["true_x"], self[f"{prefix}_y"] - self["true_y"])

    def heading_error(self, key: str) -> np.ndarray:
        """Wrapped error of a heading column (``compass``, ``est_deg``, ``model_deg``) against the truth."""
        return wrap_deg(self[key] - self["true_deg"])


StepHook = Callable[[int, gym.Env, ClassicalAgent, dict, dict], None]


def run_traced(
    maze: str | Path = MAZE,
    seed: int = 0,
    max_cycles: int | None = None,
    render_mode: str | None = None,
    wrap: Callable[[gym.Env], gym.Env] | None = None,
    on_step: StepHook | None = None,
    ghost: bool = False,
) -> Trace:
    """One seeded noisy C4 episode of the classical agent with everything recorded each cycle.

    ``wrap`` wraps the env (e.g. ``RecordVideo``); ``on_step(t, env, agent, obs, info)`` runs after
    the agent has acted on cycle t's observation (e.g. to take snapshots); ``ghost`` draws the
    agent's estimate (moved to world coordinates) in the rendered frames.
    """
    lab = lab_path(maze)
    env = make_env(lab, render_mode=render_mode)
    if wrap is not None:
        env = wrap(env)
    parsed = parse_lab(lab)
    agent = ClassicalAgent()
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed, n_targets=len(parsed.targets))
    x0, y0, _ = start = info["pose"]
    gps0 = obs["gps"].astype(float)
    rows: list[tuple[float, ...]] = []
    shadow = MovementModel(float(obs["compass"][0]))
    command = (0.0, 0.0)
    terminated = truncated = False
    t = 0
    while True:
        heading_before = agent.heading_estimate
        if t > 0:
            shadow.step(*command, heading_before, bool(obs["collision"]))
        action = agent.act(obs)
        command = (float(action[0]) * MAX_POWER, float(action[1]) * MAX_POWER)
        ex, ey, edeg = agent.pose_estimate
        x, y, deg = info["pose"]
        gx, gy = obs["gps"].astype(float) - gps0
        rows.append(
            (
                t, x - x0, y - y0, deg, gx, gy, float(obs["compass"][0]), ex, ey, edeg,
                shadow.odometry.x, shadow.odometry.y, shadow.model.x, shadow.model.y, math.degrees(shadow.theta),
                command[0], command[1], info["collisions"],
            )
        )  # fmt: skip
        if ghost:
            env.unwrapped.set_ghost(x0 + ex, y0 + ey, edeg)
        if on_step is not None:
            on_step(t, env, agent, obs, info)
        if terminated or truncated or (max_cycles is not None and t >= max_cycles):
            break
        obs, _, terminated, truncated, info = env.step(action)
        t += 1
    env.close()
    columns = (
        "t", "true_x", "true_y", "true_deg", "gps_x", "gps_y", "compass", "est_x", "est_y", "est_deg",
        "odo_x", "odo_y", "model_x", "model_y", "model_deg", "left", "right", "collisions",
    )  # fmt: skip
    table = np.array(rows, dtype=float)
    data = {name: table[:, k] for k, name in enumerate(columns)}
    for key in ("true_deg", "est_deg", "model_deg", "compass"):
        data[key] = wrap_deg(data[key])
    return Trace(lab, seed, parsed, agent, start, info, bool(terminated), data)


def official_scores(trace: Trace, snap: Snapshot | None = None) -> dict[str, Any]:
    """Map score/max and path score of the run's final map and tour (or of a snapshot's), officially scored."""
    from baselines.classical.planning import path_text
    from ciberrato_gym.scoring.mapscore import score_map
    from ciberrato_gym.scoring.pathscore import score_path
    from ciberrato_gym.scoring.reference import planning_out

    if trace.reference is None:
        trace.reference = planning_out(trace.lab, trace.start[:2])
    map_text = trace.agent.map_text() if snap is None else snap.map.to_text()
    path = trace.agent.path_text() if snap is None else path_text(snap.plan)
    ms, ps = score_map(trace.reference, map_text), score_path(trace.reference, path)
    return {"map_score": ms.score, "map_max": ms.max, "path_score": ps.score, "path_error": ps.error}


def draw_walls(ax: Any, lab: Lab, origin: tuple[float, float] = (0.0, 0.0), color: str = "0.8") -> None:
    """The lab's walls and targets on a matplotlib axis, shifted so that ``origin`` is at (0, 0)."""
    from matplotlib.patches import Circle, Polygon

    ox, oy = origin
    for wall in lab.walls:
        ax.add_patch(Polygon([(x - ox, y - oy) for x, y in wall.corners], closed=True, color=color, lw=0))
    ax.add_patch(Polygon([(-ox, -oy), (lab.width - ox, -oy), (lab.width - ox, lab.height - oy), (-ox, lab.height - oy)],
                         closed=True, fill=False, ec=color, lw=1.5))  # fmt: skip
    for k, target in enumerate(lab.targets):
        ax.add_patch(Circle((target.x - ox, target.y - oy), target.radius, color="#f5d58a", alpha=0.6, lw=0))
        ax.text(target.x - ox, target.y - oy, str(k), ha="center", va="center", fontsize=8, color="#8a5a00")
    ax.set_xlim(-ox - 0.3, lab.width - ox + 0.3)
    ax.set_ylim(-oy - 0.3, lab.height - oy + 0.3)
    ax.set_aspect("equal")
