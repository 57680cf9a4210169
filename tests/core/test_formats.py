"""Lab, Grid and Parameters XML (spec §6, §7): official files, Row geometry, writers, errors."""

from __future__ import annotations

import math
import re

import pytest
from conftest import (
    DATA_DIR,
    LABS_DIR,
    REFERENCE_LOG,
    file_id,
    lab_xml,
    make_lab,
    rect,
    row_walls,
    shared_files,
    signed_area,
    wall_xml,
)

from ciberrato_gym.formats import (
    FormatError,
    SimParams,
    grid_to_xml,
    lab_to_xml,
    params_to_xml,
    parse_grid,
    parse_lab,
    parse_params,
)

LAB_FILES = [p for p in shared_files("labs/**/*.xml") if "-grid" not in p.name and "-config" not in p.name]
GRID_FILES = shared_files("labs/**/*-grid*.xml")
CONFIG_FILES = shared_files("labs/**/*-config*.xml")


def corners_of(wall) -> list[tuple[float, float]]:
    """A wall's corners as a sorted list rounded to 1e-9, for order-free comparison."""
    return sorted((round(x, 9), round(y, 9)) for x, y in wall.corners)


def blank(n: int = 41) -> list[str]:
    return [" "] * n


def pattern(marks: dict[int, str], n: int = 41) -> str:
    """A Row pattern of ``n`` characters with the given characters at the given columns."""
    chars = blank(n)
    for c, ch in marks.items():
        chars[c] = ch
    return "".join(chars)


