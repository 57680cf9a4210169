"""The baselines' commands follow the one convention of tests/core/test_cli_convention.py.

Every ``python -m baselines.…`` module with a ``__main__`` (the ``classical``/``rl`` extras)
is walked: no ``--params``, ``--workers`` or ``--output`` shown, the old spellings hidden and
filling the new flags' arguments, ``-o`` is ``--out``.
"""

from __future__ import annotations

import pytest
from cli_parsers import command_main, convention_problems, main_modules, parser_of

MODULES = main_modules("baselines")


def test_the_walk_finds_the_runners() -> None:
    from ciberrato_gym.cli import BASELINE_RUNNERS

    assert set(BASELINE_RUNNERS) <= set(MODULES)
    assert {"baselines.classical.udp.client", "baselines.rl.tune_agent"} <= set(MODULES)


@pytest.mark.parametrize("module", MODULES)
def test_each_main_module_follows_the_convention(module: str, monkeypatch: pytest.MonkeyPatch) -> None:
    assert convention_problems(parser_of(command_main(module), monkeypatch)) == []


@pytest.mark.parametrize("module", ["baselines.rl.tune", "baselines.rl.racing"])
def test_the_old_spellings_of_a_tuning_run_still_work(module: str, monkeypatch: pytest.MonkeyPatch) -> None:
    parser = parser_of(command_main(module), monkeypatch)
    old = parser.parse_args(["--out", "d", "--workers", "3", "--params", "c.xml"])
    new = parser.parse_args(["-o", "d", "--jobs", "3", "--param", "c.xml"])
    assert vars(old) == vars(new) and new.workers == 3 and new.params == "c.xml"
    assert "--workers" not in parser.format_help() and "--params" not in parser.format_help()
