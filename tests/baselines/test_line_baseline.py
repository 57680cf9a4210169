"""The line-following C1 baseline (baselines/line): line-position estimate and whole laps.

Positions are derived from the sensor geometry of spec §5.7 (element i at 0.24 − 0.08·i, left
positive, a 0.2-wide line, §7.2). The lap test uses the official C1 files and noise of each
line year with the core's live score (modes 4 and 7, §8.5.3/§8.5.4), where one lap pays
10·n points with n the loop length of the §8.5.5 table.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import LABS_DIR

from baselines.line.controller import LineFollower, make_policy
from baselines.line.run import main, run_episode
from baselines.line.sensor import BitFilter, line_position


def bits(pattern: str) -> list[int]:
    return [int(c) for c in pattern]


@pytest.mark.parametrize(
    ("pattern", "expected"),
    [
        ("0011100", 0.0),  # centred: elements 2, 3, 4 at +0.08, 0, −0.08
        ("0001100", -0.04),  # elements 3 and 4
        ("0011000", 0.04),
        ("1100000", 0.20),  # far left: +0.24 and +0.16
        ("0000011", -0.20),  # far right
        ("0000001", -0.24),
        ("1000000", 0.24),
    ],
)
def test_line_position_of_one_line(pattern: str, expected: float) -> None:
    reading = line_position(bits(pattern))
    assert reading.position == pytest.approx(expected)
    assert not reading.left and not reading.right


def test_no_line() -> None:
    reading = line_position(bits("0000000"))
    assert reading.position is None and not reading.seen and not reading.centred


@pytest.mark.parametrize(
    ("pattern", "left", "right"),
    [("0011111", False, True), ("1111100", True, False), ("1111111", True, True), ("0111110", False, False)],
)
def test_corners_and_branches(pattern: str, left: bool, right: bool) -> None:
    """More lit elements than a 0.2-wide line can cover: a branch/corner on the side it reaches."""
    reading = line_position(bits(pattern))
    assert (reading.left, reading.right) == (left, right)
    assert reading.centred


def test_wide_reading_follows_its_right_edge() -> None:
    """Right-first (§8.5.3, §8.5.4): a line plus a left branch is followed straight on, a line
    plus a right branch to the right (one element inside the lit run's right end)."""
    assert line_position(bits("1111100")).position == pytest.approx(0.0)
    assert line_position(bits("0011111")).position == pytest.approx(-0.16)


def test_two_lines_prefer_the_right_one_and_ignore_a_lone_element() -> None:
    assert line_position(bits("1100110")).position == pytest.approx(-0.12)
    assert line_position(bits("0011101")).position == pytest.approx(0.0)  # lone element 6


def test_line_position_rejects_a_wrong_length() -> None:
    with pytest.raises(ValueError, match="7 line-sensor bits"):
        line_position([1, 0, 1])


def test_bit_filter_drops_a_single_flip_and_keeps_a_real_change() -> None:
    f = BitFilter()
    for _ in range(3):
        f(bits("0011100"))
    assert f(bits("0011101")) == tuple(map(bool, bits("0011100")))  # element 6 flipped once
    f(bits("0001110"))
    assert f(bits("0001110")) == tuple(map(bool, bits("0001110")))  # two readings of three


def test_policy_api_returns_env_actions() -> None:
    class Env:
        class action_space:  # noqa: N801 - mimics a gymnasium Box
            shape = (3,)

    policy = make_policy(Env())
    assert isinstance(policy, LineFollower)
    policy.reset({"line": np.zeros(7, np.int8)}, {})
    action = policy.act({"line": np.array(bits("0011100"), np.int8)}, {})
    assert action.shape == (3,) and action.dtype == np.float32
    assert action.min() >= -1.0 and action.max() <= 1.0 and action[0] == action[1] > 0


@pytest.mark.parametrize(
    ("year", "loop_cells"),
    [("2223", 116), ("2324", 228)],  # §8.5.5: rmi-2223 C1 in mode 4, rmi-2324 C1 in mode 7
)
def test_completes_a_lap_with_a_positive_live_score(year: str, loop_cells: int) -> None:
    folder = LABS_DIR / f"rmi-{year}"
    files = (folder / "C1-lab.xml", folder / "C1-grid.xml", folder / "C1-config.xml")
    result = run_episode(year, seed=7, max_cycles=2000, files=files)
    assert result["loop_cells"] == loop_cells
    assert result["score"] >= 10 * loop_cells  # one lap pays 10·n (§8.5.3, §8.5.4)
    assert result["laps"] >= 1.0
    assert result["collisions"] == 0


def test_runner_rejects_c1a_outside_2324(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--year", "2223", "--lab", "C1a"]) == 2
    assert "C1a" in capsys.readouterr().err