def dashes(*cells: int, n: int = 41) -> str:
    """A pattern with ``--`` in the slot of each cell and ``+`` at every separator."""
    marks = {3 * i + 2: "+" for i in range(n // 3)}
    for i in cells:
        marks[3 * i] = marks[3 * i + 1] = "-"
    return pattern(marks, n)


# --- every official file parses --------------------------------------------------------------------


@pytest.mark.parametrize("path", LAB_FILES, ids=file_id)
def test_every_shared_lab_parses_with_arena_and_targets(path):
    lab = parse_lab(path)
    assert lab.width == 28 and lab.height == 14  # every rmi lab (§1)
    assert lab.targets, "every official lab has targets"
    assert len(lab.beacons) == len(lab.targets)  # beacon i and target i share a position (§7.1)
    for beacon, target in zip(lab.beacons, lab.targets):
        assert (beacon.x, beacon.y) == (target.x, target.y)


@pytest.mark.parametrize("path", GRID_FILES, ids=file_id)
def test_every_shared_grid_parses_despite_its_stray_text(path):
    text = path.read_text()
    assert '\\n"' in text  # precondition: the official files' stray text node (§7.3)
    grid = parse_grid(path)
    assert len(grid.positions) == text.count("<Position")
    for p in grid.positions:
        assert 0 < p.x < 28 and 0 < p.y < 14


@pytest.mark.parametrize("path", CONFIG_FILES, ids=file_id)
def test_every_shared_config_parses_with_the_common_values_of_6_2(path):
    p = parse_params(path)
    assert p.cycle_time == 50 and p.key_time == 5000
    assert (p.beacon_noise, p.obstacle_noise, p.motors_noise) == (2.0, 0.1, 1.5)
    assert (p.gps_lin_noise, p.gps_dir_noise, p.n_requests_per_cycle) == (0.0, 0.0, 0)
    assert p.sim_time in (5000, 1500, 800)


def test_the_shared_globs_found_the_official_files():
    assert len(LAB_FILES) >= 25 and len(GRID_FILES) >= 15 and len(CONFIG_FILES) >= 15


# --- §6.2 per-challenge configuration values -------------------------------------------------------


@pytest.mark.parametrize(
    ("config", "sim_time", "compass_noise", "gps", "compass", "beacon", "aperture", "wall_penalty"),
    [
        ("rmi-2425/C1-config.xml", 5000, 0.0, False, False, False, math.pi, 5.0),
        ("rmi-2425/C2-config.xml", 5000, 0.0, True, True, True, math.pi, 0.0),
        ("rmi-2425/C3-config.xml", 5000, 0.0, True, True, True, math.pi, 0.0),
        ("rmi-2425/C4-config.xml", 5000, 2.0, False, True, True, math.pi, 0.0),
        ("rmi-2122/C5-config.xml", 5000, 2.0, False, False, True, 1.5708, 0.0),
        ("rmi-2324/C2-config-min.xml", 800, 0.0, True, True, False, math.pi, 0.0),
    ],
)
def test_challenge_configs_match_the_table_of_6_2(
    config, sim_time, compass_noise, gps, compass, beacon, aperture, wall_penalty
):
    p = parse_params(LABS_DIR / config)
    assert p.sim_time == sim_time
    assert p.compass_noise == compass_noise
    assert (p.gps, p.compass_sensor, p.beacon_sensor) == (gps, compass, beacon)
    assert p.beacon_aperture == pytest.approx(aperture, abs=1e-4)
    assert p.collision_wall_penalty == wall_penalty


# --- Row decoding, §7.2 ----------------------------------------------------------------------------


def test_horizontal_run_is_merged_into_one_rectangle_with_vertices_only_at_its_ends():
    walls = row_walls(1, dashes(0, 1, 2))
    assert len(walls) == 1
    assert corners_of(walls[0]) == sorted(rect(0, 1.9, 6, 2.1))
    assert all(x in (0, 6) for x, _ in walls[0].corners)  # no vertex at the inner cell borders x = 2, 4


def test_horizontal_run_is_closed_by_a_space_at_a_cell_column():
    # cells 1 and 2 hold '-', cell 3 a space: the run covers x in [2, 6] at y = 4 (Pos 3)
    walls = row_walls(3, dashes(1, 2))
    assert [corners_of(w) for w in walls] == [sorted(rect(2, 3.9, 6, 4.1))]


def test_two_runs_separated_by_a_gap_make_two_rectangles():
    walls = row_walls(5, dashes(0, 2, 3))
    assert sorted(corners_of(w) for w in walls) == sorted([sorted(rect(0, 5.9, 2, 6.1)), sorted(rect(4, 5.9, 8, 6.1))])


def test_run_reaching_column_39_closes_there_at_the_arena_edge():
    walls = row_walls(11, dashes(12, 13))
    assert [corners_of(w) for w in walls] == [sorted(rect(24, 11.9, 28, 12.1))]


def test_run_of_one_cell_starting_at_column_39():
    walls = row_walls(11, pattern({39: "-", 40: "-"}))
    assert [corners_of(w) for w in walls] == [sorted(rect(26, 11.9, 28, 12.1))]


@pytest.mark.parametrize("text", ["--+--", "   --+--", "  +  +--+--"], ids=["from-0", "from-3", "from-6"])
def test_run_still_open_when_a_short_string_ends_is_dropped(text):
    assert row_walls(1, text) == ()


def test_run_open_at_column_39_holding_decoration_is_dropped():
    assert row_walls(1, pattern({36: "-", 37: "-", 39: "X", 40: "X"})) == ()


def test_decoration_at_a_cell_column_neither_opens_nor_closes_a_run():
    # '-' at cell 0, 'X' at cell 1 (keeps the run open), '-' at cell 2, space at cell 3
    walls = row_walls(1, pattern({0: "-", 1: "-", 3: "X", 4: "X", 6: "-", 7: "-"}))
    assert [corners_of(w) for w in walls] == [sorted(rect(0, 1.9, 6, 2.1))]
    # 'X' at cell 0 does not open one: the run starts at cell 1
    walls = row_walls(1, pattern({0: "X", 3: "-", 4: "-"}))
    assert [corners_of(w) for w in walls] == [sorted(rect(2, 1.9, 4, 2.1))]


def test_separators_plus_and_decoration_make_no_wall():
    assert row_walls(3, pattern({2: "+", 5: "+", 9: "H", 10: "T"})) == ()


def test_vertical_bars_make_rectangles_at_two_thirds_of_column_plus_one():
    walls = row_walls(4, pattern({2: "|", 5: "|", 38: "|"}))
    expected = [sorted(rect(x - 0.1, 4, x + 0.1, 6)) for x in (2, 4, 26)]  # x = 2(c+1)/3
    assert sorted(corners_of(w) for w in walls) == sorted(expected)


def test_vertical_bar_is_accepted_in_an_odd_row_too():
    walls = row_walls(3, pattern({5: "|"}))
    assert len(walls) == 1
    assert sorted({round(x, 9) for x, _ in walls[0].corners}) == [3.9, 4.1]


@pytest.mark.parametrize(
    ("char", "start", "end"),
    [("/", (4, 2), (6, 4)), ("\\", (4, 4), (6, 2))],
    ids=["slash", "backslash"],
)
def test_diagonals_are_strips_0_2_wide_between_the_cell_corners(char, start, end):
    walls = row_walls(2, pattern({6: char}))  # c = 6: x from 2c/3 = 4 to 6
    assert len(walls) == 1
    corners = walls[0].corners
    assert len(corners) == 4
    (sx, sy), (ex, ey) = start, end
    length = math.hypot(ex - sx, ey - sy)
    nx, ny = -(ey - sy) / length, (ex - sx) / length  # unit normal of the centre line
    offsets = sorted(round((x - sx) * nx + (y - sy) * ny, 9) for x, y in corners)
    assert offsets == [-0.1, -0.1, 0.1, 0.1]  # every corner 0.1 off the centre line: 0.2 wide
    along = sorted(round(((x - sx) * (ex - sx) + (y - sy) * (ey - sy)) / length, 9) for x, y in corners)
    assert along == pytest.approx([0, 0, length, length])  # the strip spans start to end
    assert signed_area(corners) > 0


def test_row_height_applies_to_its_walls_and_defaults_to_4():
    assert {w.height for w in row_walls(3, dashes(0) + "  |", height=2.5)} == {2.5}
    assert {w.height for w in row_walls(3, dashes(0) + "  |")} == {4.0}


def test_dash_in_an_even_row_is_a_height_0_line_in_the_middle_of_the_cell_row():
    walls = row_walls(2, dashes(0, 1), height=4.0)
    assert [corners_of(w) for w in walls] == [sorted(rect(0, 2.9, 4, 3.1))]
    assert walls[0].height == 0.0 and walls[0].is_line


def test_row_walls_are_counter_clockwise():
    for wall in row_walls(5, dashes(0, 1, n=34) + "|  /  \\"):  # 41 characters: the arena's width
        assert signed_area(wall.corners) > 0


# --- free walls, defaults --------------------------------------------------------------------------


def test_free_wall_given_clockwise_is_reordered_counter_clockwise():
    clockwise = [(1, 1), (1, 3), (4, 3), (4, 1)]
    wall = make_lab(wall_xml(clockwise)).walls[0]
    assert signed_area(wall.corners) == pytest.approx(6.0)
    assert sorted(wall.corners) == sorted(clockwise)
    assert wall.height == 4.0  # default wall height (§7.1)


def test_free_wall_given_counter_clockwise_keeps_its_order():
    ccw = [(1, 1), (4, 1), (4, 3), (1, 3)]
    wall = make_lab(wall_xml(ccw, height=1.5)).walls[0]
    assert list(wall.corners) == ccw and wall.height == 1.5


def test_self_intersecting_free_wall_is_rejected():
    with pytest.raises(FormatError) as err:
        parse_lab(lab_xml(wall_xml([(0, 0), (2, 2), (2, 0), (0, 2)])), name="bowtie.xml")
    assert "bowtie.xml" in str(err.value) and "Wall" in str(err.value) and "Corner" in str(err.value)


def test_lab_defaults_name_beacon_height_and_target_radius():
    lab = parse_lab('<Lab Width="16" Height="16"><Beacon X="1" Y="2"/><Target X="1" Y="2"/></Lab>')
    assert lab.name == "NO NAMED LAB"
    assert lab.beacons[0].height == 0.0 and lab.targets[0].radius == 2.0
    assert sorted(lab.border) == [(0, 0), (0, 16), (16, 0), (16, 16)]


def test_grid_ignores_stray_text_between_positions():
    grid = parse_grid(DATA_DIR / "stray-text-grid.xml")
    assert [(p.x, p.y, p.dir_deg) for p in grid.positions] == [(3.0, 11.0, 0.0), (25.0, 1.5, -90.0)]


# --- parameters, §6.1 ------------------------------------------------------------------------------

DEFAULTS_6_1 = {
    "sim_time": 1800, "cycle_time": 50, "key_time": 1350, "compass_noise": 2.0, "beacon_noise": 2.0,
    "obstacle_noise": 0.1, "motors_noise": 1.5, "gps": False, "gps_lin_noise": 0.5, "gps_dir_noise": 5.0,
    "beacon_sensor": False, "compass_sensor": True, "score_sensor": False, "line_sensor_true_prob": 0.98,
    "n_requests_per_cycle": 0, "obstacle_requestable": False, "beacon_requestable": False,
    "compass_requestable": False, "ground_requestable": False, "collision_requestable": False,
    "obstacle_latency": 0, "beacon_latency": 0, "compass_latency": 0, "ground_latency": 0,
    "collision_latency": 0, "return_time_penalty": 25.0, "arrival_time_penalty": 100.0,
    "collision_wall_penalty": 2.0, "collision_robot_penalty": 2.0, "target_reward": 100.0, "home_reward": 100.0,
}  # fmt: skip


def test_empty_parameters_element_gives_the_builtin_defaults_of_6_1():
    p = parse_params("<Parameters/>")
    assert {k: getattr(p, k) for k in DEFAULTS_6_1} == DEFAULTS_6_1
    assert p.beacon_aperture == pytest.approx(math.pi)
    assert p == SimParams()


def test_collision_latency_is_never_read_but_its_lower_case_spelling_is():
    assert parse_params('<Parameters CollisionLatency="3"/>').collision_latency == 0
    assert parse_params('<Parameters collisionLatency="3"/>').collision_latency == 3


def test_line_sensor_true_prob_is_read():
    assert parse_params('<Parameters LineSensorTrueProb="0.9"/>').line_sensor_true_prob == 0.9


def test_only_exactly_on_switches_a_boolean_on():
    p = parse_params('<Parameters GPS="on" BeaconSensor="Yes" CompassSensor="Off" ScoreSensor="On"/>')
    assert (p.gps, p.beacon_sensor, p.compass_sensor, p.score_sensor) == (False, False, False, True)


def test_show_actions_nbeacons_and_gps_latency_are_not_read():
    p = parse_params('<Parameters ShowActions="True" NBeacons="7" GPSLatency="4" GPSRequestable="On"/>')
    assert p == SimParams()


def test_values_not_given_keep_the_base_values():
    base = SimParams(sim_time=20, motors_noise=0.0)
    p = parse_params('<Parameters CompassNoise="0"/>', base=base)
    assert (p.sim_time, p.motors_noise, p.compass_noise) == (20, 0.0, 0.0)


# --- writers, byte for byte against the reference log (§6.1, §7.1, §10) -----------------------------


@pytest.fixture(scope="module")
def log_text(shared_dir):
    return REFERENCE_LOG.read_text()


def log_block(text: str, start: str, end: str) -> str:
    match = re.search(re.escape(start) + ".*?" + re.escape(end) + "\n", text, re.S)
    assert match, f"no {start}…{end} block in the log"
    return match.group(0)


def test_params_to_xml_is_byte_equal_to_the_log_parameters(log_text):
    params = parse_params(LABS_DIR / "rmi-2425/C4-config.xml").replace(
        show_actions=True, lab="rmi-2425/C4-lab.xml", grid="rmi-2425/C4-grid.xml"
    )
    assert params_to_xml(params, n_beacons=4) == log_block(log_text, "<Parameters", "/>")


def test_lab_to_xml_expanded_is_byte_equal_to_the_log_lab(log_text):
    lab = parse_lab(LABS_DIR / "rmi-2425/C4-lab.xml")
    assert lab_to_xml(lab, expand=True) == log_block(log_text, "<Lab ", "</Lab>")


def test_grid_to_xml_is_byte_equal_to_the_log_grid(log_text):
    grid = parse_grid(LABS_DIR / "rmi-2425/C4-grid.xml")
    assert grid_to_xml(grid) == log_block(log_text, "<Grid>", "</Grid>")


@pytest.mark.parametrize("path", LAB_FILES, ids=file_id)
def test_compact_lab_xml_round_trips_exactly(path):
    lab = parse_lab(path)
    again = parse_lab(lab_to_xml(lab))
    assert again.walls == lab.walls
    assert (again.beacons, again.targets, again.name) == (lab.beacons, lab.targets, lab.name)


@pytest.mark.parametrize("path", LAB_FILES, ids=file_id)
def test_expanded_lab_xml_round_trips_to_the_same_walls(path):
    """The expanded form writes %g (6 significant digits, as the simulator's log does), so the
    irrational corners of 45° diagonals come back within that precision; all others exactly."""
    lab = parse_lab(path)
    again = parse_lab(lab_to_xml(lab, expand=True))
    assert len(again.walls) == len(lab.walls)
    for ours, theirs in zip(again.walls, lab.walls):
        assert ours.height == theirs.height
        assert len(ours.corners) == len(theirs.corners)
        for a, b in zip(ours.corners, theirs.corners):
            assert a == pytest.approx(b, rel=1e-5, abs=1e-5)
    if not any(ch in row.pattern for row in lab.rows for ch in "/\\"):
        assert again.walls == lab.walls


@pytest.mark.parametrize("expand", [False, True])
def test_crafted_lab_with_free_walls_rows_beacons_and_targets_round_trips(expand):
    body = (
        '<Beacon X="3" Y="11" Height="5"/><Target X="3" Y="11" Radius="1"/>'
        + wall_xml([(1, 1), (1, 3), (4, 3)], height=2.5)
        + '<Row Pos="5" Height="3" Pattern="--+  +--|"/>'
        + wall_xml(rect(20.25, 2, 22.5, 2.75))
    )
    lab = parse_lab(lab_xml(body, width=28, height=14, name="odd &quot;name&quot; &amp; &lt;more&gt;"))
    again = parse_lab(lab_to_xml(lab, expand=expand))
    assert (again.name, again.width, again.height) == ('odd "name" & <more>', 28, 14)
    assert (again.beacons, again.targets, again.walls) == (lab.beacons, lab.targets, lab.walls)
    # free triangle; from the Row the run at cell 0 and the bar at column 8 (the run opened at cell 2
    # is still open when the string ends: dropped); free rectangle
    assert len(lab.walls) == 4


# --- error messages name the file, the element and the attribute -------------------------------------


@pytest.mark.parametrize(
    ("parser", "file", "element", "attribute"),
    [
        (parse_lab, "nonnumeric-beacon-lab.xml", "Beacon", "X"),
        (parse_lab, "missing-target-x-lab.xml", "Target", "X"),
        (parse_lab, "row-pos-out-of-range-lab.xml", "Row", "Pos"),
        (parse_lab, "wall-two-corners-lab.xml", "Wall", "Corner"),
        (parse_params, "nonnumeric-simtime-config.xml", "Parameters", "SimTime"),
        (parse_grid, "missing-position-y-grid.xml", "Position", "Y"),
    ],
    ids=["non-numeric", "missing-required", "row-pos-range", "wall-2-corners", "params-non-numeric", "grid-missing"],
)
def test_format_error_names_file_element_and_attribute(parser, file, element, attribute):
    with pytest.raises(FormatError) as err:
        parser(DATA_DIR / file)
    message = str(err.value)
    assert file in message
    assert f"<{element}>" in message
    assert re.search(rf"\b{attribute}\b", message)
    assert (err.value.element, err.value.attribute) == (element, attribute)


def test_non_numeric_message_quotes_the_bad_value():
    with pytest.raises(FormatError, match="three"):
        parse_lab(DATA_DIR / "nonnumeric-beacon-lab.xml")


def test_row_pos_below_zero_is_out_of_range():
    with pytest.raises(FormatError, match="Pos"):
        parse_lab(lab_xml('<Row Pos="-1" Pattern="  |"/>', width=28, height=14))
    assert parse_lab(lab_xml('<Row Pos="12" Pattern="  |"/>', width=28, height=14)).walls  # 12 is the top row


def test_malformed_xml_names_the_file_and_the_line():
    with pytest.raises(FormatError) as err:
        parse_lab(DATA_DIR / "malformed-lab.xml")
    assert "malformed-lab.xml" in str(err.value) and "line" in str(err.value)


def test_wrong_root_names_the_file_and_both_elements():
    with pytest.raises(FormatError) as err:
        parse_lab(DATA_DIR / "wrong-root-lab.xml")
    message = str(err.value)
    assert "wrong-root-lab.xml" in message and "<Grid>" in message and "<Lab>" in message


@pytest.mark.parametrize("parser", [parse_lab, parse_grid, parse_params])
def test_missing_file_names_the_file(parser, tmp_path):
    missing = tmp_path / "no-such-file.xml"
    with pytest.raises(FormatError) as err:
        parser(missing)
    assert str(missing) in str(err.value) and "not found" in str(err.value)


def test_format_error_is_a_value_error():
    assert issubclass(FormatError, ValueError)
