"""``python -m baselines.classical.run`` with a user's own files (issue 12), through the real command.

Files of any names run with ``--lab/--grid/--param``; ``generate -o X.xml`` writes the grid that
``run --maze X.xml`` then finds (one naming rule); bad files and outputs fail before the first
episode with one ``error:`` line and exit 2; a missing filterpy names the extra to install.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import DATA_DIR

from ciberrato_gym.resources import preset

ROOT = Path(__file__).resolve().parents[2]
SHORT = ("--episodes", "1")


def run(*args: str, module: str = "baselines.classical.run", code: str | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    command = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", module, *args]
    return subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)


def one_error_line(result: subprocess.CompletedProcess) -> str:
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    return lines[0]


def test_files_of_any_names_run_with_lab_grid_and_param(tmp_path: Path) -> None:
    lab, grid, config = preset("rmi-2425", "C4")
    mine = {"lab": tmp_path / "my maze.xml", "grid": tmp_path / "start.xml", "param": tmp_path / "settings.xml"}
    for source, target in zip((lab, grid, config), mine.values()):
        shutil.copy(source, target)
    result = run(*SHORT, *(x for flag, path in mine.items() for x in (f"--{flag}", str(path))))
    assert result.returncode == 0, result.stderr
    assert "my maze" in result.stdout


def test_generate_then_run_the_same_file_name(tmp_path: Path) -> None:
    maze = tmp_path / "maze.xml"
    generated = run("generate", "--seed", "7", "-o", str(maze), module="ciberrato_gym")
    assert generated.returncode == 0, generated.stderr
    result = run("--maze", str(maze), *SHORT)
    assert result.returncode == 0, result.stderr
    assert "maze" in result.stdout.splitlines()[-1]


def test_a_users_lab_without_its_grid_says_which_grid_it_looked_for(tmp_path: Path) -> None:
    lab = tmp_path / "C4_maze_5.xml"
    shutil.copy(preset("rmi-2425", "C4")[0], lab)
    line = one_error_line(run("--lab", str(lab), *SHORT))
    assert "C4_maze_5-grid.xml" in line and "--grid" in line


@pytest.mark.parametrize(
    ("flag", "file", "words"),
    [
        ("--lab", "malformed-lab.xml", "not well-formed"),
        ("--grid", "start-outside-grid.xml", "outside the arena"),
        ("--param", "zero-simtime-config.xml", "SimTime"),
    ],
)
def test_a_bad_file_is_one_error_line_before_any_episode(flag: str, file: str, words: str) -> None:
    line = one_error_line(run(flag, str(DATA_DIR / file), *SHORT))
    assert file in line and words in line


def test_a_bad_output_path_fails_before_the_episodes(tmp_path: Path) -> None:
    line = one_error_line(run("--out", str(tmp_path / "missing" / "results.json"), *SHORT))
    assert "does not exist" in line


def test_rollout_checks_its_png_path_before_the_episode(tmp_path: Path) -> None:
    for bad in (tmp_path / "missing" / "run.png", tmp_path, tmp_path / "run.txt"):
        one_error_line(run("rollout", "--policy", "wander", "--png", str(bad), module="ciberrato_gym"))


def test_a_missing_filterpy_names_the_extra_to_install() -> None:
    code = (
        "import runpy, sys; sys.modules['filterpy'] = None; sys.argv[0] = 'run'; "
        "runpy.run_module('baselines.classical.run', run_name='__main__')"
    )
    line = one_error_line(run(*SHORT, code=code))
    assert "filterpy" in line and 'pip install -e ".[classical]"' in line
