"""``serve`` binds its port before the package's heavy imports (the launcher, ``ciberrato_gym.launch``),
Gymnasium registration still works, a lab too big for a viewer's datagram is said at start-up,
and ``serve --help`` states every default. Loopback only, every wait bounded, no timed assert.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from ciberrato_gym import errors, launch
from ciberrato_gym.bench_build import rows_lab
from ciberrato_gym.resources import DEFAULT_CHALLENGE, DEFAULT_YEAR, preset
from ciberrato_gym.server import cli as serve_cli
from ciberrato_gym.server import flags

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))
TIMEOUT = 60

# Run first in the child (sitecustomize): on the first import of Gymnasium, say whether the port
# in $PORT is bound already.
SPY = """
import os, sys
PORT = int(os.environ["SPY_PORT"])

def _bound():
    with open("/proc/net/udp") as f:
        return any(len(c) > 1 and c[1].endswith(f":{PORT:04X}") for c in map(str.split, f))

class _Spy:
    def find_spec(self, name, path=None, target=None):
        if name == "gymnasium":
            sys.meta_path.remove(self)
            print("SPY bound" if _bound() else "SPY not bound", file=sys.stderr, flush=True)
        return None

sys.meta_path.insert(0, _Spy())
"""


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _spied(tmp: Path, port: int) -> dict[str, str]:
    (tmp / "sitecustomize.py").write_text(SPY)
    return dict(ENV, PYTHONPATH=f"{tmp}{os.pathsep}{ROOT}", SPY_PORT=str(port))


# --- which processes are the command ---------------------------------------------------------------


def test_the_launcher_knows_the_command_and_nothing_else() -> None:
    py = "/usr/bin/python3"
    assert launch.serve_args(["-m", "serve", "--sync"], [py, "-m", "ciberrato_gym", "serve", "--sync"]) == ["--sync"]
    assert launch.serve_args(["-m", "serve"], [py, "-X", "importtime", "-m", "ciberrato_gym", "serve"]) == []
    assert launch.serve_args(["-m", "serve"], [py, "-mciberrato_gym", "serve"]) == []
    assert launch.serve_args(["/venv/bin/ciberrato-gym", "serve", "--port", "0"], []) == ["--port", "0"]
    # not serve, or not the command: a submodule run with -m, a script, python -c, --debug
    assert launch.serve_args(["-m", "serve"], [py, "-m", "ciberrato_gym.server.bench", "serve"]) is None
    assert launch.serve_args(["/venv/bin/ciberrato-gym", "rollout"], []) is None
    assert launch.serve_args(["train.py", "serve"], [py, "train.py", "serve"]) is None
    assert launch.serve_args(["-c"], [py, "-c", "import ciberrato_gym"]) is None
    assert launch.serve_args(["/venv/bin/ciberrato-gym", "serve", "--debug"], []) is None
    assert launch.DEBUG_FLAG == errors.DEBUG_FLAG


def test_a_port_bound_for_other_arguments_is_closed_not_adopted() -> None:
    args = flags.build_parser().parse_args(["--port", "0"])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    flags._early = flags.Bound(["--port", "0"], args, sock)
    assert flags.adopt_early(["--port", "0", "--sync"]) is None
    assert sock.fileno() == -1 and flags._early is None


def test_nothing_slow_is_imported_before_the_bind() -> None:
    """The launcher's path to the bind imports the standard library and the package's
    import-free modules only: no Gymnasium, NumPy, pymunk, and no dataclasses (resources')."""
    code = (
        "import sys\n"
        "sys.argv = ['ciberrato-gym', 'serve', '--help']\n"  # bind_early parses, prints the help, exits 0
        "try:\n"
        "    import ciberrato_gym\n"
        "except SystemExit as end:\n"
        "    assert end.code == 0\n"
        "slow = {'gymnasium', 'numpy', 'pymunk', 'dataclasses', 'ciberrato_gym.resources'} & set(sys.modules)\n"
        "print(sorted(slow), file=sys.stderr)\n"
    )
    run = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True, env=ENV, timeout=TIMEOUT)
    assert run.returncode == 0 and "usage: ciberrato-gym serve" in run.stdout
    assert run.stderr.strip() == "[]"


def test_the_help_names_the_presets_challenge_and_year() -> None:
    helps = {a.option_strings[0]: a.help or "" for a in flags.build_parser()._actions if a.option_strings}
    assert f"default {DEFAULT_CHALLENGE}" in helps["--challenge"] and f"default {DEFAULT_YEAR}" in helps["--year"]


