"""The path score against planning_score.awk's rules (spec §8.3); expected numbers by hand."""

from __future__ import annotations

from collections import deque
from pathlib import Path

import pytest

from ciberrato_gym.formats import FormatError, parse_lab
from ciberrato_gym.mazegen import benchmark_set
from ciberrato_gym.scoring.cli import score_main
from ciberrato_gym.scoring.mapfile import MapCanvas, format_path
from ciberrato_gym.scoring.pathscore import score_path
from ciberrato_gym.scoring.reference import planning_out

MAZES = Path(__file__).resolve().parents[1] / "ciberrato_gym" / "mazes"


def _tiny_planning() -> str:
    """Six cells: a 3×2 ring, target 0 at the start, target 1 two cells east, a wall in the middle.

    ``0 X 1`` over ``X X X``; the only wall is between (1, 0) and (1, -1); best tour 0 1 0 = 8.
    """
    canvas = MapCanvas()
    for cell, char in {(0, 0): "0", (1, 0): "X", (2, 0): "1", (0, -1): "X", (1, -1): "X", (2, -1): "X"}.items():
        canvas.mark_cell(*cell, char)
    for a, b in [((0, 0), (1, 0)), ((1, 0), (2, 0)), ((0, 0), (0, -1)), ((0, -1), (1, -1)), ((1, -1), (2, -1))]:
        canvas.mark_open(a, b)
    canvas.mark_open((2, -1), (2, 0))
    canvas.mark_wall((1, 0), (1, -1))
    return canvas.to_text() + " 0 1 0\n8.000000\n"


PLANNING = _tiny_planning()
OPTIMAL = "0 0\n2 0\n4 0\n2 0\n0 0\n"


def test_optimal_path_scores_one() -> None:
    result = score_path(PLANNING, OPTIMAL)
    assert (result.score, result.max, result.error, result.visited, result.length) == (1.0, 1.0, None, [0, 1], 8.0)


def test_detour_scores_best_over_length() -> None:
    result = score_path(PLANNING, "0 0\n0 -2\n2 -2\n4 -2\n4 0\n2 0\n0 0\n")
    assert result.length == 12.0 and result.score == pytest.approx(8 / 12)


def test_partial_path_is_capped_at_the_visited_fraction() -> None:
    # 8/4 − 1/2 = 1.5, capped at visited/targets = 1/2
    result = score_path(PLANNING, "0 0\n2 0\n0 0\n")
    assert (result.score, result.visited, result.error) == (0.5, [0], None)


def test_long_partial_path_uses_the_formula() -> None:
    # 8/12 − 1/2 = 1/6 (below the cap of 1/2)
    result = score_path(PLANNING, "0 0\n0 -2\n2 -2\n0 -2\n0 0\n2 0\n0 0\n")
    assert result.score == pytest.approx(8 / 12 - 1 / 2)


@pytest.mark.parametrize(
    "path",
    [
        "0 0\n2 0\n2 -2\n0 -2\n0 0\n",  # through the wall '-'
        "0 0\n-2 0\n0 0\n",  # into the unknown (a space)
        "0 0\n2 -2\n0 -2\n0 0\n",  # diagonal
        "0 0\n4 0\n2 0\n0 0\n",  # two cells at once
        "0 0\n0 0\n2 0\n0 0\n",  # standing still is not a step to a neighbour
    ],
)
def test_bad_steps_are_an_error_in_path(path: str) -> None:
    result = score_path(PLANNING, path)
    assert result.score == 0.0 and result.error.startswith("Error in path") and not result.malformed


@pytest.mark.parametrize("path", ["2 0\n0 0\n", "0 0\n2 0\n", "", "\n\n"])
def test_must_start_and_end_at_the_origin(path: str) -> None:
    result = score_path(PLANNING, path)
    assert result.score == 0.0 and result.error


def test_a_single_point_has_no_step() -> None:
    result = score_path(PLANNING, "0 0\n")
    assert result.score == 0.0 and "no step" in result.error


def test_comments_floats_and_blank_lines_are_fine() -> None:
    path = "0 0 # start\n\n2.0 0 walking\n4 0.0 # 1\n2 0\n0 0   \n"
    assert score_path(PLANNING, path).score == 1.0


