"""Every ``ciberrato-gym`` command of the README runs as written and prints the last line it says.

The README's commands grade the classical agent (``rollout``, ``score`` its files, ``grade`` its
UDP client): the ``classical`` extra. tests/core/test_docs.py checks that every README command is
run here or by .ci/run.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from readme_commands import ROOT, bash_lines, how_checked, readme_commands

from ciberrato_gym import cli


def _agent_files(folder: Path) -> None:
    """myagent.map / myagent.path: what the classical agent hands in after a C4 episode (seed 0)."""
    from ciberrato_gym.policies import env_kwargs, load_factory, make_policy
    from ciberrato_gym.rollout import run_episode

    factory = load_factory("classical")
    env = gym.make("ciberrato_gym:CiberRato-C4-v0", **env_kwargs(factory))
    policy = make_policy(factory, env)
    run_episode(env, policy, 0)
    (folder / "myagent.map").write_text(policy.map_text())
    (folder / "myagent.path").write_text(policy.path_text())


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """A folder as a user has it: the shipped mazes beside them and their agent's files."""
    folder = tmp_path_factory.mktemp("readme")
    (folder / "mazes").symlink_to(ROOT / "mazes")
    _agent_files(folder)
    return folder


@pytest.mark.parametrize("command", [c for c in readme_commands() if how_checked(c) == "here"])
def test_each_readme_command_runs_as_written(command: str, workdir: Path) -> None:
    words = shlex.split(command)
    if words[1] not in cli.COMMANDS:
        pytest.skip(f"ciberrato-gym {words[1]} is another part's command, not merged here yet")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, "-m", "ciberrato_gym", *words[1:]], cwd=workdir, env=env,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr
    # A "# last line: …" comment on the command's line says what it prints last.
    line = next(x for x in bash_lines() if command in shlex.join(shlex.split(x, comments=True)))
    expected = re.search(r"# last line: (.*)$", line)
    if expected:
        assert run.stdout.strip().splitlines()[-1] == expected.group(1).strip()
