"""The map scorer against mapping_score.awk: every row of the verified table of spec §8.2, and the line years.

REF is the crafted 27 × 55 map the table describes: 14 non-space characters, 'I' at the centre, 'X'
cells and gaps, one '-' and two '|' walls, all well inside the map.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import SHARED_DIR

from ciberrato_gym.formats import parse_lab
from ciberrato_gym.scoring.cli import score_main
from ciberrato_gym.scoring.mapfile import MapCanvas
from ciberrato_gym.scoring.mapscore import score_map
from ciberrato_gym.scoring.reference import planning_out

MAZES = Path(__file__).resolve().parents[2] / "ciberrato_gym" / "mazes"
OUTPUTS = SHARED_DIR / "reference-outputs"
BLANK = " " * 55

# (line, column), 0-based, top line first: the start at (13, 27).
MARKS = {(13, 27): "I", (13, 28): "X", (13, 29): "X", (13, 30): "X", (13, 31): "X", (14, 27): "X", (15, 27): "X"}
MARKS |= {(15, 28): "X", (15, 29): "X", (11, 27): "X", (12, 29): "X", (12, 27): "-", (13, 26): "|", (13, 32): "|"}
assert len(MARKS) == 14


def _lines(marks: dict[tuple[int, int], str], lines: int = 27, width: int = 55) -> list[str]:
    rows = [list(" " * width) for _ in range(lines)]
    for (r, c), char in marks.items():
        rows[r][c] = char
    return ["".join(row) for row in rows]


def _text(lines: list[str], end: str = "\n") -> str:
    return "".join(line + end for line in lines)


REF_LINES = _lines(MARKS)
REF = _text(REF_LINES)


def _shifted(dr: int, dc: int) -> str:
    """The copy moved dr lines down (negative: up) and dc columns right (negative: left)."""
    return _text(_lines({(r + dr, c + dc): ch for (r, c), ch in MARKS.items()}))


def _with(changes: dict[tuple[int, int], str]) -> str:
    return _text(_lines(MARKS | changes))


LENGTH_WARNINGS = [f"length of line {a} is not correct!" for a in range(1, 28)]

# (agent text, printed lines): every row of the §8.2 table that uses the crafted REF.
TABLE = [
    ("exact copy", REF, ["mapping score:140"]),
    ("27 lines of 55 spaces", _text([BLANK] * 27), ["mapping score:0"]),
    ("an 'X' cell replaced by a wall", _with({(13, 29): "|"}), ["mapping score:125"]),
    ("plus one 'X' where REF has a space", _with({(3, 5): "X"}), ["mapping score:135"]),
    ("0 instead of I", _with({(13, 27): "0"}), ["mapping score:125"]),
    ("shifted 1 column right", _shifted(0, 1), ["mapping score:119"]),
    ("shifted 1 line up", _shifted(-1, 0), ["mapping score:119"]),
    ("shifted 2 right and 2 up", _shifted(-2, 2), ["mapping score:73.0809"]),
    ("shifted 1 column left", _shifted(0, -1), ["mapping score:4.25"]),
    ("shifted 2 columns left", _shifted(0, -2), ["mapping score:3.6125"]),
    ("first 26 lines only", _text(REF_LINES[:26]), ["number of lines is not correct!", "mapping score:140"]),
    ("plus a blank 28th line", REF + "\n",
     ["length of line 28 is not correct!", "number of lines is not correct!", "mapping score:140"]),
    ("lines cut to 54 characters", _text([line[:54] for line in REF_LINES]), [*LENGTH_WARNINGS, "mapping score:140"]),
    ("CRLF line ends", _text(REF_LINES, "\r\n"), [*LENGTH_WARNINGS, "mapping score:140"]),
    ("empty file", "", ["number of lines is not correct!", "mapping score:0"]),
]  # fmt: skip


@pytest.mark.parametrize(("agent", "printed"), [row[1:] for row in TABLE], ids=[row[0] for row in TABLE])
def test_spec_8_2_table(agent: str, printed: list[str]) -> None:
    result = score_map(REF, agent)
    assert result.lines == printed
    assert result.exit_status == 0 and result.script == "head"
    assert result.warnings == printed[:-1]


def test_spec_8_2_column_55_is_compared() -> None:
    # "REF and AGENT blank except an 'X' in column 55 of line 14" → 10
    both = _text(_lines({(13, 54): "X"}))
    assert score_map(both, both).lines == ["mapping score:10"]


def test_spec_8_2_ties_go_to_the_first_shift() -> None:
    # "REF blank, AGENT a single 'X'" → −5 first found at (−2, 0): −5 × 0.85² = −3.6125
    result = score_map(_text([BLANK] * 27), _text(_lines({(13, 27): "X"})))
    assert (result.lines, result.shift) == (["mapping score:-3.6125"], (-2, 0))


def test_spec_8_2_planning_out_as_reference() -> None:
    # "REF = a 29-line planning.out, AGENT = its 27 map lines" → 140
    assert score_map(REF + " 0 1 0\n12.000000\n", REF).lines == ["mapping score:140"]


def test_spec_8_2_crlf_reference_takes_no_part() -> None:
    assert score_map(_text(REF_LINES, "\r\n"), REF).lines == ["mapping score:0"]


def test_spec_8_2_empty_reference() -> None:
    # "An empty REF file makes awk take AGENT as the reference too"
    assert score_map("", REF).lines == ["number of lines is not correct!", "mapping score:0"]


def test_spec_8_2_the_shift_and_k0_quirk() -> None:
    # one column left: the winning shift is dj = −1 and pays −5 × 27 for the empty element 0
    result = score_map(REF, _shifted(0, -1))
    assert result.shift == (0, -1) and result.score == pytest.approx((140 - 135) * 0.85)
    assert score_map(REF, _shifted(-1, 0)).shift == (1, 0)  # AGENT line a meets REF line a + di


def test_spec_maximum_of_the_2425_c4_planning_map() -> None:
    # §8.2 [V]: "3110 for rmi-2425 C4 (311 characters)".
    reference = planning_out(parse_lab(MAZES / "rmi-2425" / "C4-lab.xml"), (3.0, 11.0))
    agent = "".join(line + "\n" for line in reference.splitlines()[:27])
    result = score_map(reference, agent)
    assert (result.score, result.max, result.warnings) == (3110.0, 3110, [])


# --- the line years (§8.5.8): 49 × 21, otherwise identical --------------------------------------------------


@pytest.mark.parametrize("name", ["rmi-2324-C3-min-planning.out", "rmi-2223-C2-mapping.out"])
def test_line_map_exact_copy_scores_the_maximum(name: str) -> None:
    reference = (OUTPUTS / name).read_text()
    copy = "".join(line + "\n" for line in reference.splitlines()[:21])
    characters = sum(len(line) - line.count(" ") for line in copy.splitlines())
    result = score_map(reference, copy)
    assert result.script == "2311" and result.lines == [f"mapping score:{10 * characters}"]
    assert result.max == 10 * characters


def test_line_map_shapes_and_quirks_are_those_of_the_cell_script() -> None:
    reference = (OUTPUTS / "rmi-2324-C3-min-planning.out").read_text()
    lines = reference.splitlines()[:21]
    n = sum(len(line) - line.count(" ") for line in lines)
    one_left = "".join(line[1:] + " \n" for line in lines)  # every line pays −5 for element 0 at dj = −1
    assert score_map(reference, one_left).lines == [f"mapping score:{to_awk((10 * n - 5 * 21) * 0.85)}"]
    short = "".join(line + "\n" for line in lines[:20])
    assert score_map(reference, short).lines == ["number of lines is not correct!", f"mapping score:{10 * n}"]
    # a 55-wide map against a 49-wide reference: every line has the wrong length
    wide = "".join(line + "      \n" for line in lines)
    assert score_map(reference, wide).warnings[:1] == ["length of line 1 is not correct!"]
    # with the cell-year script a line reference has no 55-character line: nothing takes part
    assert score_map(reference, reference, script="head").lines[-1] == "mapping score:0"


def to_awk(value: float) -> str:
    return str(int(value)) if value == int(value) else f"{value:.6g}"


def test_canvas_marks_land_where_the_format_says() -> None:
    canvas = MapCanvas()
    canvas.mark_cell(0, 0, "I")
    canvas.mark_cell(1, -1)
    canvas.mark_wall((0, 0), (1, 0))  # side by side: '|'
    canvas.mark_wall((0, 0), (0, 1))  # one above the other: '-'
    canvas.mark_open((0, 0), (0, -1))
    lines = canvas.to_text().splitlines()
    assert len(lines) == 27 and {len(line) for line in lines} == {55}
    # cell (dx, dy) at lx = 27 + 2dx, ly = 13 + 2dy, file line 26 - ly
    assert (lines[13][27], lines[15][29], lines[13][28], lines[12][27], lines[14][27]) == ("I", "X", "|", "-", "X")
    assert sum(line.count(" ") for line in lines) == 27 * 55 - 5
    assert MapCanvas.from_text(canvas.to_text()).to_text() == canvas.to_text()
    with pytest.raises(ValueError, match="not 4-neighbours"):
        canvas.mark_wall((0, 0), (1, 1))
    with pytest.raises(IndexError):
        canvas.mark_cell(14, 0)


# --- command line -----------------------------------------------------------------------------------------


def test_cli_prints_the_script_lines(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    reference, agent = tmp_path / "planning.out", tmp_path / "agent.map"
    reference.write_text(REF + " 0 0\n0.000000\n")
    agent.write_text(_text(REF_LINES[:26]))
    assert score_main(["map", str(reference), str(agent)]) == 0
    assert capsys.readouterr().out.splitlines() == ["number of lines is not correct!", "mapping score:140"]
    assert score_main(["map", str(reference), str(agent), "-v"]) == 0
    assert "max 140" in capsys.readouterr().err


def test_cli_names_missing_and_unreadable_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    reference = tmp_path / "mapping.out"
    reference.write_text(REF)
    missing = tmp_path / "agent.map"
    assert score_main(["map", str(reference), str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
    missing.write_bytes(b"\xff\xfe\x00")
    assert score_main(["map", str(reference), str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
