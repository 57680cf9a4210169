"""One command line (issue 22): ``ciberrato-gym --version``, every usage says ``ciberrato-gym …``,
help texts in plain words with every option's default, baselines listed, a closed pipe ends quietly,
and bad numbers are one error line with exit 2."""

from __future__ import annotations

import argparse
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest
from cli_parsers import parser_of

import ciberrato_gym
from ciberrato_gym import bench, cli, rollout

ROOT = Path(__file__).resolve().parents[2]
# serve and view belong to the server's and the viewer's parts; their help is checked there.
OWN = ("rollout", "replay", "fidelity", "bench", "reference", "score", "generate")
RUNNERS = ("baselines.classical.run", "baselines.line.run")
REST_MARKUP = re.compile(r"``|:(?:mod|func|class|data|meth|attr):`")


def _command_main(name: str):
    module, func, _ = cli.COMMANDS[name]
    return getattr(importlib.import_module(module), func)


def _parsers(monkeypatch) -> dict[str, argparse.ArgumentParser]:
    found = {f"ciberrato-gym {name}": parser_of(_command_main(name), monkeypatch) for name in OWN}
    for module in RUNNERS:
        found[f"python -m {module}"] = parser_of(importlib.import_module(module).main, monkeypatch)
    return found


def test_version(capsys) -> None:
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"ciberrato-gym {ciberrato_gym.__version__}"


def test_every_usage_names_the_command_it_is_run_as(monkeypatch) -> None:
    for command, parser in _parsers(monkeypatch).items():
        assert parser.format_usage().startswith(f"usage: {command} "), command


def test_help_texts_carry_no_restructuredtext(monkeypatch) -> None:
    for command, parser in _parsers(monkeypatch).items():
        assert not REST_MARKUP.search(parser.format_help()), command
    assert not REST_MARKUP.search(cli._usage())


def test_every_option_has_a_help_text_with_its_default(monkeypatch) -> None:
    for command, parser in _parsers(monkeypatch).items():
        for action in parser._actions:
            if not action.option_strings or isinstance(action, argparse._HelpAction):
                continue
            if action.help == argparse.SUPPRESS and set(action.option_strings) <= set(cli.RENAMED_FLAGS):
                continue  # an old spelling, hidden on purpose (tests/core/test_cli_convention.py)
            flag = f"{command} {action.option_strings[-1]}"
            assert action.help and action.help != argparse.SUPPRESS, f"{flag} has no help text"
            if (
                action.default is not None
                and action.default is not False
                and not isinstance(action, argparse._StoreTrueAction)
            ):
                assert "default" in action.help, f"{flag}: the help does not give the default {action.default!r}"


def test_the_baseline_runners_are_listed_with_their_module_commands(capsys) -> None:
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for module in cli.BASELINE_RUNNERS:
        assert f"python -m {module}" in out
        assert importlib.util.find_spec(module) is not None, module
        assert callable(importlib.import_module(module).main), module
    assert max(len(line) for line in out.splitlines()) <= 100


@pytest.mark.parametrize("argv", [["rollout", "--list-policies"], ["--help"], ["--version"]])
def test_a_closed_pipe_ends_quietly(argv) -> None:
    """``rollout --list-policies | head -1``: the reader is gone before the command writes."""
    run = subprocess.Popen([sys.executable, "-m", "ciberrato_gym", *argv], cwd=ROOT,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    run.stdout.close()  # before Python has even started: every write meets a closed pipe
    _, err = run.communicate(timeout=60)
    assert err.decode() == ""
    assert run.returncode == cli.EXIT_PIPE


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["rollout", "--seed", "-1", "--policy", "wander"], "--seed"),
        (["bench", "--steps", "-10"], "--steps"),
        (["bench", "--steps", "0"], "--steps"),
        (["bench", "--resets", "0"], "--resets"),
        (["bench", "--repeats", "0"], "--repeats"),
    ],
)
def test_an_out_of_range_number_is_one_error_line(argv, flag, capsys) -> None:
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith(f"error: {flag} must be at least") and len(captured.err.splitlines()) == 1


def test_an_unknown_env_to_bench_is_one_error_line(capsys) -> None:
    assert cli.main(["bench", "--env", "nosuch", "--steps", "10"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: unknown env 'nosuch'") and len(err.splitlines()) == 1


def test_bench_runs_with_small_counts(capsys) -> None:
    assert bench.main(["--steps", "20", "--resets", "2", "--repeats", "1"]) == 0
    assert "steps/s" in capsys.readouterr().out


def test_the_rollout_header_names_the_year_and_file_beside_the_labs_own_name(capsys) -> None:
    """rmi-2324/C1-lab.xml names itself "RMI-2223 C1 Lab" (the file's Name): year and file say which it is."""
    lab = ciberrato_gym.resources.labs_dir() / "rmi-2324" / "C1-lab.xml"
    name = re.search(r'Name="([^"]*)"', lab.read_text()).group(1)
    env = __import__("gymnasium").make("ciberrato_gym:CiberRato-C1-2324-v0")
    label = rollout.lab_label(env.unwrapped, None)
    assert label == f"lab rmi-2324/C1-lab.xml (year rmi-2324, named {name!r})"


def test_the_mode_7_summary_counts_points_and_mode_4_cells() -> None:
    """§8.5.4: mode 7 pays points 0.5 apart on the 45° loop; §8.5.3: mode 4 pays 1 × 1 cells."""
    official = {"score": 7160, "laps": 3, "loop_cells": 228}
    assert rollout.summary(official, 7)[0].endswith("3 laps of 228 points")
    assert rollout.summary(official, 4)[0].endswith("3 laps of 228 cells")
    assert rollout.summary(official, 1)[0].endswith("cells")


def test_a_mode_7_rollout_counts_its_laps_in_points_and_names_the_year(capsys) -> None:
    """§8.5.5: the rmi-2324 C1 loop has 228 points (mode 7); the header names year and file."""
    assert cli.main(["rollout", "--env", "CiberRato-C1-2324-v0", "--policy", "wander"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("CiberRato-C1-2324-v0, lab rmi-2324/C1-lab.xml (year rmi-2324, named ")
    assert re.search(r"^live score -?\d+, \d+ laps of 228 points$", out, re.M)
