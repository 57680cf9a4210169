"""The challenge tasks: registration, env checkers, rewards from the official scoring."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ciberrato_gym  # noqa: F401

TASK_IDS = [f"ciberrato_gym:CiberRato-C{k}-v0" for k in range(1, 5)]


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_task_passes_gymnasium_check_env(env_id: str) -> None:
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_task_passes_sb3_check_env(env_id: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3_checker.check_env(gym.make(env_id).unwrapped, warn=False)


def test_task_defaults_are_the_2024_25_challenges() -> None:
    c1, c4 = gym.make(TASK_IDS[0]).unwrapped, gym.make(TASK_IDS[3]).unwrapped
    assert c1.lab.name == "RMI-2425 C1 Lab" and c1.action_space.shape == (2,)
    assert c4.lab.name == "RMI-2425 C4 Lab" and c4.action_space.shape == (3,)
    assert "gps" not in c4.observation_space.spaces and c4.params.compass_noise == 2.0
    assert "gps" in gym.make(TASK_IDS[1]).unwrapped.observation_space.spaces


def test_c1_reward_is_the_live_score_of_spec_section_14() -> None:
    """§14: driving straight at 0.15 on the 2024/25 C1 lab scores +10 at t = 8, 21, 35, 48
    (one per 2-unit cell) and −5 at the first collision (t = 98)."""
    env = gym.make(TASK_IDS[0], noise_free=True)
    env.reset(seed=0)
    events = {}
    for _ in range(100):
        _, reward, _, _, info = env.step(np.array([1.0, 1.0], dtype=np.float32))
        if reward:
            events[info["time"]] = reward
    assert [t for t, r in events.items() if r == 10][:4] == [8, 21, 35, 48]
    assert events[98] == -5
    assert min(t for t, r in events.items() if r < 0) == 98


def test_c2_submitting_the_reference_map_scores_the_maximum() -> None:
    env = gym.make(TASK_IDS[1], noise_free=True)
    env.reset(seed=0)
    env.unwrapped.submit(map_text=env.unwrapped.reference_map)
    _, reward, terminated, _, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
    assert terminated
    official = info["official"]
    assert official["map_submitted"] and official["map_score"] == official["map_max"] > 0
    assert reward == pytest.approx(100.0)


def test_c4_without_submission_scores_zero_and_finish_terminates() -> None:
    env = gym.make(TASK_IDS[3])
    env.reset(seed=3)
    _, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
    assert terminated and not truncated
    official = info["official"]
    assert official["map_score"] == 0 and official["path_score"] == 0
    assert official["finished_at_start"] and official["cycles"] == 1
    assert reward == 0.0


def test_exploration_reward_counts_new_cells_once() -> None:
    env = gym.make(TASK_IDS[2], noise_free=True)
    env.reset(seed=0)
    total = 0.0
    for _ in range(12):  # from (3, 11) east at full power: crosses x = 4 into cell (2, 5)
        total += env.step(np.array([1.0, 1.0, -1.0], dtype=np.float32))[1]
    assert total == 1.0
