"""The challenge tasks: presets, named reward terms and weights, submissions, the official grade
(the env checkers, determinism and copies of every registered id are in test_registry.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym  # noqa: F401

TASK_IDS = [f"ciberrato_gym:CiberRato-C{k}-v0" for k in range(1, 5)]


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


def test_reward_weights_are_documented_defaults_readable_back_and_overridable() -> None:
    from ciberrato_gym.envs.tasks import C4Env

    default = gym.make(TASK_IDS[3]).unwrapped
    assert default.config["reward_weights"] == C4Env.default_config()["reward_weights"]
    env = gym.make(TASK_IDS[2], noise_free=True, reward_weights={"explore": 0.5})
    assert env.unwrapped.config["reward_weights"]["explore"] == 0.5
    env.reset(seed=0)
    total = sum(env.step(np.array([1.0, 1.0, -1.0], dtype=np.float32))[1] for _ in range(12))
    assert total == 0.5  # the one new cell of test_exploration_reward_counts_new_cells_once, weighted
    with pytest.raises(ValueError, match="unknown reward term"):
        gym.make(TASK_IDS[3], reward_weights={"speed": 1.0})


def test_submit_after_the_end_grades_the_files() -> None:
    """The natural loop: run to the end, then hand in the files; submit returns the grade."""
    env = gym.make(TASK_IDS[3], noise_free=True)
    env.reset(seed=0)
    assert env.unwrapped.submit(map_text="") is None  # while running: graded at the end
    _, _, terminated, _, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
    assert terminated and info["official"]["finished_at_start"]
    reference = env.unwrapped.reference_planning
    official = env.unwrapped.submit(map_text=reference)
    assert official["map_submitted"] and official["map_score"] == official["map_max"] > 0
    assert not official["path_submitted"] and official["path_score"] == 0


def test_each_episode_end_has_its_own_grade_of_the_files() -> None:
    """The files' grade is the same at every end with the same files (kept between episodes,
    §8.2–8.4), yet each info["official"] is a dict of its own: changing one changes no other."""
    env = gym.make(TASK_IDS[3], noise_free=True)
    finish = np.array([0.0, 0.0, 1.0], dtype=np.float32)
    grades = []
    for submitted in (False, True, False):
        env.reset(seed=0)
        if submitted:
            env.unwrapped.submit(map_text=env.unwrapped.reference_planning)
        grades.append(env.step(finish)[4]["official"])
    assert grades[0] == grades[2] and not grades[0]["map_submitted"]
    assert grades[1]["map_submitted"] and grades[1]["map_score"] == grades[1]["map_max"] > 0
    grades[0]["map_score"] = -1.0
    env.reset(seed=0)
    assert env.step(finish)[4]["official"] == grades[2]


def test_c4_finish_outside_the_start_cell_is_not_at_start() -> None:
    """§8.4: return to the start and Finish; the start is (3, 11) in cell (1, 5) (§1 truncation)."""
    env = gym.make(TASK_IDS[3], noise_free=True)
    env.reset(seed=0)
    info = {}
    for _ in range(30):  # east at full power: past x = 4, into cell (2, 5)
        _, _, _, _, info = env.step(np.array([1.0, 1.0, -1.0], dtype=np.float32))
    assert info["pose"][0] > 4.0
    _, reward, terminated, _, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
    assert terminated and info["official"]["finished"] and not info["official"]["finished_at_start"]
    assert info["rewards"]["map"] == info["rewards"]["path"] == 0.0


def test_c1_grade_counts_laps_of_the_loop() -> None:
    env = gym.make(TASK_IDS[0], noise_free=True)
    env.reset(seed=0)
    for _ in range(60):
        _, _, _, _, info = env.step(np.array([1.0, 1.0], dtype=np.float32))
    official = env.unwrapped.official_scores()
    # §14: +10 at t = 8, 21, 35, 48 driving straight: 4 loop cells, no lap yet.
    assert official["score"] == info["score"] == 40 and official["laps"] == 0
    assert official["loop_cells"] == len(env.unwrapped.loop) > 4
