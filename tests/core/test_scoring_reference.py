"""mapping.out / planning.out against the real simulator's files (spec §8.2–8.3) and hand-built labs.

The real files are the shipped reference data (reference/reference-outputs), through conftest's ``shared_dir``.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import pytest
from conftest import LABS_DIR, SHARED_DIR
from hypothesis import given, settings
from hypothesis import strategies as st

from ciberrato_gym.formats import Beacon, Lab, Row, Target, Wall, parse_grid, parse_lab
from ciberrato_gym.scoring.cli import reference_main
from ciberrato_gym.scoring.control import c1_loop
from ciberrato_gym.scoring.reference import (
    best_tour,
    mapping_out,
    planning_out,
    reference_file,
    reference_map,
    shortest_closed_tour,
)

MAZES = Path(__file__).resolve().parents[2] / "ciberrato_gym" / "mazes"
START = (3.0, 11.0)
BLANK = " " * 55


def _reference_table(shared_dir: Path) -> list[tuple[str, str, str, int]]:
    """(output file, lab, grid, scoring) rows of reference-outputs/README.md's table."""
    text = (shared_dir / "reference-outputs" / "README.md").read_text()
    pattern = r"^\|\s*(\S+\.out)\s*\|\s*labs/(\S+)\s*\|\s*labs/(\S+)\s*\|\s*labs/\S+\s*\|\s*(\d)"
    rows = [(name, lab, grid, int(mode)) for name, lab, grid, mode in re.findall(pattern, text, re.MULTILINE)]
    assert rows, "the README table was not found"
    return rows


def test_every_reference_file_is_byte_identical(shared_dir: Path) -> None:
    rows = _reference_table(shared_dir)
    listed = {name for name, _, _, _ in rows}
    on_disk = {p.name for p in (shared_dir / "reference-outputs").glob("*.out")}
    assert listed == on_disk  # no reference output escapes the comparison
    assert {mode for *_, mode in rows} == {2, 3, 5, 6}
    for name, lab_file, grid_file, mode in rows:
        lab = parse_lab(shared_dir / "labs" / lab_file)
        grid = parse_grid(shared_dir / "labs" / grid_file)
        expected = (shared_dir / "reference-outputs" / name).read_bytes()
        file_name, text = reference_file(mode, lab, grid)
        assert name.endswith(file_name) and text.encode() == expected, name


def test_cli_writes_the_reference_bytes(shared_dir: Path, tmp_path: Path) -> None:
    for name, lab_file, grid_file, mode in _reference_table(shared_dir):
        out = tmp_path / name
        argv = ["--lab", str(shared_dir / "labs" / lab_file), "--grid", str(shared_dir / "labs" / grid_file)]
        assert reference_main([*argv, "--scoring", str(mode), "-o", str(out)]) == 0
        assert out.read_bytes() == (shared_dir / "reference-outputs" / name).read_bytes(), name


def test_labs_giving_identical_files() -> None:
    # README: the rmi-2324 C3 and C4 labs give the same planning.out; rmi-2223 C2 and C3 the same mapping.out
    shared_dir = SHARED_DIR
    labs, grid = shared_dir / "labs", parse_grid(shared_dir / "labs" / "rmi-2324" / "C4-grid.xml")
    expected = (shared_dir / "reference-outputs" / "rmi-2324-C3-planning.out").read_text()
    assert reference_file(6, parse_lab(labs / "rmi-2324" / "C4-lab.xml"), grid) == ("planning.out", expected)
    expected = (shared_dir / "reference-outputs" / "rmi-2223-C2-mapping.out").read_text()
    grid = parse_grid(labs / "rmi-2223" / "C3-grid.xml")
    assert reference_file(5, parse_lab(labs / "rmi-2223" / "C3-lab.xml"), grid) == ("mapping.out", expected)


