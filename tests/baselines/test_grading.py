"""One cell geometry and one official grade, used by the env, the runner, rollout and tuning.

Expected values come from spec §1 (a point's cell truncates x/2, y/2 to int), §8.4 (C4: return
to the start and Finish) and the official simulator's reference planning/mapping files."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from conftest import SHARED_DIR

import ciberrato_gym  # noqa: F401 - registers the envs
from ciberrato_gym.scoring.cells import cell_of, relative_cell, relative_centre, same_cell
from ciberrato_gym.scoring.grading import finished_at_start, grade_episode

REFERENCE_OUTPUTS = SHARED_DIR / "reference-outputs"
START = (3.0, 11.0)  # the RMI 2024/25 C4 grid's start: cell (1, 5)


@pytest.mark.parametrize(
    ("point", "cell"),
    [((3.0, 11.0), (1, 5)), ((3.999, 11.999), (1, 5)), ((4.0, 10.0), (2, 5)), ((0.0, 0.0), (0, 0))],
)
def test_cell_of_truncates_as_the_spec_says(point: tuple[float, float], cell: tuple[int, int]) -> None:
    assert cell_of(*point) == cell


def test_cell_of_truncates_towards_zero_for_negative_points() -> None:
    """§1 "computed by truncating to int": −0.5/2 truncates to 0, where floor would give −1."""
    assert cell_of(-0.5, -1.9) == (0, 0)


def test_start_relative_cells_are_centred_on_the_start() -> None:
    assert relative_cell(0.9, -0.9) == (0, 0) and relative_cell(1.1, -3.1) == (1, -2)
    assert relative_centre((1, -2)) == (2.0, -4.0)


@pytest.mark.parametrize(
    ("final", "at_start"),
    [
        ((2.2, 10.2), True),  # 1.13 from the start's centre, same cell
        ((3.9, 11.9), True),
        ((4.05, 11.0), False),  # 1.05 away, next cell east
        ((3.0, 12.01), False),  # 1.01 away, next cell north
    ],
)
def test_finished_at_start_is_the_same_cell_rule(final: tuple[float, float], at_start: bool) -> None:
    assert same_cell(final, START) is at_start
    assert finished_at_start(True, final, START) is at_start
    assert finished_at_start(False, START, START) is False


def test_grade_without_files_scores_zero_and_says_so() -> None:
    reference = (REFERENCE_OUTPUTS / "rmi-2425-C4-planning.out").read_text()
    grade = grade_episode(
        finished=True, position=START, start=START, collisions=2, cycles=1234,
        map_reference=reference, path_reference=reference,
    )  # fmt: skip
    assert grade["finished_at_start"] and (grade["collisions"], grade["cycles"]) == (2, 1234)
    assert (grade["map_score"], grade["path_score"]) == (0.0, 0.0)
    assert not grade["map_submitted"] and not grade["path_submitted"] and grade["map_max"] > 0


def test_the_official_reference_map_scores_its_maximum() -> None:
    reference = (REFERENCE_OUTPUTS / "rmi-2425-C4-planning.out").read_text()
    grade = grade_episode(
        finished=True, position=START, start=START, collisions=0, cycles=1, map_reference=reference, map_text=reference
    )
    assert grade["map_submitted"] and grade["map_score"] == grade["map_max"] > 0
    assert "path_score" not in grade  # no path reference given: not a path task


@pytest.mark.parametrize(
    ("env_id", "attribute", "reference"),
    [
        ("CiberRato-C2-v0", "reference_map", "rmi-2425-C2-mapping.out"),
        ("CiberRato-C3-v0", "reference_planning", "rmi-2425-C3-planning.out"),
        ("CiberRato-C4-v0", "reference_planning", "rmi-2425-C4-planning.out"),
        ("CiberRato-C4-2122-v0", "reference_planning", "rmi-2122-C4-planning.out"),
    ],
)
def test_tasks_grade_against_the_official_reference_files(env_id: str, attribute: str, reference: str) -> None:
    env = gym.make(f"ciberrato_gym:{env_id}").unwrapped
    assert getattr(env, attribute) == (REFERENCE_OUTPUTS / reference).read_text()


def test_the_env_grade_is_grade_episode_of_its_facts() -> None:
    """One function: the C4 task's info["official"] is grade_episode of the same episode facts."""
    env = gym.make("ciberrato_gym:CiberRato-C4-v0")
    task = env.unwrapped
    env.reset(seed=4)
    task.submit(map_text=task.reference_planning, path_text="0 0\n2 0\n0 0\n")
    for _ in range(40):
        env.step(np.array([0.6, 0.4, -1.0], dtype=np.float32))
    _, _, terminated, _, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
    robot = task.robot
    expected = grade_episode(
        finished=terminated,
        position=(robot.x, robot.y),
        start=task.start_xy,
        collisions=info["collisions"],
        cycles=info["time"],
        map_reference=task.reference_planning,
        path_reference=task.reference_planning,
        map_text=task.reference_planning,
        path_text="0 0\n2 0\n0 0\n",
    )
    assert info["official"] == expected


def test_runner_and_tuning_read_the_same_grade() -> None:
    """baselines.classical.run returns the grade's keys; the tuning objective's success is its
    finished_at_start."""
    from baselines.classical.run import GRADE_KEYS
    from baselines.rl.episodes import success

    assert "finished_at_start" in GRADE_KEYS
    assert success({"finished": True, "finished_at_start": False}) is False
    assert success({"finished": True, "finished_at_start": True}) is True
