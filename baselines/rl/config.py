"""``RunConfig``: one tuning run's settings, and ``evaluate_action``, the evaluation every method shares."""

from __future__ import annotations

import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .episodes import Episode, evaluate_gains, scheduled_episodes
from .gains import action_to_gains, gains_to_action, gains_to_dict


@dataclass(frozen=True)
class RunConfig:
    """What ``python -m baselines.rl.tune`` was asked to do; ``budget`` counts C4 episodes."""

    method: str
    out: Path
    budget: int
    seed: int
    workers: int
    mazes: tuple[str, ...]
    episodes_per_eval: int = 1
    common_episodes: bool = True  # every evaluation on the same episodes (common random numbers)
    params: str | None = None
    storage: str | None = None
    study: str = "ciberrato-gains"
    spec: str = "train"  # the --mazes spec ``mazes`` was resolved from (recorded in run.json)

    @property
    def evaluations(self) -> int:
        """How many gain sets the budget pays for."""
        return self.budget // self.episodes_per_eval

    def episodes(self, index: int) -> list[Episode]:
        """The episodes of evaluation ``index``: those of index 0 for every index with common episodes.

        The maze moves the cycles by ±220, gains near the hand values by ~±10 (docs/tuning.md), so comparing gain
        sets on different mazes ranks the mazes; common episodes compare like with like.
        """
        return scheduled_episodes(self.seed, 0 if self.common_episodes else index, self.mazes, self.episodes_per_eval)


def record(index: int, action: Any, reward: float, episodes: list[dict[str, Any]], wall_s: float | None) -> dict:
    """A log record (see ``baselines.rl.log``) for an evaluated action."""
    gains = action_to_gains(action)
    return {
        "index": index,
        "gains": gains_to_dict(gains),
        "action": [round(float(a), 6) for a in gains_to_action(gains)],
        "episodes": episodes,
        "reward": reward,
        "wall_s": wall_s,
    }


def evaluate_action(cfg: RunConfig, index: int, action: Any) -> dict[str, Any]:
    """Run evaluation ``index`` of the run (its scheduled episodes) for ``action``; returns its log record."""
    action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    evaluation = evaluate_gains(action_to_gains(action), cfg.episodes(index), cfg.params)
    return record(index, action, evaluation.reward, evaluation.results, evaluation.wall_s)


def ignore_sigint() -> None:
    """In a worker process: leave Ctrl-C to the main process, which stops the run and reports it once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
