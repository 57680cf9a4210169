"""The path scorer against planning_score.awk: every row of the verified tables of spec §8.3 and §8.5.8.

The §8.3 rows run on the crafted 27 × 55 planning.out the spec describes (built here from its text);
the §8.5.8 rows on the official rmi-2324 C3-min planning.out of reference/reference-outputs.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import pytest
from conftest import SHARED_DIR

from ciberrato_gym.formats import parse_lab
from ciberrato_gym.mazegen import benchmark_set
from ciberrato_gym.scoring.cli import score_main
from ciberrato_gym.scoring.mapfile import format_path
from ciberrato_gym.scoring.pathscore import score_path
from ciberrato_gym.scoring.reference import planning_out

MAZES = Path(__file__).resolve().parents[2] / "ciberrato_gym" / "mazes"
LINE_PLANNING = SHARED_DIR / "reference-outputs" / "rmi-2324-C3-min-planning.out"


def _map(marks: dict[tuple[int, int], str], columns: int = 55, lines: int = 27) -> list[str]:
    """Map lines with ``marks`` at (x, y) units from the start (column (columns+1)/2, row (lines+1)/2)."""
    grid = [[" "] * columns for _ in range(lines)]
    for (x, y), char in marks.items():
        grid[lines // 2 - y][columns // 2 + x] = char
    return ["".join(row) for row in grid]


# §8.3: start 0 at (0, 0); X cells (2, 0), (0, 2), (2, 2); target 1 at (4, 0), target 2 at (0, -2); X gaps
# (1, 0), (3, 0), (0, 1), (1, 2), (0, -1); a '-' wall at (2, 1); '|' walls at (-1, 0) and (5, 0).
CRAFTED_MARKS = {(0, 0): "0", (2, 0): "X", (0, 2): "X", (2, 2): "X", (4, 0): "1", (0, -2): "2"}
CRAFTED_MARKS |= {(1, 0): "X", (3, 0): "X", (0, 1): "X", (1, 2): "X", (0, -1): "X", (2, 1): "-"}
CRAFTED_MARKS |= {(-1, 0): "|", (5, 0): "|"}
CRAFTED_MAP = _map(CRAFTED_MARKS)
CRAFTED = "".join(line + "\n" for line in CRAFTED_MAP) + " 0 1 2 0\n12.000000\n"
FIRST = "0 0 / 2 0 / 4 0 / 2 0 / 0 0 / 0 -2 / 0 0"


def _path(spec: str, end: str = "\n") -> str:
    """A path file from the spec's ``a b / c d / …`` notation ("(blank)" is an empty line)."""
    records = [p.strip() for p in spec.split("/")]
    return "".join(("" if r == "(blank)" else r) + end for r in records)


def _x_lines(path_text: str) -> list[str]:
    """The ``x <x> y <y>`` line awk prints for each record, fields as written."""
    out = []
    for record in path_text.split("\n")[:-1]:
        fields = record.split()
        fields += [""] * (2 - len(fields))
        out.append(f"x {fields[0]} y {fields[1]}")
    return out