def test_beacon_off_the_line_network_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    # §8.5.6: --scoring 6 on rmi-2223 C1 aborts; its beacons are at (5, 10), (16, 9) and (9, 6)
    lab_file, grid_file = LABS_DIR / "rmi-2223" / "C1-lab.xml", LABS_DIR / "rmi-2223" / "C1-grid.xml"
    with pytest.raises(ValueError, match=r"beacon 0 at \(5, 10\)"):
        reference_file(6, parse_lab(lab_file), parse_grid(grid_file))
    assert reference_main(["--lab", str(lab_file), "--grid", str(grid_file), "--scoring", "6"]) == 2
    err = capsys.readouterr().err
    assert "beacon 0 at (5, 10)" in err and len(err.strip().splitlines()) == 1
    assert reference_file(5, parse_lab(lab_file), parse_grid(grid_file))[0] == "mapping.out"  # mode 5 is fine


@pytest.mark.parametrize("mode", [0, 1, 4, 7])
def test_modes_without_a_reference_file(mode: int, capsys: pytest.CaptureFixture[str]) -> None:
    lab, grid = MAZES / "rmi-2425" / "C4-lab.xml", MAZES / "rmi-2425" / "C4-grid.xml"
    assert reference_file(mode, parse_lab(lab), START) is None
    assert reference_main(["--lab", str(lab), "--grid", str(grid), "--scoring", str(mode)]) == 2
    err = capsys.readouterr().err
    assert f"--scoring {mode} writes no reference file" in err and len(err.strip().splitlines()) == 1


