"""The README's server recipes, run as written (issue 19): every line of the server section's
code block that starts ``mainRob.py`` is run by bash, unchanged, in a scratch folder where
``mainRob.py`` is ``clients/pclient_like.py`` (the official sample agent is GPL and fetched by
nothing: the stand-in behaves like it: one registration, a 2 s time-out, LEDs and motors in
separate datagrams) and ``ciberrato-gym`` is this checkout's. The recipes use the default port
6000, so they run in a private network namespace when one can be made (root), else only if
the port is free. Checked: the run has all its cycles, the robot moves, the log is whole.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from ciberrato_gym.logread import read_log
from ciberrato_gym.resources import preset

ROOT = Path(__file__).resolve().parents[2]
CLIENTS = ROOT / "tests" / "clients"
SECTION = "## Run your existing agent"


def readme_recipes() -> list[str]:
    """The command lines of the server section's bash block that run ``mainRob.py``."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index(SECTION) :]
    block = re.search(r"```bash\n(.*?)```", section, re.S)
    assert block, "no bash block in the README's server section"
    return [line for line in block.group(1).splitlines() if "mainRob.py" in line and not line.startswith("#")]


def _netns() -> list[str] | None:
    """A prefix that runs a bash line in a fresh network namespace with loopback up, if allowed."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return None
    probe = subprocess.run(["unshare", "-n", "ip", "link", "set", "lo", "up"], capture_output=True, timeout=10)
    return ["unshare", "-n"] if probe.returncode == 0 else None


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _scratch(tmp: Path) -> dict[str, str]:
    """mainRob.py (the stand-in) and a ``ciberrato-gym`` command of this checkout, first on PATH."""
    shutil.copy(CLIENTS / "pclient_like.py", tmp / "mainRob.py")
    shutil.copy(CLIENTS / "croblink_like.py", tmp / "croblink_like.py")
    bin_dir = tmp / "bin"
    bin_dir.mkdir()
    for name, target in (("ciberrato-gym", f"{sys.executable} -m ciberrato_gym"), ("python3", sys.executable)):
        script = bin_dir / name
        script.write_text(f'#!/bin/sh\nexec {target} "$@"\n')
        script.chmod(0o755)
    return dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", PYTHONPATH=str(ROOT))


def test_the_readme_has_both_agent_recipes() -> None:
    recipes = readme_recipes()
    assert any("--agent" in r for r in recipes) and any("--background" in r for r in recipes), recipes


@pytest.mark.parametrize("recipe", readme_recipes())
def test_a_readme_recipe_runs_the_c4_preset_with_the_robot_moving(recipe: str, tmp_path: Path) -> None:
    prefix = _netns()
    if prefix is None and not _port_free(6000):
        pytest.skip("port 6000 is taken and no private network namespace can be made")
    env = _scratch(tmp_path)
    line = f"ip link set lo up && {recipe}" if prefix else recipe
    run = subprocess.run([*(prefix or []), "bash", "-c", line], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=300)  # fmt: skip
    if "--agent" in recipe:
        assert run.returncode == 0, run.stderr[-2000:]
    log = tmp_path / "run.log"
    read = read_log(log)
    assert read.error is None, read.error
    sim_time = int(re.search(r'SimTime="(\d+)"', preset()[2].read_text()).group(1))  # type: ignore[union-attr]
    assert read.entries[-1][0] == sim_time
    poses = {r.pos[:2] for _, robots in read.entries for r in robots}
    assert len(poses) > 100, "the robot hardly moved"
    assert "mode 3" in run.stderr and f"robot 1 'pClient1': {sim_time} cycles" in run.stderr
