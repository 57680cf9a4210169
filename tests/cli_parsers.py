"""Every command-line parser of the project, caught as the command's ``main`` builds it.

For tests/core/test_cli.py and the convention tests (tests/core/test_cli_convention.py, the
core's commands, and tests/baselines/test_cli_convention_baselines.py, the baselines'): a command
is a ``ciberrato-gym`` sub-command (:data:`ciberrato_gym.cli.COMMANDS`) or a module with an
``if __name__ == "__main__":`` block. Its ``main`` runs until it asks argparse to parse; the
parser is taken there, before anything runs.
"""

from __future__ import annotations

import argparse
import ast
import importlib
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def main_modules(package: str) -> list[str]:
    """The dotted names of ``package``'s modules that run as ``python -m`` (an ``if __name__ == "__main__":``)."""
    found = []
    for path in sorted((ROOT / package).rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            test = node.test if isinstance(node, ast.If) else None
            if isinstance(test, ast.Compare) and isinstance(test.left, ast.Name) and test.left.id == "__name__":
                parts = path.relative_to(ROOT).with_suffix("").parts
                found.append(".".join(parts[:-1] if parts[-1] == "__main__" else parts))
    return found


class _Caught(BaseException):  # a BaseException: no ``except Exception`` of a main swallows it
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        super().__init__(parser.prog)
        self.parser = parser


def parser_of(main: Callable[[list[str]], object], monkeypatch: pytest.MonkeyPatch) -> argparse.ArgumentParser:
    """The parser ``main`` parses its arguments with (it parses nothing: it is stopped there)."""

    def caught(self: argparse.ArgumentParser, *_: object, **__: object) -> None:
        raise _Caught(self)

    with monkeypatch.context() as patch:
        patch.setattr(argparse.ArgumentParser, "parse_known_args", caught)
        patch.setattr(argparse.ArgumentParser, "parse_known_intermixed_args", caught)
        try:
            main(["--help"])
        except _Caught as found:
            return found.parser
    raise AssertionError(f"{main.__module__}.{main.__name__} parsed no arguments with argparse")


def command_main(module: str, func: str = "main") -> Callable[[list[str]], object]:
    return getattr(importlib.import_module(module), func)


def all_parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """``parser`` and its sub-commands' parsers, depth first."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):  # an alias maps to the same parser
                yield from all_parsers(sub)


def convention_problems(parser: argparse.ArgumentParser) -> list[str]:
    """Where ``parser`` (or a sub-command's) breaks the convention of :mod:`ciberrato_gym.cli`.

    A renamed flag's old spelling may remain only hidden from --help and filling the same
    argument as the new one; ``-o`` is ``--out``.
    """
    from ciberrato_gym.cli import RENAMED_FLAGS

    problems = []
    for each in all_parsers(parser):
        visible = [a for a in each._actions if a.help != argparse.SUPPRESS]
        for action in each._actions:
            names = set(action.option_strings)
            for old in sorted(names & set(RENAMED_FLAGS)):
                new = RENAMED_FLAGS[old]
                if action.help != argparse.SUPPRESS:
                    problems.append(f"{each.prog}: {old} is shown (the convention's name is {new})")
                elif not any(new in a.option_strings and a.dest == action.dest for a in visible):
                    problems.append(f"{each.prog}: the hidden {old} fills no {new}")
            if "-o" in names and "--out" not in names:
                problems.append(f"{each.prog}: -o is {'/'.join(action.option_strings)}, not --out")
    return problems
