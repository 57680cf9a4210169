"""``GainTuningEnv``: tuning the classical agent's gains as a one-step Gymnasium env (a bandit)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .episodes import Episode, Runner, evaluate_gains, sample_episodes, training_mazes
from .gains import GAIN_NAMES, action_to_gains, gains_to_dict


class GainTuningEnv(gym.Env):
    """Choose the classical C4 agent's 8 controller gains; one step runs it on sampled training mazes.

    **Action space** — ``Box(-1, 1, (8,), float32)``, one component per gain in the order KP, KD,
    KPSS, KDSS, KPS, KDS, KPR, KDR (the ``Gains`` fields), mapped by
    ``baselines.rl.gains.action_to_gains``: a non-zero hand gain *h* becomes ``h · 10^a`` (one decade
    either side, a = 0 is exactly the hand value); KD and KDR (hand value 0) map logarithmically
    onto [0, 10 × KP] and [0, 10 × KPR] with a = −1 exactly 0. ``gains.HAND_ACTION`` =
    (0, −1, 0, 0, 0, 0, 0, −1) is the hand-tuned set.

    **Observation space** — ``Box(-1, 1, (1,), float32)``, always 0: the task is a context-free
    bandit, one gain set for every maze, so the policy's mean action *is* the tuned gain set.

    **Rewards** — the mean over the step's episodes of
    ``−cycles/1000 − 0.1·collisions − 2·[not finished at the start] − 5·(1 − map_score/map_max)
    − 5·(1 − path_score)`` (``baselines.rl.episodes.episode_reward``; the hand gains get about −3).

    **Starting state** — ``reset`` only (re)seeds the maze/seed sampler; the observation is 0.

    **Episode end** — every episode terminates after its single step (never truncated). ``info``
    of the step holds ``action`` (clipped), ``gains`` (a dict), ``episodes`` (the per-episode results with their
    ``reward``) and ``reward``.

    **Arguments**

    * ``mazes`` — lab paths, or a maze spec of ``baselines.classical.run`` (default ``"train"``:
      the 40 generated training mazes); each step draws its mazes uniformly with replacement and
      an episode seed for each from the env's ``np_random``.
    * ``episodes_per_step`` — C4 episodes per step (default 1).
    * ``params`` — a C4 config XML for every episode (default: each lab's own).
    * ``runner`` — the episode function, ``baselines.classical.run.run_episode`` by default.
    * ``fixed_episodes`` — (lab path, seed) pairs to run at every step instead of sampling (common
      random numbers: then ``mazes`` and ``episodes_per_step`` are unused).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        mazes: str | Sequence[str] = "train",
        episodes_per_step: int = 1,
        params: str | None = None,
        runner: Runner | None = None,
        fixed_episodes: Sequence[Episode] | None = None,
    ) -> None:
        if episodes_per_step < 1:
            raise ValueError("episodes_per_step must be at least 1")
        self.mazes = training_mazes(mazes) if isinstance(mazes, str) else [str(m) for m in mazes]
        self.episodes_per_step, self.params = episodes_per_step, params
        self.fixed_episodes = None if fixed_episodes is None else [(str(m), int(s)) for m, s in fixed_episodes]
        self._runner_kwargs = {} if runner is None else {"runner": runner}
        self.action_space = spaces.Box(-1.0, 1.0, (len(GAIN_NAMES),), dtype=np.float32)
        self.observation_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)

    def _observation(self) -> np.ndarray:
        return np.zeros(1, dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return self._observation(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        gains = action_to_gains(action)
        episodes = self.fixed_episodes or sample_episodes(self.np_random, self.mazes, self.episodes_per_step)
        evaluation = evaluate_gains(gains, episodes, self.params, **self._runner_kwargs)
        info = {
            "action": action.tolist(),
            "gains": gains_to_dict(gains),
            "episodes": evaluation.results,
            "reward": evaluation.reward,
        }
        return self._observation(), float(evaluation.reward), True, False, info
