"""RL's fair shot: ``ParamTuningEnv`` is a valid Gymnasium/SB3 env over the whole search space.

The episode runner is replaced by a stub (no C4 episodes): the env must hand the runner the
parameters of its action (``HAND_VECTOR`` = the hand set) on every fixed episode, and reward −mean cost/1000
with the racing cost (an imperfect episode costs 5000 × (1 + its shortfall) more).
"""

from __future__ import annotations

import numpy as np
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from baselines.classical.config import AgentConfig
from baselines.classical.control import Gains
from baselines.rl.sb3_race import ParamTuningEnv
from baselines.rl.space import HAND_VECTOR

EPISODES = [("a-lab.xml", 1), ("b-lab.xml", 2)]


def stub(calls: list):
    def run(maze, seed, gains, config):
        calls.append((maze, seed, gains, config))
        perfect = maze == "a-lab.xml"
        return {"finished": True, "finished_at_start": True, "cycles": 2000 + seed, "collisions": 0,
                "map_score": 10.0 if perfect else 5.0, "map_max": 10.0, "path_score": 1.0}  # fmt: skip

    return run


def test_checkers_pass() -> None:
    check_env(ParamTuningEnv(EPISODES, runner=stub([])), skip_render_check=True)
    sb3_check_env(ParamTuningEnv(EPISODES, runner=stub([])))


def test_the_hand_vector_runs_the_hand_set_on_every_fixed_episode() -> None:
    calls: list = []
    env = ParamTuningEnv(EPISODES, runner=stub(calls))
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(HAND_VECTOR.astype(np.float32))
    assert [(m, s) for m, s, _, _ in calls] == EPISODES
    assert all(g == Gains() and c == AgentConfig() for _, _, g, c in calls)
    # b-lab's map is half done: 5000 × (1 + its shortfall, the mean of 0, 0.5, 0 and 0) more
    assert info["costs"] == [2001, 2002 + 5000 * (1 + 0.5 / 4)]
    assert reward == -sum(info["costs"]) / 2 / 1000 and terminated and not truncated