def test_cli_names_a_missing_lab(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nope-lab.xml"
    grid = MAZES / "rmi-2425" / "C4-grid.xml"
    assert reference_main(["--lab", str(missing), "--grid", str(grid), "--scoring", "3"]) == 2
    assert str(missing) in capsys.readouterr().err


def test_spec_tour_of_the_2425_c4_lab() -> None:
    # §8.3: "For the rmi-2425 C4 lab the tour is 0 1 3 2 0 with length 96."
    lab = parse_lab(MAZES / "rmi-2425" / "C4-lab.xml")
    assert best_tour(lab, START) == ([0, 1, 3, 2, 0], 96.0)
    assert planning_out(lab, START).splitlines()[27:] == [" 0 1 3 2 0", "96.000000"]


# --- hand-built labs --------------------------------------------------------------------------------------


def _lab(rows: dict[int, str] | None = None, targets: tuple[tuple[float, float], ...] = ()) -> Lab:
    layout = tuple(Row(pos, pattern) for pos, pattern in (rows or {}).items())
    return Lab("hand", 28.0, 14.0, (), tuple(Target(x, y, 1.0) for x, y in targets), layout)


def _put(line: str, chars: dict[int, str]) -> str:
    out = list(line)
    for lx, char in chars.items():
        out[lx] = char
    return "".join(out)


def _open_arena() -> list[str]:
    """The expected map of a 14×7 arena without inner walls, start cell (1, 5), derived by hand.

    Cells sit at lx = 25 + 2i, ly = 3 + 2j (file line 26 − ly): cell lines are |XXX…X| from
    lx 24 to 52, the lines between them X at odd lx, the border lines - at odd lx.
    """
    border = " " * 25 + " ".join("-" * 14) + "   "
    cells = " " * 24 + "|" + "X" * 27 + "|" + "  "
    gaps = " " * 25 + " ".join("X" * 14) + "   "
    lines = [BLANK] * 10 + [border]
    for j in reversed(range(7)):
        lines.append(cells)
        if j:
            lines.append(gaps)
    return lines + [border, BLANK, BLANK]


def test_open_arena_map() -> None:
    expected = _open_arena()
    expected[13] = _put(expected[13], {27: "I"})
    assert reference_map(_lab(), START) == expected
    assert mapping_out(_lab(), START) == "".join(line + "\n" for line in expected)


def test_enclosed_cells_stay_blank_and_their_inner_wall_is_erased() -> None:
    # Cells (5, 3) and (6, 3) walled in, with a wall between them too.
    cell_row = [" "] * 41
    for c in (14, 17, 20):  # '|' after cells 4, 5 and 6
        cell_row[c] = "|"
    under = " " * 15 + "--+--" + " " * 21  # '-' under cells 5 and 6
    lab = _lab({6: "".join(cell_row), 5: under, 7: under})
    expected = _open_arena()
    expected[13] = _put(expected[13], {27: "I"})
    # cell row j = 3 is file line 17; cells 5, 6 at lx 35, 37; walls at lx 34, 36 (erased), 38
    expected[17] = _put(expected[17], {34: "|", 35: " ", 36: " ", 37: " ", 38: "|"})
    for line in (16, 18):  # the separators above and below them
        expected[line] = _put(expected[line], {35: "-", 37: "-"})
    assert reference_map(lab, START) == expected


def test_planning_digits_and_a_start_elsewhere() -> None:
    # Targets at cells (1, 5) (the start), (13, 0) and (0, 6): the tour is 0 → 1 → 2 → 0.
    lab = _lab(targets=((3, 11), (27, 1), (1, 13)))
    lines = planning_out(lab, START).splitlines()
    assert lines[13][27] == "0" and lines[23][51] == "1" and lines[11][25] == "2"
    # Manhattan distances: 0-1: 12+5 = 17, 1-2: 13+6 = 19, 2-0: 1+1 = 2 steps; 38 steps of 2.
    assert lines[27:] == [" 0 1 2 0", "76.000000"]
    moved = reference_map(lab, (27.0, 1.0))  # starting in cell (13, 0): that cell is the centre
    assert moved[13][27] == "I" and moved[13][28] == "|" and moved[14][27] == "-"


def test_tour_edge_cases() -> None:
    assert best_tour(_lab(), START) == ([], 0.0)
    assert planning_out(_lab(), START).splitlines()[27:] == ["", "0.000000"]
    assert best_tour(_lab(targets=((3, 11),)), START) == ([0, 0], 0.0)
    # A target walled into cell (13, 6) is left out of the tour; its digit is still drawn.
    walled = {12: " " * 38 + "|  ", 11: " " * 39 + "--"}
    lab = _lab(walled, targets=((3, 11), (27, 13), (7, 11)))
    assert best_tour(lab, START) == ([0, 2, 0], 8.0)
    lines = planning_out(lab, START).splitlines()
    assert lines[11][51] == "1" and lines[11][49] == "X" and lines[11][50] == "|"


def test_ties_take_the_lexicographically_first_tour() -> None:
    # Symmetric targets left and right of the start's column: 0 1 2 0 and 0 2 1 0 tie.
    lab = _lab(targets=((3, 11), (1, 11), (5, 11)))
    assert best_tour(lab, START) == ([0, 1, 2, 0], 8.0)


def test_c1_loops_of_the_shared_labs(shared_dir: Path) -> None:
    # §8.1's loop lengths (40, 52) were computed by this code, not measured: the rule itself is
    # checked on the shipped labs (test_scoring_control.py); the shared labs walk the same loops.
    from ciberrato_gym.resources import preset

    for year, order in (("rmi-2425", "2425"), ("rmi-2122", "2122")):
        shared = parse_lab(shared_dir / "labs" / year / "C1-lab.xml")
        assert c1_loop(shared, START, order) == c1_loop(parse_lab(preset(year, "C1")[0]), START, order)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=1, max_size=7))
def test_exact_tour_equals_the_first_brute_force_minimum(points: list[tuple[int, int]]) -> None:
    # Manhattan distances on a tiny grid: many ties, so the tie-break is exercised too.
    dist = [[abs(a[0] - b[0]) + abs(a[1] - b[1]) for b in points] for a in points]
    best: tuple[list[int], int] | None = None
    for perm in itertools.permutations(range(1, len(points))):  # lexicographic order
        tour = [0, *perm, 0]
        length = sum(dist[a][b] for a, b in zip(tour, tour[1:]))
        if best is None or length < best[1]:
            best = (tour, length)
    assert shortest_closed_tour(dist) == best


# --- hand-built line labs (§8.5.6) ---------------------------------------------------------------------------

LINE_HALF_WIDTH = 0.1  # the line strips of the official labs are 0.2 wide