# (path, the lines printed after the x … y … lines, exit status, records read): every row of the §8.3 table.
# The script prints one x … y … line per record it reads, so a failure at record k prints k of them.
ERROR = ["Error in path", "Planning score: 0"]
NO_START = ["Path does not start at 0 0", "Planning score: 0"]
NO_FINISH = ["Path does not finish at 0 0", "Planning score: 0"]
NONE_2 = ["Target 1 not visited", "Target 2 not visited"]
HEAD_TABLE = [
    (FIRST, ["Planning score: 1"], 0, 7),
    ("0 0 / 0 2 / 2 2 / 0 2 / 0 0 / 2 0 / 4 0 / 2 0 / 0 0 / 0 -2 / 0 0", ["Planning score: 0.6"], 0, 11),
    ("0 0 / 2 0 / 4 0 / 2 0 / 0 0", ["Target 2 not visited", "Planning score: 0.666667"], 0, 5),
    ("0 0" + " / 0 2 / 0 0" * 10, [*NONE_2, "Planning score: -0.366667"], 0, 21),
    ("2 0 / 0 0", NO_START, 1, 1),
    ("0 0 / 2 0", NO_FINISH, 1, 2),
    ("0 0 / 0 2 / 2 2 / 2 0 / 0 0", ["prevY 2 prevX 2 movY -1 movX 0", *ERROR], 1, 4),
    ("0 0 / 2 2 / 0 0", ["prevY 0 prevX 0 movY 1 movX 1", *ERROR], 1, 2),
    ("0 0 / 1 0 / 0 0", ["prevY 0 prevX 0 movY 0 movX 0.5", *ERROR], 1, 2),
    ("0 0 / 2 0 / 2 0 / 0 0", [*NONE_2, "Planning score: 0.333333"], 0, 4),
    ("0 0 / 0 0 / 2 0 / 0 0", ["prevY 0 prevX 0 movY 0 movX 0", *ERROR], 1, 2),
    ("0 0 / 2 0 / 4 0 / 4 0 / 2 0 / 0 0", ["prevY 0 prevX 4 movY 0 movX 0", *ERROR], 1, 4),
    ("0 0 / 4 0 / 0 0 / 0 -2 / 0 0", ["Planning score: 1"], 0, 5),
    ("0 0 / 0 -4", ["prevY 0 prevX 0 movY -2 movX 0", *ERROR], 1, 2),
    ("0 0 / 6 0 / 0 0", [*NONE_2, "Planning score: 0.333333"], 0, 3),
    ("0 0 / 2 4 / 0 2 / 0 0", ["prevY 4 prevX 2 movY -1 movX -1", *ERROR], 1, 3),
    ("0 0 / 2 0 / (blank) / 0 -2 / 0 0", ["Target 1 not visited", "Planning score: 0.666667"], 0, 5),
    ("0 0 / 2 / 4 0 / 2 0 / 0 0", ["Target 2 not visited", "Planning score: 0.666667"], 0, 5),
    ("0 0 / 2 a / 4 0 / 2 0 / 0 0", ["Target 2 not visited", "Planning score: 0.666667"], 0, 5),
    ("0 0", [*NONE_2, "Planning score: 0"], 0, 1),
    ("(blank) / 0 0 / 2 0 / 0 0", NO_START, 1, 1),
    ("# path / 0 0 / 2 0 / 0 0", NO_START, 1, 1),
    ("0abc 0 / 2 0 / 0 0", NO_START, 1, 1),
    (FIRST + " / (blank)", ["prevY 0 prevX 0 movY 0 movX 0", *ERROR], 1, 8),
    ("0 0 / 2 0 / 0 0 / 0 -2 / (blank)", NO_FINISH, 1, 5),
    ("0 0 / 0x2 0 / 0 0", ["prevY 0 prevX 0 movY 0 movX 0", *ERROR], 1, 2),
]


@pytest.mark.parametrize(("spec", "after", "status", "read"), HEAD_TABLE, ids=[r[0][:40] for r in HEAD_TABLE])
def test_spec_8_3_table(spec: str, after: list[str], status: int, read: int) -> None:
    path = _path(spec)
    result = score_path(CRAFTED, path)
    assert result.lines == _x_lines(path)[:read] + after
    assert result.exit_status == status
    assert result.script == "head"
    assert result.score == pytest.approx(float(after[-1].split(": ")[1]), abs=1e-6)


def test_spec_8_3_blank_record_prints_empty_fields() -> None:
    # "prints `x  y `; the blank line is (0, 0)"
    assert "x  y " in score_path(CRAFTED, _path("0 0 / 2 0 / (blank) / 0 -2 / 0 0")).lines


@pytest.mark.parametrize(
    "path",
    [
        _path(FIRST.replace(" / ", " # a comment / ") + " # end"),  # comments after the numbers
        _path(FIRST, end="\r\n"),  # CRLF line ends
        "".join("  \t" + r.strip() + "\n" for r in FIRST.split("/")),  # leading blanks
    ],
    ids=["comments", "crlf", "leading-blanks"],
)
def test_spec_8_3_comments_crlf_and_leading_blanks_score_one(path: str) -> None:
    result = score_path(CRAFTED, path)
    assert (result.lines[-1], result.exit_status) == ("Planning score: 1", 0)


def test_spec_8_3_crlf_x_lines_keep_the_carriage_return() -> None:
    assert score_path(CRAFTED, "0 0\r\n2 0\r\n").lines[0] == "x 0 y 0\r"


def test_spec_8_3_empty_file() -> None:
    result = score_path(CRAFTED, "")
    assert result.lines == ["Target 0 not visited", "Target 1 not visited", "Target 2 not visited", "Planning score: 0"]
    assert result.exit_status == 0


def test_spec_8_3_reference_without_tour_lines_has_best_distance_zero() -> None:
    map_only = "".join(line + "\n" for line in CRAFTED_MAP)
    result = score_path(map_only, _path(FIRST))
    assert (result.lines[-1], result.exit_status) == ("Planning score: 0", 0)


