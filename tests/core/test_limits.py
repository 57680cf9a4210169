"""The limits of docs/limits.md and the hostile inputs of issue 24/22 they answer.

Each reproduction of the issue ends quickly in one clean error (FormatError naming the file and
element) or in a correct result; each limit is checked against the shipped labs, measured here
from the files themselves with a plain XML reader, not through the parser under test.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tracemalloc
import warnings
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import LABS_DIR, REPO_DIR

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym import constants as C
from ciberrato_gym.bench_build import free_walls_lab, largest_labs, many_elements_lab, rows_lab
from ciberrato_gym.formats import (
    FormatError,
    FormatWarning,
    Grid,
    Position,
    check_grid_in_lab,
    grid_to_xml,
    lab_to_xml,
    params_to_xml,
    parse_grid,
    parse_lab,
    parse_params,
)
from ciberrato_gym.formats.lab import Lab, Wall, check_lab_fits_datagram, row_pattern_limit
from ciberrato_gym.formats.params import SimParams
from ciberrato_gym.formats.xmlio import parse_number
from ciberrato_gym.physics.world import World

SHIPPED = sorted(Path(LABS_DIR).rglob("*.xml"))
C4_LAB = (Path(LABS_DIR) / "rmi-2425" / "C4-lab.xml").read_text()
MB = 2**20


def _root(path: Path) -> ET.Element:
    return ET.parse(path).getroot()


def _shipped(tag: str) -> list[Path]:
    return [p for p in SHIPPED if _root(p).tag == tag]


def _lab(body: str, width: str = "28", height: str = "14") -> str:
    return f'<Lab Name="t" Width="{width}" Height="{height}">{body}</Lab>'


# --- every limit is far above every shipped file, and every shipped file loads ---------------------


def test_every_limit_is_at_least_ten_times_the_shipped_maximum() -> None:
    labs, grids = _shipped("Lab"), _shipped("Grid")
    counts = [Counter(el.tag for el in _root(p).iter()) for p in labs]
    patterns = [len(el.get("Pattern", "")) for p in labs for el in _root(p).iter("Row")]
    assert max(p.stat().st_size for p in SHIPPED) * 10 <= C.MAX_XML_FILE_BYTES
    assert max(sum(c.values()) for c in [Counter(el.tag for el in _root(p).iter()) for p in SHIPPED]) * 10 <= (
        C.MAX_XML_ELEMENTS
    )
    assert max(c["Beacon"] for c in counts) * 10 <= C.MAX_BEACONS
    assert max(c["Target"] for c in counts) * 10 <= C.MAX_TARGETS
    assert max(len(_root(p).findall("Position")) for p in grids) * 10 <= C.MAX_GRID_SLOTS
    walls = max(len(parse_lab(p).walls) for p in labs)
    assert walls * 10 <= C.MAX_WALLS and 4 * walls * 10 <= C.MAX_WALL_CORNERS
    # The Row pattern limit is the arena's own length (§7.2: 41 characters for 14 columns) plus
    # the slack the seed-c4 files need: every shipped pattern fits it.
    assert 3 * 14 - 1 == 41 and max(patterns) <= row_pattern_limit(28.0)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(LABS_DIR)))
def test_every_shipped_file_loads_without_a_warning(path: Path) -> None:
    parser = {"Lab": parse_lab, "Grid": parse_grid, "Parameters": parse_params}[_root(path).tag]
    with warnings.catch_warnings():
        warnings.simplefilter("error", FormatWarning)
        parser(path)


@pytest.mark.filterwarnings("ignore::ciberrato_gym.formats.FormatWarning")  # the <Note> filler
def test_the_largest_accepted_labs_load_and_build() -> None:
    for name, text in largest_labs().items():
        lab = parse_lab(text, name)
        World(lab).outline_distance(1.0, 1.0, 1.0)


# --- a limit breached: one error naming the file and the element -----------------------------------


def test_a_row_pattern_of_20000_bars_is_refused_at_once() -> None:
    """Issue 24: a 20 KB lab whose Row pattern is 20,000 '|' took 84 s to build."""
    with pytest.raises(FormatError) as err:
        parse_lab(_lab(f'<Row Pos="0" Pattern="{"|" * 20000}"/>'), "bars.xml")
    assert (err.value.source, err.value.element, err.value.attribute) == ("bars.xml", "Row", "Pattern")
    assert "longer than the arena" in str(err.value) and "\n" not in str(err.value)


def test_a_row_pattern_may_run_one_cell_past_the_arena_but_not_more() -> None:
    limit = row_pattern_limit(28.0)
    assert len(parse_lab(_lab(f'<Row Pos="0" Pattern="{"|" * limit}"/>')).walls) == limit
    with pytest.raises(FormatError, match="Pattern"):
        parse_lab(_lab(f'<Row Pos="0" Pattern="{" " * (limit + 1)}"/>'))
    wide = row_pattern_limit(C.MAX_LAB_SIZE)  # the limit follows the arena's width
    assert wide == 3 * 100 - 1 + C.ROW_PATTERN_SLACK
    parse_lab(_lab(f'<Row Pos="0" Pattern="{" " * wide}"/>', width="200"))


def test_a_100_kb_lab_of_rows_is_refused_at_the_wall_limit() -> None:
    """Issue 24: a 100 KB lab took over 5 minutes (and serve printed no "listening" line)."""
    row = f'<Row Pos="0" Pattern="{"|  " * 13 + "|"}"/>'
    text = _lab(row * (100_000 // len(row)))
    with pytest.raises(FormatError) as err:
        parse_lab(text, "rows.xml")
    assert err.value.element == "Row" and f"more than {C.MAX_WALLS} wall" in str(err.value)


@pytest.mark.parametrize("command", ["serve", "rollout"])
def test_the_commands_refuse_a_100_kb_lab_in_one_line_with_exit_2(command: str, tmp_path: Path) -> None:
    """Issue 24: `serve --lab` on a 100 KB lab printed no "listening" line within 100 s."""
    row = f'<Row Pos="0" Pattern="{"|  " * 13 + "|"}"/>'
    path = tmp_path / "rows-lab.xml"
    path.write_text(_lab(row * (100_000 // len(row))))
    extra = ["--port", "0"] if command == "serve" else ["--policy", "wander"]
    cmd = [sys.executable, "-m", "ciberrato_gym", command, "--lab", str(path), *extra]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO_DIR)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip().count("\n") == 0 and str(path) in run.stderr and "<Row>" in run.stderr


def test_one_wall_more_than_the_limits_is_refused() -> None:
    for text, element in (
        (rows_lab(C.MAX_WALLS + 1), "Row"),
        (free_walls_lab(C.MAX_WALLS + 1), "Wall"),
        (free_walls_lab(C.MAX_WALL_CORNERS // 100 + 1, 100), "Corner"),
        (free_walls_lab(1, C.MAX_CORNERS_PER_WALL + 1), "Wall"),
    ):
        with pytest.raises(FormatError) as err:
            parse_lab(text, "big.xml")
        assert err.value.element == element, err.value


def test_200000_beacons_are_refused_before_the_file_is_read(tmp_path: Path) -> None:
    """Issue 24: 200,000 <Beacon> elements took over 300 s and 4.5 GB."""
    path = tmp_path / "beacons.xml"
    path.write_text(_lab('<Beacon X="1" Y="1"/>' * 200_000))
    tracemalloc.start()
    try:
        with pytest.raises(FormatError, match="beyond the limit of 1048576 bytes") as err:
            parse_lab(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert err.value.source == str(path) and peak < 10 * MB


def test_a_50_mb_file_is_refused_without_reading_it(tmp_path: Path) -> None:
    path = tmp_path / "huge.xml"
    with path.open("wb") as f:
        f.write(b'<Lab Width="28" Height="14">')
        f.truncate(50 * MB)  # sparse: 50 MB long, nothing to read
    tracemalloc.start()
    try:
        with pytest.raises(FormatError, match="beyond the limit"):
            parse_lab(path)
        assert tracemalloc.get_traced_memory()[1] < 10 * MB
    finally:
        tracemalloc.stop()


def test_beacons_are_counted_while_parsing_and_the_parse_stops_early() -> None:
    text = _lab('<Beacon X="1" Y="1"/>' * 40_000).encode()  # under the file limit
    assert len(text) < C.MAX_XML_FILE_BYTES
    tracemalloc.start()
    try:
        with pytest.raises(FormatError) as err:
            parse_lab(text, "beacons.xml")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert err.value.element == "Beacon" and f"more than {C.MAX_BEACONS}" in str(err.value)
    assert peak < 20 * MB


@pytest.mark.filterwarnings("ignore::ciberrato_gym.formats.FormatWarning")  # the <Note> filler
def test_too_many_elements_of_any_tag_stop_the_parse() -> None:
    parse_lab(many_elements_lab(), "many.xml")  # exactly at the limit: accepted (with a warning)
    with pytest.raises(FormatError, match=f"more than {C.MAX_XML_ELEMENTS} elements"):
        parse_lab(_lab("<Note/>" * C.MAX_XML_ELEMENTS), "many.xml")


def test_grid_slots_and_datagram_sized_labs_are_bounded() -> None:
    with pytest.raises(FormatError) as err:
        parse_grid("<Grid>" + '<Position X="1" Y="1"/>' * (C.MAX_GRID_SLOTS + 1) + "</Grid>", "g.xml")
    assert err.value.element == "Position"
    # A <Lab> datagram (the live viewer, at most 64 KB) goes through the same limits as a file.
    with pytest.raises(FormatError, match="Pattern"):
        parse_lab(_lab(f'<Row Pos="0" Pattern="{"|" * 20000}"/>').encode(), "datagram")


def test_a_lab_too_big_for_one_viewer_datagram_is_detected() -> None:
    for path in _shipped("Lab"):
        check_lab_fits_datagram(parse_lab(path), str(path))
    with pytest.raises(FormatError, match="UDP datagram") as err:
        check_lab_fits_datagram(parse_lab(rows_lab()), "big.xml")
    assert err.value.source == "big.xml"


def test_entity_declarations_are_refused() -> None:
    text = '<?xml version="1.0"?><!DOCTYPE Lab [<!ENTITY a "aaaa">]><Lab Width="28" Height="14" Name="&a;"/>'
    with pytest.raises(FormatError, match="entity declarations"):
        parse_lab(text, "ent.xml")


# --- the minor parser items ------------------------------------------------------------------------


def test_an_unknown_declared_encoding_is_a_format_error_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "enc-lab.xml"
    path.write_text('<?xml version="1.0" encoding="foo"?>\n' + _lab(""))
    with pytest.raises(FormatError, match="unknown encoding") as err:
        parse_lab(path)
    assert err.value.source == str(path)


def test_a_log_with_an_unknown_declared_encoding_is_a_format_error(tmp_path: Path) -> None:
    from ciberrato_gym.logread import read_log  # view and replay read logs through it

    path = tmp_path / "enc.log"
    path.write_text('<?xml version="1.0" encoding="foo"?>\n<Log/>')
    with pytest.raises(FormatError, match="unknown encoding"):
        read_log(path)


def test_rollout_reports_a_bad_encoding_in_one_line_with_exit_2(tmp_path: Path) -> None:
    path = tmp_path / "enc-lab.xml"
    path.write_text('<?xml version="1.0" encoding="foo"?>\n' + C4_LAB)
    cmd = [sys.executable, "-m", "ciberrato_gym", "rollout", "--lab", str(path), "--policy", "wander"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO_DIR)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip().count("\n") == 0 and str(path) in run.stderr


@pytest.mark.parametrize("raw", ["1_000", "١٢", "٣", "0x10", "5abc", "", "1e", "--1"])
def test_the_file_parsers_refuse_what_c_atof_would_not_read(raw: str) -> None:
    with pytest.raises(FormatError, match="not a number"):
        parse_lab(_lab(f'<Beacon X="{raw}" Y="1"/>'))
    with pytest.raises(FormatError, match="not a number"):
        parse_params(f'<Parameters SimTime="{raw}"/>')
    with pytest.raises(FormatError, match="not a number"):
        parse_grid(f'<Grid><Position X="{raw}" Y="1"/></Grid>')


@pytest.mark.parametrize("raw, value", [("1e-07", 1e-07), (" 5 ", 5.0), ("+.5", 0.5), ("-3.", -3.0), ("2E3", 2000.0)])
def test_the_number_rule_reads_c_decimal_numbers(raw: str, value: float) -> None:
    assert parse_number(raw) == value


@pytest.mark.parametrize(
    "attribute, value",
    [("MotorsNoise", "1e300"), ("KeyTime", "-5"), ("NRequestsPerCycle", "1e9"), ("SimTime", "1e300"),
     ("CompassNoise", "361"), ("ObstacleNoise", "1e9"), ("GPSLinNoise", "1e6"), ("LineSensorTrueProb", "2")],
)  # fmt: skip
def test_parameters_out_of_range_are_refused_at_parse_time(attribute: str, value: str) -> None:
    with pytest.raises(FormatError) as err:
        parse_params(f'<Parameters {attribute}="{value}"/>', "cfg.xml")
    assert (err.value.source, err.value.element, err.value.attribute) == ("cfg.xml", "Parameters", attribute)


def test_motors_noise_at_its_limit_runs() -> None:
    """Issue 24: MotorsNoise="1e300" failed at the first step with "math domain error"."""
    params = parse_params(f'<Parameters MotorsNoise="{C.MAX_MOTORS_NOISE:g}" SimTime="300"/>')
    env = gym.make("CiberRato-C4-v0", params=params)
    env.reset(seed=1)
    for _ in range(300):
        obs, _, terminated, truncated, info = env.step(np.array([1.0, 0.5, -1.0], dtype=np.float32))
        assert all(map(math.isfinite, info["pose"]))
        if terminated or truncated:
            break
    assert truncated


# --- writers: escaped, and numbers that read back exactly --------------------------------------------


def test_paths_with_xml_specials_round_trip_through_the_parameters() -> None:
    """Issue 24: Lab="R&amp;D/C4-lab.xml" was written with a raw '&' (pClient crashed)."""
    params = parse_params('<Parameters Lab="R&amp;D/C4-lab.xml" Grid="a&quot;b&lt;c&gt;\t.xml"/>')
    assert params.lab == "R&D/C4-lab.xml"
    text = params_to_xml(params, 3)
    ET.fromstring(text)  # well-formed
    back = parse_params(text)
    assert (back.lab, back.grid) == (params.lab, params.grid)


def test_a_lab_name_and_pattern_with_specials_round_trip() -> None:
    lab = parse_lab('<Lab Name="R&amp;D &lt;1&gt; &quot;x&quot;&#10;y" Width="28" Height="14">'
                    '<Row Pos="1" Pattern="--&amp;--"/></Lab>')  # fmt: skip
    for expand in (False, True):
        back = parse_lab(lab_to_xml(lab, expand=expand))
        assert back.name == lab.name == 'R&D <1> "x"\ny'
        assert back.walls == lab.walls


def test_numbers_are_written_so_that_they_read_back_exactly() -> None:
    """Issue 24: a tiny valid polygon was written with %g corners the reader rejects, and
    Y="13.99999999" was written as 14 (outside the arena when read back)."""
    tiny = Wall(((1.0, 1.0), (1.0000001, 1.0), (1.0000001, 1.0000001)), 4.0)
    lab = Lab("tiny", 28.0, 14.0, layout=(tiny,))
    for expand in (False, True):
        assert parse_lab(lab_to_xml(lab, expand=expand)).walls == lab.walls
    grid = Grid((Position(13.99999999, 13.99999999, 0.1 + 0.2),))
    back = parse_grid(grid_to_xml(grid))
    assert back.positions == grid.positions
    check_grid_in_lab(back, parse_lab(_lab("")))  # still strictly inside the 28 × 14 arena
    params = SimParams(motors_noise=1.0000001, beacon_aperture=1.23456789, compass_noise=1e-9)
    assert parse_params(params_to_xml(params, 0)) == params.replace(source="<string>")


def test_official_values_are_still_written_as_the_simulator_writes_them() -> None:
    assert 'BeaconAperture="3.141593"' in params_to_xml(SimParams(), 0)  # π as %f (§6.1)
    # A '|' at column c = 19: x = 2(c + 1)/3 ± 0.1 (§7.2), written with %g as in the official logs.
    expanded = lab_to_xml(parse_lab(_lab(f'<Row Pos="0" Pattern="{" " * 19}|"/>')), True)
    assert f'X="{2 * 20 / 3 - 0.1:g}"' in expanded and 'X="13.2333"' in expanded


# --- issue 22: a tag typo is skipped as the official parser does, with a warning ---------------------


def test_a_misspelt_target_is_skipped_with_one_warning_naming_file_line_and_element(tmp_path: Path) -> None:
    path = tmp_path / "typo-lab.xml"
    path.write_text(C4_LAB.replace("<Target", "<Traget", 1))
    line = C4_LAB[: C4_LAB.index("<Target")].count("\n") + 1
    with pytest.warns(FormatWarning) as warned:
        lab = parse_lab(path)
    assert len(lab.targets) == len(parse_lab(C4_LAB).targets) - 1  # what the official parser reads
    [warning] = [w for w in warned if issubclass(w.category, FormatWarning)]
    assert warning.filename == str(path) and warning.lineno == line
    assert "<Traget>" in str(warning.message) and "did you mean <Target>?" in str(warning.message)


def test_a_misspelt_corner_and_position_are_warned_about_too() -> None:
    with pytest.warns(FormatWarning, match="<Coner> in <Wall>"):
        parse_lab(
            _lab('<Wall><Corner X="1" Y="1"/><Corner X="2" Y="1"/><Corner X="2" Y="2"/><Coner X="1" Y="2"/></Wall>')
        )
    with pytest.warns(FormatWarning, match="<Postion> in <Grid>"):
        parse_grid('<Grid><Position X="1" Y="1"/><Postion X="2" Y="1"/></Grid>')


# --- env items ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "action, words",
    [(np.zeros((3, 1)), "shape"), ("0.5", "text"), (np.array([1j, 0, 0]), "real numbers"),
     ([0.1, 0.2], "shape"), ([[0.1, 0.2, 0.3]], "shape"), ([0.1, None, 0.2], "real numbers"),
     ([math.nan, 0, 0], "NaN")],
)  # fmt: skip
def test_the_env_refuses_malformed_actions_clearly(action: object, words: str) -> None:
    env = gym.make("CiberRato-C4-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=words):
        env.unwrapped.step(action)


def test_a_nan_reward_weight_is_refused_at_construction() -> None:
    with pytest.raises(ValueError, match=r"reward_weights\['map'\] must be a finite number"):
        gym.make("CiberRato-C4-v0", reward_weights={"map": math.nan})


@pytest.mark.parametrize("scoring", [9, -1, "3", 2.5, True])
def test_an_unknown_scoring_mode_is_refused_at_construction_naming_the_kwarg(scoring: object) -> None:
    with pytest.raises(ValueError) as err:
        gym.make("CiberRato-C4-v0", scoring=scoring)
    assert str(err.value).startswith("scoring must be") and "--scoring" not in str(err.value)


def test_submit_before_the_end_returns_none_as_documented() -> None:
    from ciberrato_gym.envs.tasks import ChallengeEnv

    env = gym.make("CiberRato-C2-v0")
    env.reset(seed=0)
    assert env.unwrapped.submit(map_text="") is None
    assert "While the episode runs: ``None``**" in (ChallengeEnv.submit.__doc__ or "")
