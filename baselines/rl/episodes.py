"""Run and score C4 episodes of the classical agent for one gain set: the tuning objective.

Reward of one episode (higher is better; the hand gains score about −3 on the training mazes)::

    r = −cycles / 1000 − 0.1 · collisions − 2 · [not finished at the start]
        − 5 · (1 − map_score / map_max) − 5 · (1 − path_score)

so 100 cycles, one collision and 2 % of the map or path score weigh the same; a run that does
not end at the start costs as much as 2000 cycles (on top of the 5000 it then uses), and an
empty map or path costs as much as the whole 5000 cycles, so quitting early never pays (with
map and path weighted 1, finishing at the start after ~200 cycles with nothing mapped scored
better than the hand gains' full runs: the first campaigns found exactly that).
An evaluation's reward is the mean over its episodes.
"""

from __future__ import annotations

import re
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.classical.control import Gains
from baselines.classical.run import run_episode
from ciberrato_gym.mazesets import DEFAULT_PARAMS, resolve_mazes

CYCLES_SCALE = 1000.0
COLLISION_COST = 0.1
FAIL_COST = 2.0
MAP_COST = PATH_COST = 5.0

Episode = tuple[str, int]  # (lab path, episode seed)
Runner = Callable[..., dict[str, Any]]  # run_episode's signature


def success(result: dict[str, Any]) -> bool:
    """Finished (the finish LED) in the start cell: what C4 asks for (the official grade's
    ``finished_at_start``, ciberrato_gym.scoring.grading)."""
    return bool(result["finished_at_start"])


def episode_reward(result: dict[str, Any]) -> float:
    """The reward of one episode result (see the module docstring)."""
    map_ratio = result["map_score"] / result["map_max"] if result["map_max"] else 0.0
    return (
        -result["cycles"] / CYCLES_SCALE
        - COLLISION_COST * result["collisions"]
        - FAIL_COST * (not success(result))
        - MAP_COST * (1.0 - map_ratio)
        - PATH_COST * (1.0 - result["path_score"])
    )


def training_mazes(spec: str = "train") -> list[str]:
    """Lab paths for a maze spec of ``baselines.classical.run`` (default: the 40 training mazes)."""
    return [str(p) for p in resolve_mazes(spec)]


def sample_episodes(rng: np.random.Generator, mazes: Sequence[str], n: int) -> list[Episode]:
    """``n`` (maze, seed) pairs drawn with ``rng``: mazes uniformly with replacement, seeds in [0, 2³¹)."""
    picks = rng.integers(len(mazes), size=n)
    seeds = rng.integers(2**31, size=n)
    return [(mazes[int(m)], int(s)) for m, s in zip(picks, seeds)]


def scheduled_episodes(run_seed: int, index: int, mazes: Sequence[str], n: int) -> list[Episode]:
    """The episodes of evaluation ``index`` of a run: fixed by (run seed, index), so reruns resume exactly."""
    return sample_episodes(np.random.default_rng([run_seed, index]), mazes, n)


@dataclass(frozen=True)
class Evaluation:
    """One gain set's episodes (without their wall times, so equal inputs give equal results) and mean reward."""

    reward: float
    results: list[dict[str, Any]]
    wall_s: float  # the episodes' total simulation wall time


def evaluate_gains(
    gains: Gains, episodes: Sequence[Episode], params: str | None = None, runner: Runner = run_episode
) -> Evaluation:
    """Run ``episodes`` with ``gains`` (``params``: a C4 config XML, None for each lab's default)."""
    results, wall = [], 0.0
    for maze, seed in episodes:
        result = runner(maze, seed, gains=gains, params=params)
        wall += result.pop("wall_s", 0.0)
        result["reward"] = episode_reward(result)
        results.append(result)
    return Evaluation(statistics.fmean(r["reward"] for r in results), results, round(wall, 3))


def write_config(path: str | Path, sim_time: int) -> str:
    """Write the 2024/25 C4 config with ``SimTime`` changed (short episodes for smoke runs); returns the path."""
    text = re.sub(r'SimTime="\d+"', f'SimTime="{int(sim_time)}"', DEFAULT_PARAMS.read_text(encoding="utf-8"), count=1)
    Path(path).write_text(text, encoding="utf-8")
    return str(path)