def test_spec_8_3_tour_line_with_an_id_missing_from_the_map() -> None:
    reference = CRAFTED.replace(" 0 1 2 0\n", " 0 1 2 3 0\n")
    result = score_path(reference, _path(FIRST))
    assert result.lines[-2:] == ["Target 3 not visited", "Planning score: 0.75"]


def test_spec_8_3_robdist_is_the_sum_of_step_lengths() -> None:
    # "repeat an 'X' cell": robDist 4; "jumps over the 'X' cell (2, 0)": robDist 12
    assert score_path(CRAFTED, _path("0 0 / 2 0 / 2 0 / 0 0")).length == 4
    assert score_path(CRAFTED, _path("0 0 / 4 0 / 0 0 / 0 -2 / 0 0")).length == 12


def test_the_diagnostic_names_the_failing_step_but_stays_off_the_printed_lines() -> None:
    result = score_path(CRAFTED, _path("0 0 / 0 2 / 2 2 / 2 0 / 0 0"))
    assert "'-'" in result.error and "(2 2) to (2 0)" in result.error
    assert not any(result.error in line for line in result.lines)
    assert score_path(CRAFTED, _path(FIRST)).error is None


# --- §8.3: the 2021/22 script (e3a1f79) -------------------------------------------------------------------


def test_2122_script_counts_steps_and_floors_at_best_distance() -> None:
    # robDist = 2 × 6 steps = 12 = bestDist: 1; a 4-step partial path is floored at 12: 12/12 − 1/3
    assert score_path(CRAFTED, _path(FIRST), script="2122").lines[-1] == "Planning score: 1"
    partial = score_path(CRAFTED, _path("0 0 / 2 0 / 4 0 / 2 0 / 0 0"), script="2122")
    assert partial.lines[-2:] == ["Target 2 not visited", "Planning score: 0.666667"]


def test_2122_script_runs_its_end_block_after_an_error() -> None:
    # "it printed a score when the failing record was `0 0`, and `Path does not finish at 0 0` otherwise"
    at_origin = score_path(CRAFTED, _path("0 0 / 0 0 / 2 0 / 0 0"), script="2122")
    assert at_origin.lines[-5:] == [
        "Error in path", "Planning score: 0",
        "Target 1 not visited", "Target 2 not visited", "Planning score: 0.333333",
    ]  # fmt: skip
    assert at_origin.exit_status == 1
    elsewhere = score_path(CRAFTED, _path("0 0 / 0 2 / 2 2 / 2 0 / 0 0"), script="2122")
    assert elsewhere.lines[-4:] == ["Error in path", "Planning score: 0", "Path does not finish at 0 0",
                                    "Planning score: 0"]  # fmt: skip
    assert elsewhere.exit_status == 1


# --- §8.5.8: the line years' versions on rmi-2324 C3-min ------------------------------------------------

LINE_TABLE = [
    ("0 0 / 0 -2 / 2 -2 / 4 -2 / 4 0 / 4 2 / 6 2 / 6 0 / 4 0 / 2 0 / 0 0", "1", "1", "1"),
    ("0 0 / 1 0 / 2 0 / 4 0 / 4 -2 / 2 -2 / 0 -2 / 0 0", "0.666667", "1.33333", "0.666667"),
    ("0 0 / 0 0 / 0 -2 / 2 -2 / 0 -2 / 0 0", "0.666667", "2.16667", "0.666667"),
    ("0 0 / 2 0 / 2 0 / 0 0", "Error in path", "Error in path", "Error in path"),
    ("0 0 / 4 0 / 0 0", "Error in path", "Error in path", "Error in path"),
    ("0 0 / 0 -2 / 4 -2 / 4 0 / 2 0 / 0 0", "0.333333", "1", "0.333333"),
    ("0 0 / 2 2 / 0 0", "Error in path", "Error in path", "Error in path"),
    ("0 0", "0.333333", "fatal: division by zero", "0"),
]


def _line_outcome(result) -> str:  # noqa: ANN001
    if result.exit_status == 2:
        return "fatal: division by zero"
    if "Error in path" in result.lines:
        assert result.exit_status == 1 and result.lines[-1] == "Planning score: 0"
        return "Error in path"
    assert result.exit_status == 0
    return result.lines[-1].removeprefix("Planning score: ")


