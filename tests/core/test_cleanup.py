"""Issue 20, items 5 and 6: every command module's ``__main__`` runs through the one error guard
(``ciberrato_gym.errors.run_cli``), which also ends quietly on a closed pipe."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ciberrato_gym.errors import EXIT_PIPE, EXIT_USAGE

ROOT = Path(__file__).resolve().parents[2]
MAIN_BLOCK = re.compile(r'^if __name__ == "__main__":\n((?:[ \t]+.*\n|\n)*)', re.MULTILINE)
# The package's own entry points call cli.main, which runs every sub-command through guarded.
TOP_LEVEL = {"ciberrato_gym/__main__.py", "ciberrato_gym/cli.py"}


def _command_modules() -> list[str]:
    files = sorted(ROOT.glob("ciberrato_gym/**/*.py")) + sorted(ROOT.glob("baselines/**/*.py"))
    return [str(f.relative_to(ROOT)) for f in files if MAIN_BLOCK.search(f.read_text())]


@pytest.mark.parametrize("path", [p for p in _command_modules() if p not in TOP_LEVEL])
def test_every_main_block_runs_through_run_cli(path: str) -> None:
    block = MAIN_BLOCK.search((ROOT / path).read_text())
    assert block is not None, f"{path}: no readable __main__ block"
    assert "run_cli(main)" in block.group(1), f"{path}: its __main__ bypasses ciberrato_gym.errors.run_cli"


def _run(code: str, close_stdout: bool) -> subprocess.CompletedProcess[bytes]:
    run = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    if close_stdout:
        run.stdout.close()  # type: ignore[union-attr]  # the reader is gone before the command writes
        _, err = run.communicate(timeout=60)
        return subprocess.CompletedProcess(run.args, run.returncode, b"", err)
    out, err = run.communicate(timeout=60)
    return subprocess.CompletedProcess(run.args, run.returncode, out, err)


def test_run_cli_ends_quietly_on_a_closed_pipe() -> None:
    code = "from ciberrato_gym.errors import run_cli\nrun_cli(lambda argv: print('line\\n' * 100000))"
    run = _run(code, close_stdout=True)
    assert run.stderr.decode() == ""
    assert run.returncode == EXIT_PIPE == 141


def test_a_module_main_reports_bad_input_in_one_line() -> None:
    """``python -m baselines.line.run --lab NOPE``-style input: one ``error:`` line, exit 2."""
    code = (
        "from ciberrato_gym.errors import run_cli\n"
        "def main(argv): raise OSError(2, 'No such file', argv[0])\n"
        "run_cli(main, ['nope.xml'])"
    )
    run = _run(code, close_stdout=False)
    assert run.stderr.decode().strip() == "error: nope.xml: No such file"
    assert run.returncode == EXIT_USAGE