def _strip(a: tuple[float, float], b: tuple[float, float]) -> Wall:
    """A painted line (height 0) from a to b, 0.2 wide."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    norm = (dx * dx + dy * dy) ** 0.5
    nx, ny = -dy / norm * LINE_HALF_WIDTH, dx / norm * LINE_HALF_WIDTH
    corners = ((a[0] + nx, a[1] + ny), (a[0] - nx, a[1] - ny), (b[0] - nx, b[1] - ny), (b[0] + nx, b[1] + ny))
    return Wall(corners, 0.0)


def _line_lab(lines: list[tuple[tuple[float, float], tuple[float, float]]], beacons: list[tuple[float, float]]) -> Lab:
    return Lab("line", 28.0, 14.0, tuple(Beacon(x, y) for x, y in beacons), tuple(Target(x, y) for x, y in beacons),
               tuple(_strip(a, b) for a, b in lines))  # fmt: skip


def _blank_line_map(chars: dict[tuple[int, int], str]) -> str:
    """A 49 × 21 map with ``chars`` at (lx, ly), ly = 0 the bottom line."""
    rows = [[" "] * 49 for _ in range(21)]
    for (lx, ly), char in chars.items():
        rows[20 - ly][lx] = char
    return "".join("".join(row) + "\n" for row in rows)


def test_line_map_of_two_separate_lines_and_the_no_tour_case() -> None:
    # Start (4, 10): node (4, 10) at (24, 10). A line (4, 10)-(8, 10) and one (16, 4)-(20, 4); beacons at
    # (4, 10), (8, 10) and (16, 4): the third is on the separate piece, FLT_MAX away, so no tour beats
    # 2147483647 and the tour line is empty.
    lab = _line_lab([((4, 10), (8, 10)), ((16, 4), (20, 4))], [(4, 10), (8, 10), (16, 4)])
    # node (2cx, 2cy) at (2(cx - 2) + 24, 2(cy - 5) + 10): (8, 10) → (28, 10), (16, 4) → (36, 4)
    lines = {(25, 10): "-", (27, 10): "-", (37, 4): "-", (39, 4): "-"}
    assert reference_file(5, lab, (4.0, 10.0)) == ("mapping.out", _blank_line_map(lines | {(24, 10): "I"}))
    digits = {(24, 10): "0", (28, 10): "1", (36, 4): "2"}
    expected = _blank_line_map(lines | digits) + "\n2147483647.000000\n"
    assert reference_file(6, lab, (4.0, 10.0)) == ("planning.out", expected)


def test_line_map_crossing_diagonals_show_a_backslash_and_cost_2_sqrt_2() -> None:
    # Diagonals (6, 10)-(8, 12) and (6, 12)-(8, 10) cross in one square: both passes write (25, 11), the
    # '\\' pass runs last. Beacons (6, 10) and (8, 12): the tour 0 1 0 is two diagonal links, 4√2.
    lab = _line_lab([((6, 10), (8, 12)), ((6, 12), (8, 10))], [(6, 10), (8, 12)])
    text = reference_file(6, lab, (6.0, 10.0))[1]
    assert text == _blank_line_map({(25, 11): "\\", (24, 10): "0", (26, 12): "1"}) + " 0 1 0\n5.656854\n"


def test_line_map_with_one_beacon_has_no_tour_lines() -> None:
    lab = _line_lab([((4, 10), (6, 10))], [(4, 10)])
    assert reference_file(6, lab, (4.0, 10.0))[1] == _blank_line_map({(25, 10): "-", (24, 10): "0"})


def test_line_map_is_centred_on_the_node_below_left_of_the_start() -> None:
    # §8.5.6: for a start (5, 10) the centre is node (4, 10); a start (5.9, 11.9) gives the same
    lab = _line_lab([((4, 10), (6, 10))], [(4, 10)])
    assert (
        reference_file(5, lab, (5.0, 10.0))
        == reference_file(5, lab, (5.9, 11.9))
        == reference_file(5, lab, (4.0, 10.0))
    )
