"""Bad input fails at the boundary with one clear message (issue 12): files, env arguments, commands.

Expected behaviour comes from the spec (§1 arena and default lab, §2.2 "if SimTime > 0", §5.2 four
IR sensors, §5.4 GPS offsets in [0, 1000), §6.1 parameters) and the project guide (one ``error:``
line, exit 2, ``--debug`` for the traceback, 130 for Ctrl-C).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from conftest import DATA_DIR, LABS_DIR, file_id, shared_files

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym.constants import MAX_LAB_SIZE
from ciberrato_gym.envs import CiberRatoEnv
from ciberrato_gym.errors import EXIT_INTERRUPTED, guarded
from ciberrato_gym.formats import (
    FormatError,
    check_grid_in_lab,
    parse_grid,
    parse_lab,
    parse_params,
    require_finite_run,
)
from ciberrato_gym.mazegen import grid_for
from ciberrato_gym.resources import labs_dir

ROOT = Path(__file__).resolve().parents[2]


def format_error(parser, file: str) -> FormatError:
    with pytest.raises(FormatError) as err:
        parser(DATA_DIR / file)
    return err.value


# --- every official and shipped file still parses, and every grid fits its lab ---------------------

SHARED_XML = shared_files("labs/**/*.xml")
SHIPPED_XML = sorted(labs_dir().rglob("*.xml"))


def _kind(path: Path) -> str:
    head = path.read_text(encoding="utf-8", errors="replace").lstrip()[:40]
    return next(tag for tag in ("Lab", "Grid", "Parameters") if head.startswith(f"<{tag}"))


@pytest.mark.parametrize("path", SHARED_XML, ids=file_id)
def test_every_official_file_still_parses(path: Path) -> None:
    parser = {"Lab": parse_lab, "Grid": parse_grid, "Parameters": parse_params}[_kind(path)]
    parser(path)


@pytest.mark.parametrize("folder", sorted({p.parent for p in SHARED_XML}), ids=file_id)
def test_every_official_grid_lies_inside_every_lab_of_its_year(folder: Path) -> None:
    labs = [parse_lab(p) for p in sorted(folder.glob("*.xml")) if _kind(p) == "Lab"]
    grids = [parse_grid(p) for p in sorted(folder.glob("*.xml")) if _kind(p) == "Grid"]
    grids = grids or [parse_grid(grid_for(labs_dir() / "seed-c4" / "C4_maze_1.xml"))]  # the seed mazes' grid
    assert labs
    for lab in labs:
        assert (lab.width, lab.height) == (28, 14)  # every rmi lab (§1)
        for grid in grids:
            check_grid_in_lab(grid, lab)


def test_the_official_labs_were_found() -> None:
    assert LABS_DIR.is_dir() and len(SHARED_XML) >= 60


@pytest.mark.parametrize("path", SHIPPED_XML, ids=lambda p: str(p.relative_to(labs_dir())))
def test_every_shipped_file_parses_and_its_grid_fits(path: Path) -> None:
    if _kind(path) == "Lab":
        check_grid_in_lab(parse_grid(grid_for(path)), parse_lab(path))
    else:
        {"Grid": parse_grid, "Parameters": parse_params}[_kind(path)](path)


# --- lab files -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("file", "element", "attribute", "words"),
    [
        ("beacon-outside-lab.xml", "Beacon", "X", "outside the arena"),
        ("target-outside-lab.xml", "Target", "Y", "outside the arena"),
        ("missing-width-lab.xml", "Lab", "Width", "missing"),
        ("zero-height-lab.xml", "Lab", "Height", "positive"),
        ("huge-lab.xml", "Lab", "Width", f"limit of {MAX_LAB_SIZE:g}"),
    ],
    ids=["beacon-outside", "target-outside", "missing-width", "zero-height", "huge"],
)
def test_lab_values_without_physical_sense_are_refused(file: str, element: str, attribute: str, words: str) -> None:
    err = format_error(parse_lab, file)
    assert (err.element, err.attribute) == (element, attribute)
    assert file in str(err) and words in str(err)


def test_missing_size_says_what_the_official_simulator_would_assume() -> None:
    # §1: "The default lab is 16×16 ... when no attributes are given".
    assert "16" in str(format_error(parse_lab, "missing-width-lab.xml"))
    with pytest.raises(FormatError, match="Height"):
        parse_lab('<Lab Width="28"><Target X="3" Y="11"/></Lab>')


@pytest.mark.parametrize("size", ["-28", "0", "nan", "inf"])
def test_non_positive_or_non_finite_width_is_refused(size: str) -> None:
    with pytest.raises(FormatError, match="Width"):
        parse_lab(f'<Lab Width="{size}" Height="14"/>')


def test_beacons_and_targets_on_the_border_are_inside() -> None:
    lab = parse_lab('<Lab Width="28" Height="14"><Beacon X="0" Y="14"/><Target X="28" Y="0"/></Lab>')
    assert (lab.beacons[0].x, lab.targets[0].x) == (0, 28)


# --- grid against lab ------------------------------------------------------------------------------------


def test_a_start_outside_the_arena_is_refused_naming_the_grid_file() -> None:
    grid, lab = parse_grid(DATA_DIR / "start-outside-grid.xml"), parse_lab(LABS_DIR / "rmi-2425" / "C4-lab.xml")
    with pytest.raises(FormatError) as err:
        check_grid_in_lab(grid, lab)
    assert "start-outside-grid.xml" in str(err.value) and "outside the arena" in str(err.value)
    assert (err.value.element, err.value.attribute) == ("Position", "X")


def test_the_env_refuses_a_start_outside_the_arena() -> None:
    with pytest.raises(FormatError, match="start-outside-grid.xml.*Position"):
        CiberRatoEnv(grid=DATA_DIR / "start-outside-grid.xml")


def test_the_c4_task_refuses_a_huge_lab_before_building_its_cells() -> None:
    with pytest.raises(FormatError, match="huge-lab.xml"):
        gym.make("ciberrato_gym:CiberRato-C4-v0", lab=DATA_DIR / "huge-lab.xml")


# --- parameter files --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("file", "attribute"),
    [
        ("zero-cycletime-config.xml", "CycleTime"),
        ("negative-cycletime-config.xml", "CycleTime"),
        ("negative-noise-config.xml", "MotorsNoise"),
        ("nan-noise-config.xml", "ObstacleNoise"),
        ("huge-latency-config.xml", "ObstacleLatency"),
    ],
)
def test_parameter_values_without_physical_sense_are_refused(file: str, attribute: str) -> None:
    err = format_error(parse_params, file)
    assert (err.element, err.attribute) == ("Parameters", attribute) and file in str(err)


def test_sim_time_0_parses_as_the_endless_run_of_the_original() -> None:
    assert parse_params(DATA_DIR / "zero-simtime-config.xml").sim_time == 0  # §2.2: ends only "if SimTime > 0"


def test_an_endless_run_is_refused_where_an_episode_must_end() -> None:
    params = parse_params(DATA_DIR / "zero-simtime-config.xml")
    with pytest.raises(FormatError, match="zero-simtime-config.xml.*SimTime.*endless"):
        require_finite_run(params, "this test")
    for env_id in ("CiberRato-C1-v0", "CiberRato-C2-v0", "CiberRato-C3-v0", "CiberRato-C4-v0"):
        with pytest.raises(FormatError, match="SimTime"):
            gym.make(f"ciberrato_gym:{env_id}", params=DATA_DIR / "zero-simtime-config.xml")
    CiberRatoEnv(params=params)  # the bare simulation may run endlessly, as the original does


# --- env keyword arguments ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"noise": {"motors_noise": -1}}, "motors_noise"),
        ({"noise": {"motors_noise": math.nan}}, "motors_noise"),
        ({"noise": {"compass_noise": math.inf}}, "compass_noise"),
        ({"noise": {"motor_noise": 0.0}}, "motor_noise"),
        ({"noise": {"obstacle_noise": "0.1"}}, "obstacle_noise"),
        ({"noise": {"line_sensor_true_prob": 1.5}}, "line_sensor_true_prob"),
        ({"noise": 0.0}, "noise"),
        ({"gps_offset": (math.nan, 0.0)}, "gps_offset"),
        ({"gps_offset": (1.0, 2.0, 3.0)}, "gps_offset"),
        ({"gps_offset": (-5.0, 0.0)}, "gps_offset"),
        ({"gps_offset": "00"}, "gps_offset"),
        ({"ir_angles": ()}, "ir_angles"),
        ({"ir_angles": (0.0, math.nan)}, "ir_angles"),
        ({"ir_angles": "0,60"}, "ir_angles"),
        ({"ir_angles": (0, 60, -60, 180, 90)}, "ir_angles"),
        ({"gps": "yes"}, "gps"),
        ({"noise_free": 1}, "noise_free"),
        ({"lab": 5}, "lab"),
    ],
)
def test_bad_env_arguments_raise_value_error_naming_the_argument(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=re.escape(name)):
        gym.make("ciberrato_gym:CiberRato-v0", **kwargs)


def test_good_env_arguments_are_still_accepted() -> None:
    env = CiberRatoEnv(
        noise={"motors_noise": 0, "line_sensor_true_prob": 1}, gps=True, gps_offset=[0, 999.5], ir_angles=(0, 90)
    )
    assert env.params.motors_noise == 0.0 and env.config["gps_offset"] == (0.0, 999.5)
    assert env.ir_angles == (0.0, 90.0)


# --- commands: one error line, exit 2; --debug; optional dependencies; Ctrl-C --------------------------------


def cli(*args: str, module: str = "ciberrato_gym", timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", module, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout
    )


def assert_one_error_line(run: subprocess.CompletedProcess, *words: str) -> None:
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2, run.stderr
    assert len(lines) == 1 and lines[0].startswith("error: "), run.stderr
    for word in words:
        assert word in lines[0]


def test_rollout_with_a_malformed_lab_prints_one_line() -> None:
    assert_one_error_line(cli("rollout", "--lab", str(DATA_DIR / "malformed-lab.xml")), "malformed-lab.xml")


def test_rollout_with_cycle_time_0_prints_one_line() -> None:
    run = cli("rollout", "--policy", "wander", "--param", str(DATA_DIR / "zero-cycletime-config.xml"))
    assert_one_error_line(run, "CycleTime")


def test_rollout_with_sim_time_0_refuses_before_the_run_instead_of_hanging() -> None:
    run = cli("rollout", "--policy", "wander", "--param", str(DATA_DIR / "zero-simtime-config.xml"), timeout=60)
    assert_one_error_line(run, "SimTime", "zero-simtime-config.xml")


def test_replay_of_a_binary_file_prints_one_line(tmp_path: Path) -> None:
    binary = tmp_path / "photo.jsonl"
    binary.write_bytes(bytes(range(128, 256)) * 8)
    assert_one_error_line(cli("replay", str(binary)), "photo.jsonl")


def test_generate_to_a_missing_folder_prints_one_line(tmp_path: Path) -> None:
    target = tmp_path / "no-such-folder" / "maze.xml"
    assert_one_error_line(cli("generate", "--seed", "1", "-o", str(target)), str(target))


def test_module_entry_points_behave_as_the_command() -> None:
    run = cli("--lab", str(DATA_DIR / "malformed-lab.xml"), module="ciberrato_gym.rollout")
    assert_one_error_line(run, "malformed-lab.xml")


def test_debug_shows_the_traceback_and_the_error_line() -> None:
    run = cli("rollout", "--debug", "--lab", str(DATA_DIR / "malformed-lab.xml"))
    assert run.returncode == 2 and "Traceback" in run.stderr
    assert run.stderr.strip().splitlines()[-1].startswith("error: ")


def test_a_missing_optional_dependency_says_which_extra_to_install(capsys: pytest.CaptureFixture) -> None:
    def needs_filterpy(argv: list[str]) -> int:
        raise ModuleNotFoundError("No module named 'filterpy'", name="filterpy")

    assert guarded(needs_filterpy, []) == 2
    message = capsys.readouterr().err.strip()
    assert message.startswith("error: filterpy is not installed") and "\n" not in message
    assert message.endswith('pip install -e ".[classical]" (in the ciberrato-gym checkout)')


def test_ctrl_c_is_one_line_and_exit_130(capsys: pytest.CaptureFixture) -> None:
    def interrupted(argv: list[str]) -> int:
        raise KeyboardInterrupt

    assert guarded(interrupted, []) == EXIT_INTERRUPTED == 130
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_a_bug_is_not_hidden_behind_one_line() -> None:
    def broken(argv: list[str]) -> int:
        raise ModuleNotFoundError("No module named 'ciberrato_gym.nothing'", name="ciberrato_gym.nothing")

    with pytest.raises(ModuleNotFoundError):
        guarded(broken, [])