# --- the port is bound before Gymnasium is imported ------------------------------------------------


@pytest.mark.parametrize("how", ["python -m", "console script"])
def test_serve_binds_before_gymnasium_is_imported_and_answers(tmp_path: Path, how: str) -> None:
    port = _free_port()
    serve = ["serve", "--port", str(port), "--max-seconds", "20", "--sync", "--autostart"]
    if how == "python -m":
        cmd = [sys.executable, "-m", "ciberrato_gym", *serve]
    else:  # what pip's script does; its file name is what makes it the command
        script = tmp_path / "ciberrato-gym"
        script.write_text("import sys\nfrom ciberrato_gym.cli import main\nsys.exit(main())\n")
        cmd = [sys.executable, str(script), *serve]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=_spied(tmp_path, port), cwd=tmp_path)
    try:
        assert proc.stderr is not None
        first = proc.stderr.readline()
        assert first.strip() == "SPY bound"
        listening = proc.stderr.readline()
        assert f"listening on 127.0.0.1:{port}" in listening  # the pre-bound socket is the server's
    finally:
        proc.kill()
        proc.communicate(timeout=TIMEOUT)


def test_a_bad_flag_ends_before_gymnasium_with_one_line_and_nothing_bound(tmp_path: Path) -> None:
    port = _free_port()
    cmd = [sys.executable, "-m", "ciberrato_gym", "serve", "--port", str(port), "--robots", "0"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=_spied(tmp_path, port), timeout=TIMEOUT)
    assert run.returncode == 2
    assert run.stderr.splitlines() == ["ciberrato-gym serve: --robots 0: must be greater than 0"]  # no SPY: no import


def test_a_taken_port_is_one_line_and_exit_2_from_the_launcher(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as held:
        held.bind(("127.0.0.1", 0))
        port = held.getsockname()[1]
        cmd = [sys.executable, "-m", "ciberrato_gym", "serve", "--port", str(port)]
        run = subprocess.run(cmd, capture_output=True, text=True, env=_spied(tmp_path, port), timeout=TIMEOUT)
    assert run.returncode == 2 and len(run.stderr.splitlines()) == 1 and "is taken" in run.stderr


def test_gymnasium_registration_still_works_in_a_fresh_interpreter() -> None:
    code = (
        "import gymnasium as gym\n"
        "env = gym.make('ciberrato_gym:CiberRato-C4-v0')\n"  # imports ciberrato_gym, finds the id
        "import ciberrato_gym\n"
        "assert set(ciberrato_gym.ENV_SPECS) <= set(gym.registry)\n"
        "print('ok')\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=TIMEOUT)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr


# --- a lab too big for a viewer's datagram (§9.5) ---------------------------------------------------


def _big_lab(tmp: Path) -> list[str]:
    lab = tmp / "big.xml"
    lab.write_text(rows_lab(walls=600))  # its walls written out: more than one datagram
    return ["--lab", str(lab), "--grid", str(preset()[1])]


def test_a_lab_viewers_cannot_get_is_a_warning_at_start_up(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "ciberrato_gym", "serve", "--port", "0", "--max-seconds", "0.2", *_big_lab(tmp_path)]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=TIMEOUT, cwd=tmp_path)
    assert run.returncode == 0
    warnings = [line for line in run.stderr.splitlines() if "warning:" in line]
    assert len(warnings) == 1 and "big.xml" in warnings[0] and "UDP datagram" in warnings[0]


def test_a_lab_viewers_cannot_get_with_web_is_one_line_and_exit_2(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "ciberrato_gym", "serve", "--port", "0", "--web", "0", *_big_lab(tmp_path)]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=TIMEOUT, cwd=tmp_path)
    assert run.returncode == 2
    assert len(run.stderr.splitlines()) == 1 and "--web" in run.stderr and "UDP datagram" in run.stderr


# --- serve --help ------------------------------------------------------------------------------------


def test_every_option_of_serve_help_states_its_default_in_plain_text() -> None:
    parser = serve_cli.build_parser()
    options = [a for a in parser._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]
    assert len(options) > 20
    for action in options:
        assert action.help and "default" in action.help, action.option_strings
        assert "``" not in action.help and ":ref:" not in action.help, action.option_strings
    helps = {a.option_strings[0]: a.help or "" for a in options}
    assert "default 6000" in helps["--port"] and "default 127.0.0.1" in helps["--host"]
    assert "default 2" in helps["--sync-silence"] and "default 1" in helps["--grace"]
    assert "default 0" in helps["--sync-settle"] and "default 1000" in helps["--sync-timeout"]