@pytest.mark.parametrize("path", ["0 0\nhello world\n0 0\n", "0 0\n2\n0 0\n", "0 0\n2 nan\n0 0\n"])
def test_garbage_is_reported_not_raised(path: str) -> None:
    result = score_path(PLANNING, path)
    assert result.score == 0.0 and result.malformed and result.error.startswith("line 2")


def test_reference_must_be_a_planning_out() -> None:
    map_only = "".join(line + "\n" for line in PLANNING.splitlines()[:27])
    with pytest.raises(FormatError, match="27 map lines"):
        score_path(map_only, OPTIMAL)


def _bfs_over_gaps(lines: list[str], a: tuple[int, int], b: tuple[int, int]) -> list[tuple[int, int]]:
    """Cells (relative offsets) of a shortest path a → b, stepping only through 'X' gaps."""
    prev = {a: a}
    queue = deque([a])
    while queue:
        x, y = queue.popleft()
        for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
            gap = lines[13 - 2 * y - dy][27 + 2 * x + dx]
            if gap == "X" and (x + dx, y + dy) not in prev:
                prev[(x + dx, y + dy)] = (x, y)
                queue.append((x + dx, y + dy))
    path = [b]
    while path[-1] != a:
        path.append(prev[path[-1]])
    return path[::-1]


def _tour_path(text: str) -> list[tuple[int, int]]:
    """The cells of planning.out's own tour, joined by shortest paths through its 'X' gaps."""
    lines = text.splitlines()
    digit_cell = {lines[r][c]: ((c - 27) // 2, (13 - r) // 2) for r in range(1, 27, 2) for c in range(1, 55, 2)}
    tour = lines[27].split()
    cells = [(0, 0)]
    for a, b in zip(tour, tour[1:]):
        cells += _bfs_over_gaps(lines, digit_cell[a], digit_cell[b])[1:]
    return cells


def test_spec_optimal_48_step_path_on_2425_c4() -> None:
    # §8.3 [V]: an agent path of 48 steps scored exactly 1 against planning.out (tour 0 1 3 2 0).
    text = planning_out(parse_lab(MAZES / "rmi-2425" / "C4-lab.xml"), (3.0, 11.0))
    cells = _tour_path(text)
    assert len(cells) - 1 == 48
    assert score_path(text, format_path(cells)).score == 1.0
    # the start's north side is a wall in that lab: stepping there is an error
    assert score_path(text, "0 0\n0 2\n0 0\n").error.startswith("Error in path")


def test_the_tour_through_the_map_scores_one_on_generated_mazes() -> None:
    # planning.out's tour length, its map and the scorer agree on every benchmark test maze.
    for lab_path in benchmark_set("test"):
        text = planning_out(parse_lab(lab_path), (3.0, 11.0))
        result = score_path(text, format_path(_tour_path(text)))
        assert (result.score, result.visited) == (1.0, [0, 1, 2, 3]), lab_path.name


def test_format_path_writes_units() -> None:
    assert format_path([(0, 0), (1, 0), (1, -1)]) == "0 0\n2 0\n2 -2\n"


def test_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    reference, agent = tmp_path / "planning.out", tmp_path / "agent.path"
    reference.write_text(PLANNING)
    agent.write_text("0 0\n0 -2\n2 -2\n4 -2\n4 0\n2 0\n0 0\n")
    assert score_main(["path", str(reference), str(agent)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "Planning score: 0.666667" and "max: 1" in out
    agent.write_text("0 0\n2 0\n2 -2\n0 -2\n0 0\n")
    assert score_main(["path", str(reference), str(agent)]) == 0  # a bad path still scores (0)
    captured = capsys.readouterr()
    assert captured.out.splitlines()[-1] == "Planning score: 0" and "Error in path" in captured.err
    agent.write_text("0 0\ngarbage\n")
    assert score_main(["path", str(reference), str(agent)]) == 2
    assert str(agent) in capsys.readouterr().err
    reference.write_text(PLANNING.split(" 0 1 0")[0])
    assert score_main(["path", str(reference), str(agent)]) == 2
    assert str(reference) in capsys.readouterr().err
