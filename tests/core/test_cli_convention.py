"""One command-line convention (issue 20): ``--param``, ``--jobs``, ``-o/--out`` in every command.

Every ``ciberrato-gym`` sub-command of the core and every ``python -m ciberrato_gym.…`` module is
walked (its parser caught as its ``main`` builds it, :mod:`cli_parsers`): no ``--params``,
``--workers`` or ``--output`` is shown, an old spelling left for existing scripts is hidden and
fills the new flag's argument, and ``-o`` is ``--out``. The baselines' commands:
tests/baselines/test_cli_convention_baselines.py.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from cli_parsers import command_main, convention_problems, main_modules, parser_of

from ciberrato_gym import cli

COMMANDS = {
    name: (module, func) for name, (module, func, _) in cli.COMMANDS.items() if module.startswith("ciberrato_gym.")
}
# python -m ciberrato_gym.X; ciberrato_gym.cli is the dispatcher of COMMANDS (no parser of its own).
MODULES = [m for m in main_modules("ciberrato_gym") if m != "ciberrato_gym.cli"]


def test_the_walk_finds_the_commands_and_modules() -> None:
    assert {"rollout", "replay", "generate", "reference", "score", "serve", "view", "grade"} <= set(COMMANDS)
    assert {"ciberrato_gym.fidelity", "ciberrato_gym.server.bench", "ciberrato_gym.bench"} <= set(MODULES)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_subcommand_follows_the_convention(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    assert convention_problems(parser_of(command_main(*COMMANDS[name]), monkeypatch)) == []


@pytest.mark.parametrize("module", MODULES)
def test_each_main_module_follows_the_convention(module: str, monkeypatch: pytest.MonkeyPatch) -> None:
    assert convention_problems(parser_of(command_main(module), monkeypatch)) == []


@pytest.mark.parametrize("name", ["generate", "replay", "reference"])
def test_the_old_output_spelling_still_fills_out(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    parser = parser_of(command_main(*COMMANDS[name]), monkeypatch)
    out = next(a for a in parser._actions if "--out" in a.option_strings)
    required = [a for a in parser._actions if a.required]
    # Any value satisfies the required ones: only -o / --out / --output is looked at.
    given = [word for a in required for word in ([a.option_strings[0], "1"] if a.option_strings else ["x"])]
    for flag in ("-o", "--out", "--output"):
        args = parser.parse_args([*given, flag, "f.xml"])
        assert Path(getattr(args, out.dest)) == Path("f.xml"), flag
    assert "--output" not in parser.format_help()


def test_the_check_sees_a_shown_old_spelling_and_a_stray_o() -> None:
    parser = argparse.ArgumentParser(prog="demo")
    parser.add_argument("--workers", type=int)
    parser.add_argument("-o", "--output")
    problems = convention_problems(parser)
    assert any("--workers is shown" in p for p in problems) and any("-o is -o/--output" in p for p in problems)


def test_keep_old_spelling_hides_the_old_name_and_keeps_the_default() -> None:
    parser = argparse.ArgumentParser(prog="demo")
    cli.keep_old_spelling(parser, parser.add_argument("--jobs", dest="workers", type=int, default=2))
    assert parser.parse_args([]).workers == 2
    assert parser.parse_args(["--workers", "5"]).workers == 5 == parser.parse_args(["--jobs", "5"]).workers
    assert "--workers" not in parser.format_help() and convention_problems(parser) == []
