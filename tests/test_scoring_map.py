"""The map score against mapping_score.awk's rules (spec §8.2, §13 item 12); expected numbers by hand."""

from __future__ import annotations

from pathlib import Path

import pytest

from ciberrato_gym.formats import parse_lab
from ciberrato_gym.scoring.cli import score_main
from ciberrato_gym.scoring.mapfile import MapCanvas
from ciberrato_gym.scoring.mapscore import score_map
from ciberrato_gym.scoring.reference import planning_out

MAZES = Path(__file__).resolve().parents[1] / "ciberrato_gym" / "mazes"
BLANK = " " * 55

# A small reference: nine characters, far apart, so that no shift but the right one aligns any.
MARKS = {(5, 10): "X", (5, 11): "|", (9, 20): "-", (13, 27): "I", (13, 29): "X", (17, 40): "X", (20, 5): "|"}
MARKS |= {(21, 30): "-", (22, 50): "X"}


def _text(marks: dict[tuple[int, int], str], lines: int = 27, width: int = 55) -> str:
    rows = [list(" " * width) for _ in range(lines)]
    for (r, c), char in marks.items():
        rows[r][c] = char
    return "".join("".join(row) + "\n" for row in rows)


REFERENCE = _text(MARKS)


def test_perfect_map_scores_the_maximum() -> None:
    result = score_map(REFERENCE, REFERENCE)
    assert (result.score, result.max, result.shift, result.warnings) == (90.0, 90, (0, 0), [])


def test_blank_map_scores_zero() -> None:
    assert score_map(REFERENCE, _text({})).score == 0.0


def test_partial_and_wrong_characters() -> None:
    agent = dict(MARKS)
    del agent[(5, 10)], agent[(22, 50)]  # two unknown: 0 each
    agent[(13, 29)] = "|"  # one wrong: -5
    agent[(1, 1)] = "X"  # one where the reference is blank: -5
    # 6 right (+60), 2 wrong (-10)
    assert score_map(REFERENCE, _text(agent)).score == 50.0


def test_shifted_map_is_found_and_discounted() -> None:
    shifted = {(r + 1, c - 2): char for (r, c), char in MARKS.items()}  # one row down, two columns left
    result = score_map(REFERENCE, _text(shifted))
    # the agent's (r, c) is compared with the reference's (r + di, c + dj): di = -1, dj = +2
    assert result.shift == (-1, 2)
    assert result.score == pytest.approx(90 * 0.85**3)


def test_best_shift_is_chosen_after_the_discount() -> None:
    # 19 characters right unshifted (set A), 20 right when shifted one column (set B), spaced 4
    # apart so that no other shift aligns any. (0, 0): 19 × 10 − 20 × 5 = 90; (0, +1): 20 × 10 −
    # 19 × 5 = 105, × 0.85 = 89.25. The best *discounted* score wins: 90 at (0, 0) (taking the best
    # raw score first and discounting it afterwards would give 89.25).
    cols = range(2, 42, 4)
    set_a = {(3, c): "X" for c in cols} | {(7, c): "-" for c in cols[:9]}
    set_b = {(15, c): "|" for c in cols} | {(20, c): "X" for c in cols}
    reference = _text(set_a | {(r, c + 1): ch for (r, c), ch in set_b.items()})
    result = score_map(reference, _text(set_a | set_b))
    assert (result.score, result.shift) == (90.0, (0, 0))


def test_last_column_is_never_compared() -> None:
    reference = _text({(13, 27): "I", (4, 54): "X"})
    agent = _text({(13, 27): "I", (4, 54): "X"})
    result = score_map(reference, agent)
    assert result.max == 20  # the maximum counts it ...
    assert result.score == 10.0  # ... but the script's bounds check never compares column 55


def test_out_of_range_shift_only_scores_what_stays_inside() -> None:
    # Best at di = +1: three matches (+30); the '-' in the last line then looks outside the map
    # and is not compared (it would cost 5 if it were): 30 × 0.85 = 25.5.
    reference = _text({(1, 10): "X", (1, 14): "X", (1, 18): "X"})
    agent = _text({(0, 10): "X", (0, 14): "X", (0, 18): "X", (26, 30): "-"})
    result = score_map(reference, agent)
    assert (result.score, result.shift) == (pytest.approx(25.5), (1, 0))


def test_wrong_shape_warns_and_scores_what_is_there() -> None:
    short = _text({(5, 10): "X", (5, 11): "|"}, lines=26)
    result = score_map(REFERENCE, short)
    assert result.score == 20.0
    assert any("26 lines" in w for w in result.warnings)
    lines = REFERENCE.splitlines()
    lines[3] = lines[3][:40]
    result = score_map(REFERENCE, "\n".join(lines) + "\n")
    assert result.score == 90.0
    assert result.warnings == ["agent map line 4 has 40 characters, expected 55"]


def test_planning_out_is_accepted_as_reference() -> None:
    as_planning = REFERENCE + " 0 1 0\n12.000000\n"
    assert score_map(as_planning, REFERENCE) == score_map(REFERENCE, REFERENCE)


def test_spec_maximum_of_the_2425_c4_planning_map() -> None:
    # §8.2 [V]: "3110 for rmi-2425 C4 (311 characters)".
    reference = planning_out(parse_lab(MAZES / "rmi-2425" / "C4-lab.xml"), (3.0, 11.0))
    agent = "".join(line + "\n" for line in reference.splitlines()[:27])
    result = score_map(reference, agent)
    assert (result.score, result.max, result.warnings) == (3110.0, 3110, [])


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


def test_cli_prints_the_official_last_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    reference, agent = tmp_path / "planning.out", tmp_path / "agent.map"
    reference.write_text(REFERENCE + " 0 0\n0.000000\n")
    agent.write_text(_text({(r + 1, c): ch for (r, c), ch in MARKS.items()}))
    assert score_main(["map", str(reference), str(agent)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "mapping score:76.5"  # 90 × 0.85
    assert "max: 90" in out


def test_cli_names_missing_and_unreadable_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    reference = tmp_path / "mapping.out"
    reference.write_text(REFERENCE)
    missing = tmp_path / "agent.map"
    assert score_main(["map", str(reference), str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
    missing.write_bytes(b"\xff\xfe\x00")
    assert score_main(["map", str(reference), str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