@pytest.mark.parametrize(("spec", "v2223", "v2309", "v2311"), LINE_TABLE, ids=[row[0][:30] for row in LINE_TABLE])
def test_spec_8_5_8_table(spec: str, v2223: str, v2309: str, v2311: str) -> None:
    reference = LINE_PLANNING.read_text()
    for script, expected in (("2223", v2223), ("2309", v2309), ("2311", v2311)):
        result = score_path(reference, _path(spec), script=script)
        assert _line_outcome(result) == expected, script
        assert result.script == script


def test_line_reference_defaults_to_the_2311_script() -> None:
    result = score_path(LINE_PLANNING.read_text(), _path("0 0"))
    assert result.script == "2311" and result.lines[-1] == "Planning score: 0"


def test_division_by_zero_prints_no_score_line() -> None:
    result = score_path(LINE_PLANNING.read_text(), _path("0 0"), script="2309")
    assert result.lines == ["x 0 y 0", "Target 1 not visited", "Target 2 not visited"]
    assert (result.exit_status, result.score) == (2, 0.0) and "division by zero" in result.error


def test_spec_8_5_8_diagonal_through_a_backslash() -> None:
    # "On a crafted line map with a `\` between (0, 0) and (2, 2), the path 0 0 / 2 2 / 0 0 scores 1 in both
    # the 2022/23 and the 2023-11 version." Crafted here with target 1 at (2, 2) and bestDist 2·2√2.
    lines = _map({(0, 0): "0", (1, 1): "\\", (2, 2): "1"}, columns=49, lines=21)
    reference = "".join(line + "\n" for line in lines) + " 0 1 0\n5.656854\n"
    for script in ("2223", "2311"):
        assert score_path(reference, _path("0 0 / 2 2 / 0 0"), script=script).lines[-1] == "Planning score: 1"


def test_head_script_cannot_score_line_files() -> None:
    # §8.5.8: "a line map has no 'X', so every step gives `Error in path`"
    result = score_path(LINE_PLANNING.read_text(), _path(LINE_TABLE[0][0]), script="head")
    assert "Error in path" in result.lines and result.exit_status == 1


# --- agent paths through generated planning.out files ------------------------------------------------------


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


def test_the_tour_through_the_map_scores_one_on_generated_mazes() -> None:
    # planning.out's tour length, its map and the scorer agree on every benchmark test maze.
    for lab_path in benchmark_set("test"):
        text = planning_out(parse_lab(lab_path), (3.0, 11.0))
        result = score_path(text, format_path(_tour_path(text)))
        assert (result.score, result.visited) == (1.0, ["0", "1", "2", "3"]), lab_path.name


def test_format_path_writes_units() -> None:
    assert format_path([(0, 0), (1, 0), (1, -1)]) == "0 0\n2 0\n2 -2\n"


# --- command line -----------------------------------------------------------------------------------------


def _score(tmp_path: Path, reference: str, path: str, *extra: str) -> int:
    (tmp_path / "planning.out").write_text(reference, newline="")
    (tmp_path / "agent.path").write_text(path, newline="")
    return score_main(["path", str(tmp_path / "planning.out"), str(tmp_path / "agent.path"), *extra])


def test_cli_prints_the_script_lines_and_exits_with_its_status(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _path("0 0 / 0 2 / 2 2 / 2 0 / 0 0")
    assert _score(tmp_path, CRAFTED, path) == 1
    captured = capsys.readouterr()
    assert captured.out.splitlines() == score_path(CRAFTED, path).lines
    assert "'-'" in captured.err  # the project's diagnostic goes to stderr
    assert _score(tmp_path, CRAFTED, _path(FIRST)) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "Planning score: 1"


def test_cli_script_choice_and_fatal_division(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    reference = LINE_PLANNING.read_text()
    assert _score(tmp_path, reference, "0 0\n", "--script", "2309") == 2
    captured = capsys.readouterr()
    assert captured.out.splitlines() == ["x 0 y 0", "Target 1 not visited", "Target 2 not visited"]
    assert "division by zero" in captured.err
    assert _score(tmp_path, reference, "0 0\n") == 0  # default for a 49-wide reference: 2311
    assert capsys.readouterr().out.splitlines()[-1] == "Planning score: 0"
    assert _score(tmp_path, reference, "0 0\n", "--script", "2223") == 0
    assert capsys.readouterr().out.splitlines()[-1] == "Planning score: 0.333333"


def test_cli_names_missing_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "planning.out").write_text(CRAFTED)
    missing = tmp_path / "agent.path"
    assert score_main(["path", str(tmp_path / "planning.out"), str(missing)]) == 2
    err = capsys.readouterr().err
    assert str(missing) in err and len(err.strip().splitlines()) == 1
