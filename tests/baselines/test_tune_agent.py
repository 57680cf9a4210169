"""``ciberrato-gym tune-agent`` (issue 21, item 2): a user's agent command tuned by the racing of the
classical tuning, chosen on validation episodes, tested once on held-out mazes.

The agent is the project's ``tests/agents/waiter.py``: perfect on every run (it hands in the
reference map and the best tour, as ``oracle``), finishing in its start cell ``WAIT_CYCLES``
cycles after the start. So the best value is known from the agent's definition (the lowest), and
a tuner that works must find one below the default. ``crash.py`` dies, ``hang.py`` never answers.
Every run is bounded by its wall-time limit and every subprocess by a timeout; no assertion is
about time.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

import pytest
from interrupt import interrupted
from test_rl_distributed import postgres_url  # noqa: F401 - the temporary PostgreSQL server fixture

from baselines.rl.agent_evaluator import AgentEvaluator, values_of
from baselines.rl.evaluator import EpisodeSpec
from baselines.rl.param_space import Param, load_space
from ciberrato_gym.grade import AgentSpec
from ciberrato_gym.mazegen import benchmark_set

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "tests" / "agents"
DEFAULT_WAIT = 300
SPACE = f'[[param]]\nname = "WAIT_CYCLES"\nlow = 0\nhigh = 400\ninteger = true\ndefault = {DEFAULT_WAIT}\n'
SUBPROCESS_S = 300.0
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def waiter() -> list[str]:
    return [sys.executable, str(AGENTS / "waiter.py")]


def tune_command(tmp_path: Path, out: Path, *extra: str, budget: int = 12) -> list[str]:
    space = tmp_path / "space.toml"
    space.write_text(SPACE, encoding="utf-8")
    mazes = tmp_path / "mazes"
    if not mazes.exists():  # three training mazes, one held-out maze
        mazes.mkdir()
        for lab in benchmark_set("train")[:3]:
            for name in (lab.name, lab.name.replace("-lab", "-grid")):  # a lab and the grid beside it
                (mazes / name).symlink_to(lab.parent / name)
    return [sys.executable, "-m", "ciberrato_gym", "tune-agent", "--space", str(space), "--maze", str(mazes),
            "--budget", str(budget), "--episodes", "3", "--jobs", "2", "--finalists", "1", "--validation", "2",
            "--test-maze", str(benchmark_set("test")[0]), "--test-seeds", "2", "--timeout", "30",
            "--exit-wait", "2", "--out", str(out), "--no-progress", *extra, "--", *waiter()]  # fmt: skip


def run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=SUBPROCESS_S)


def agent_processes(marker: str) -> list[str]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if marker in cmdline:
                found.append(cmdline)
    return found


def test_values_reach_the_agent_as_text_of_their_type() -> None:
    space = (Param("N", 1, 9, integer=True), Param("X", 0.0, 1.0))
    assert values_of({"N": 3.0, "X": 0.25}, space) == {"N": "3", "X": "0.25"}


def test_a_crashing_agent_is_an_imperfect_result_not_an_exception(tmp_path: Path) -> None:
    agent = AgentSpec((sys.executable, str(AGENTS / "crash.py")), timeout_s=30, exit_wait_s=2)
    evaluator = pickle.loads(pickle.dumps(AgentEvaluator(agent, (Param("X", 0.0, 1.0),))))  # sent to workers
    perfect_one = AgentEvaluator(
        AgentSpec(tuple(waiter()), timeout_s=30, exit_wait_s=2), (Param("WAIT_CYCLES", 0, 9, integer=True),)
    )
    episode = EpisodeSpec(str(benchmark_set("test")[0]), 0)
    crashed = evaluator.evaluate({"X": 0.5}, episode)
    fine = perfect_one.evaluate({"WAIT_CYCLES": 5}, episode)
    assert crashed.record["status"] == "crash" and not crashed.perfect
    assert fine.perfect and crashed.cost > fine.cost
    missing = AgentEvaluator(AgentSpec(("/nonexistent/agent",), timeout_s=30), ()).evaluate({}, episode)
    assert missing.record["status"] == "no_start" and not missing.perfect and missing.cost > fine.cost


def test_tune_agent_finds_a_faster_value_than_the_default_and_prints_how_to_run_it(tmp_path: Path) -> None:
    out = tmp_path / "run"
    done = run(tune_command(tmp_path, out))
    assert done.returncode == 0, done.stderr
    result = json.loads((out / "result.json").read_text())
    chosen = int(result["values"]["WAIT_CYCLES"])
    assert chosen < DEFAULT_WAIT  # the agent finishes WAIT_CYCLES after the start: lower is faster
    rows = {r["gains_label"]: r for r in result["heldout"]["rows"]}
    assert set(rows) == {"default", result["chosen"]}
    assert rows[result["chosen"]]["cycles_median"] < rows["default"]["cycles_median"]
    assert all(r["perfect"] == 1.0 for r in rows.values())  # the held-out runs of both sets are all perfect
    lo, hi = rows["default"]["cycles_median_ci"]
    assert lo <= rows["default"]["cycles_median"] <= hi
    assert f"WAIT_CYCLES={chosen} " in done.stdout and "ciberrato-gym grade" in done.stdout
    assert not agent_processes(str(AGENTS / "waiter.py"))


def test_two_workers_share_one_postgresql_study(tmp_path: Path, postgres_url: str) -> None:  # noqa: F811
    import optuna
    from optuna.trial import TrialState

    from baselines.rl.distributed import OWNER, make_storage

    budget = 10
    # The tables of a fresh database are made once, as by the first machine to start: two processes
    # making them at the same moment collide in PostgreSQL's catalog (optuna's schema creation).
    optuna.create_study(study_name="shared", storage=make_storage(postgres_url), direction="minimize")
    cmds = [tune_command(tmp_path, tmp_path / f"machine-{k}", "--storage", postgres_url, "--study", "shared",
                         "--race-only", "--jobs", "1", budget=budget) for k in range(2)]  # fmt: skip
    procs = [subprocess.Popen(c, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for c in cmds]  # fmt: skip
    try:
        for p in procs:
            _, err = p.communicate(timeout=SUBPROCESS_S)
            assert p.returncode == 0, err
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    study = optuna.load_study(study_name="shared", storage=make_storage(postgres_url))
    trials = study.get_trials(deepcopy=False)
    counted = sum(len(t.intermediate_values) for t in trials if t.state != TrialState.FAIL)
    assert counted == budget  # the two workers spent one budget between them, not one each
    assert len({t.user_attrs.get(OWNER) for t in trials}) == 2  # both took trials
    assert sum(t.system_attrs.get("fixed_params") is not None for t in trials) == 1  # the default enqueued once


def test_an_interrupted_tuning_completes_its_budget_without_repeating(tmp_path: Path) -> None:
    import optuna
    from optuna.trial import TrialState

    from baselines.rl.distributed import make_storage

    out, budget = tmp_path / "run", 12
    cmd = tune_command(tmp_path, out, budget=budget)
    delayed = {**ENV, "AGENT_DELAY_S": "0.5"}  # room for the interruption between two episodes
    episodes = out / "episodes.jsonl"
    code, err, _ = interrupted(
        cmd, ROOT, delayed, lambda: episodes.exists() and len(episodes.read_text().splitlines()) >= 3, SUBPROCESS_S
    )
    assert code == 130
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("tune-agent: interrupted;"), err
    deadline = time.monotonic() + 10
    while agent_processes(str(AGENTS / "waiter.py")) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not agent_processes(str(AGENTS / "waiter.py")), "an agent outlived the interruption"
    storage = make_storage(f"journal://{(out / 'optuna.log').resolve()}")
    kept = (TrialState.COMPLETE, TrialState.PRUNED)
    study = optuna.load_study(study_name="tune-agent", storage=storage)
    before = {t.number: len(t.intermediate_values) for t in study.get_trials(deepcopy=False) if t.state in kept}
    logged_before = len(episodes.read_text().splitlines())
    rerun = run(cmd)
    assert rerun.returncode == 0, rerun.stderr
    best = json.loads((out / "best.json").read_text())
    assert best["episodes_spent"] == budget
    trials = optuna.load_study(study_name="tune-agent", storage=storage).get_trials(deepcopy=False)
    counted = {t.number: len(t.intermediate_values) for t in trials if t.state != TrialState.FAIL}
    assert all(counted[n] == k for n, k in before.items())  # what was done is kept, not run again
    # Every episode logged after the rerun is one the study counts, or one of a trial the interruption failed.
    failed = sum(len(t.intermediate_values) for t in trials if t.state == TrialState.FAIL)
    assert len(episodes.read_text().splitlines()) <= logged_before + (budget - sum(before.values())) + failed + 2
    assert json.loads((out / "result.json").read_text())["chosen"]


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--space", "missing.toml", "--out", "o", "--", "x"], "--space missing.toml: no such file"),
        (["--space", "{space}", "--out", "o", "--budget", "0", "--", "x"], "--budget 0"),
        (["--space", "{bad}", "--out", "o", "--", sys.executable], "high"),
        (["--space", "{space}", "--out", "o", "--maze", "no-such-maze", "--", sys.executable], "no-such-maze"),
        (["--space", "{space}", "--out", "o"], "no agent command"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv: list[str], says: str, tmp_path: Path) -> None:
    (tmp_path / "space.toml").write_text(SPACE, encoding="utf-8")
    (tmp_path / "bad.toml").write_text('[[param]]\nname = "X"\nlow = 1\n', encoding="utf-8")
    argv = [a.format(space=tmp_path / "space.toml", bad=tmp_path / "bad.toml") for a in argv]
    done = subprocess.run([sys.executable, "-m", "ciberrato_gym", "tune-agent", *argv], cwd=tmp_path, env=ENV,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and says in lines[0], done.stderr
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_the_documented_space_file_loads(tmp_path: Path) -> None:
    page = (ROOT / "docs" / "grade.md").read_text(encoding="utf-8")
    block = page.split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "space.toml").write_text(block, encoding="utf-8")
    space = load_space(tmp_path / "space.toml")
    assert [p.name for p in space] == ["KP", "KD", "KPSS", "KDSS", "KPS", "KDS", "KPR", "KDR"]
    assert all(p.low <= p.default <= p.high for p in space if p.default is not None)
