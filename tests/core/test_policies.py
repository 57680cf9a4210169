"""Policies by name or MODULE:NAME, ``rollout --env ID --policy ...`` on every task, the "Write your
own agent" loop of docs/getting-started.md as written, and the core never importing the baselines."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import ciberrato_gym
from ciberrato_gym import cli, rollout
from ciberrato_gym.policies import PolicyError, available, load_factory
from ciberrato_gym.resources import preset

ROOT = Path(__file__).resolve().parents[2]
TASK_IDS = list(ciberrato_gym.ENV_SPECS)

USER_AGENT = textwrap.dedent(
    """
    import numpy as np

    class FinishAgent:
        '''Sends Finish at once where the task offers it, else stands still.'''

        def __init__(self, env):
            self.n = env.action_space.shape[0]
            self.resets = 0

        def reset(self, obs, info):
            self.resets += 1

        def act(self, obs, info):
            action = np.zeros(self.n, dtype=np.float32)
            if self.n > 2:
                action[2] = 1.0
            return action

        def path_text(self):
            return "0 0\\n0 0\\n"
    """
)


def _guide_block(heading: str) -> str:
    """The first ```python block after ``heading`` in docs/getting-started.md."""
    text = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    section = text.split(heading, 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, f"no python block under {heading}"
    return match.group(1)


def test_the_shipped_policies_are_known_by_name() -> None:
    known = available()
    assert {"wander", "classical"} <= set(known)
    assert callable(load_factory("wander"))  # classical's: tests/baselines/test_policies_classical.py


def test_without_the_classical_extra_rollout_runs_wander_and_says_so(monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "filterpy", None)  # as if the classical extra were not installed
    assert rollout.default_policy()[0] == "wander"
    assert cli.main(["rollout", "--env", "CiberRato-C2-v0"]) == 0
    captured = capsys.readouterr()
    assert ", policy wander, seed 0" in captured.out.splitlines()[0]
    note = captured.err.strip().splitlines()
    assert len(note) == 1 and "filterpy" in note[0] and 'pip install -e ".[classical]"' in note[0]


def test_installed_packages_register_policies_by_entry_point(monkeypatch) -> None:
    """A package's ``[project.entry-points."ciberrato_gym.policies"]`` names its policy."""
    from importlib.metadata import EntryPoint

    import ciberrato_gym.policies as policies

    theirs = EntryPoint(name="theirs", value="ciberrato_gym.policies:WanderPolicy", group=policies.GROUP)
    monkeypatch.setattr(policies, "entry_points", lambda group: [theirs] if group == policies.GROUP else [])
    assert available()["theirs"] == "ciberrato_gym.policies:WanderPolicy"
    assert {"wander", "classical"} <= set(available())  # the shipped ones without metadata
    assert load_factory("theirs") is policies.WanderPolicy


def test_the_shipped_names_are_the_entry_points_of_pyproject() -> None:
    """``policies.SHIPPED`` (a checkout without fresh metadata) says what pyproject.toml registers."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    from ciberrato_gym.policies import GROUP, SHIPPED

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["entry-points"][GROUP] == SHIPPED


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("nosuch", "unknown policy 'nosuch'"),
        ("nosuch_module_xyz:Agent", "cannot import nosuch_module_xyz"),
        ("ciberrato_gym.policies:GROUP", "no callable 'GROUP'"),
        ("missing/agent.py:Agent", "does not exist"),
    ],
)
def test_bad_policy_names_are_one_clear_error(spec: str, message: str) -> None:
    with pytest.raises(PolicyError, match=re.escape(message)):
        load_factory(spec)


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_a_users_module_name_policy_runs_on_every_task(env_id, tmp_path, monkeypatch, capsys) -> None:
    (tmp_path / "user_agent_mod.py").write_text(USER_AGENT)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert rollout.main(["--env", env_id, "--policy", "user_agent_mod:FinishAgent"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{env_id}, lab ") and "cycles" in out


def test_a_policy_file_path_works_too(tmp_path, capsys) -> None:
    agent = tmp_path / "my_file_agent.py"
    agent.write_text(USER_AGENT)
    assert rollout.main(["--env", "CiberRato-C3-v0", "--policy", f"{agent}:FinishAgent"]) == 0
    out = capsys.readouterr().out
    assert "finished (Finish sent) after 1 cycles" in out
    # "0 0 / 0 0" repeats the start: "Error in path", score 0 (§8.3).
    assert "path score 0 / 1 (" in out


@pytest.mark.parametrize(
    ("env_id", "present", "absent"),
    [
        ("CiberRato-C1-v0", ["live score", "laps of"], ["map score", "path score"]),
        ("CiberRato-C2-v0", ["map score"], ["path score", "laps"]),
        ("CiberRato-C3-v0", ["path score"], ["map score", "laps"]),
        ("CiberRato-C4-v0", ["map score", "path score", "finished at the start"], ["laps"]),
    ],
)
def test_rollout_summary_fits_the_task(env_id, present, absent, capsys) -> None:
    assert rollout.main(["--env", env_id, "--policy", "wander"]) == 0
    out = capsys.readouterr().out
    assert all(p in out for p in present) and not any(a in out for a in absent)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "CartPole-v1"], "unknown env 'CartPole-v1'"),
        (["--policy", "nosuch"], "unknown policy 'nosuch'"),
    ],
)
def test_rollout_bad_input_is_one_error_line(argv, message, capsys) -> None:
    assert cli.main(["rollout", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and len(err.strip().splitlines()) == 1


def test_rollout_refuses_an_episode_that_never_ends(tmp_path, capsys) -> None:
    config = Path(preset()[2]).read_text()
    params = tmp_path / "never.xml"
    params.write_text(re.sub(r'SimTime="\d+"', 'SimTime="0"', config, count=1))
    assert cli.main(["rollout", "--policy", "wander", "--param", str(params)]) == 2
    assert "endless run" in capsys.readouterr().err


def test_the_guide_agent_loop_runs_as_written(tmp_path, monkeypatch, capsys) -> None:
    code = _guide_block("## Write your own agent")
    namespace: dict = {"__name__": "__main__"}  # run as a script
    exec(compile(code, "getting-started.md", "exec"), namespace)
    official = namespace["official"]
    assert {"cycles", "collisions", "finished_at_start", "map_score", "map_max", "path_score"} <= set(official)
    assert "cycles" in capsys.readouterr().out
    # ... and saved as my_agent.py it runs with the guide's rollout command, which imports it:
    # the module's own episode (a line "N cycles, … finished at start: …") must not run then.
    (tmp_path / "my_agent.py").write_text(code)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert rollout.main(["--env", "CiberRato-C4-v0", "--policy", "my_agent:MyAgent"]) == 0
    out = capsys.readouterr().out
    assert "finished at start:" not in out and out.startswith("CiberRato-C4-v0, ")


def test_the_core_never_imports_the_baselines() -> None:
    for path in (ROOT / "ciberrato_gym").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            assert not any(n == "baselines" or n.startswith("baselines.") for n in names), f"{path}: {names}"
    probe = (
        "import sys, ciberrato_gym, ciberrato_gym.envs.tasks, ciberrato_gym.rollout, ciberrato_gym.policies, "
        "ciberrato_gym.scoring.grading; import gymnasium as gym; gym.make('ciberrato_gym:CiberRato-C4-v0').reset(); "
        "print([m for m in sys.modules if m.split('.')[0] == 'baselines'])"
    )
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
