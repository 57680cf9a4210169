"""Optuna workers sharing one study on a real PostgreSQL server (started in a temp folder by the test).

Three worker processes run a cheap objective (a short sleep, no C4 episodes) through
``baselines.rl.distributed``; one is killed with SIGKILL in the middle of an evaluation. The study
must end with exactly the budget's complete evaluations, no trial evaluated twice, every
evaluation that finished before the kill kept, and the killed worker's trial failed (stale
heartbeat) and its share of the budget run by the survivors.
"""

from __future__ import annotations

import glob
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUDGET, WORKERS = 24, 3

WORKER = """
import os, sys, time
import optuna
from optuna.distributions import FloatDistribution
from baselines.rl.distributed import BudgetLock, Worker, make_storage

url, study_name, budget, log = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
optuna.logging.set_verbosity(optuna.logging.WARNING)
storage = make_storage(url, heartbeat_s=1, grace_s=3)
sampler = optuna.samplers.RandomSampler(seed=os.getpid())
study = optuna.load_study(study_name=study_name, storage=storage, sampler=sampler)

def step(params, k):
    number = int(params["number"])
    with open(log, "a") as f:
        f.write(f"start {number} {os.getpid()}\\n")
    time.sleep(0.5)
    with open(log, "a") as f:
        f.write(f"done {number} {os.getpid()}\\n")
    return params["x"] ** 2

class Numbered(Worker):
    # the step only sees params: tag each trial's params with its number to log it
    def run_trial(self, trial):
        trial.suggest_float("number", trial.number, trial.number)
        super().run_trial(trial)

Numbered(study, BudgetLock(url, study_name), budget, 1, step, {"x": FloatDistribution(-1, 1)}).run()
"""


def _pg_bin(name: str) -> str:
    found = shutil.which(name) or next(iter(sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))), None)
    assert found, f"PostgreSQL's {name} is needed (Debian: apt-get install postgresql)"
    return found


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _as_server_user(cmd: list[str]) -> list[str]:
    """initdb and postgres refuse to run as root: run them as ``nobody`` then."""
    return ["runuser", "-u", "nobody", "--", *cmd] if os.geteuid() == 0 else cmd


@pytest.fixture(scope="module")
def postgres_url() -> Iterator[str]:
    folder = Path(tempfile.mkdtemp(prefix="ciberrato-pg-"))
    if os.geteuid() == 0:
        shutil.chown(folder, "nobody")
    data, port = folder / "data", _free_port()
    run = {"check": True, "capture_output": True, "timeout": 120}
    subprocess.run(_as_server_user([_pg_bin("initdb"), "-D", str(data), "-U", "postgres", "--auth=trust",
                                    "--no-sync"]), **run)  # fmt: skip
    options = f"-p {port} -k {folder} -c listen_addresses=127.0.0.1 -c fsync=off"
    pg_ctl = [_pg_bin("pg_ctl"), "-D", str(data), "-l", str(folder / "server.log")]
    subprocess.run(_as_server_user([*pg_ctl, "-o", options, "-w", "start"]), **run)
    try:
        subprocess.run([_pg_bin("createdb"), "-h", "127.0.0.1", "-p", str(port), "-U", "postgres", "optuna"], **run)
        yield f"postgresql+psycopg2://postgres@127.0.0.1:{port}/optuna"
    finally:
        subprocess.run(_as_server_user([*pg_ctl, "-m", "immediate", "stop"]), capture_output=True, timeout=60)
        shutil.rmtree(folder, ignore_errors=True)


def _log_lines(log: Path) -> list[tuple[str, int, int]]:
    if not log.exists():
        return []
    return [(w, int(n), int(p)) for w, n, p in (line.split() for line in log.read_text().splitlines())]


def _mid_evaluation(calls: list[tuple[str, int, int]], pid: int) -> bool:
    """A few evaluations are done and the worker ``pid`` has started one it has not finished."""
    own = [w for w, _, p in calls if p == pid]
    return sum(w == "done" for w, _, _ in calls) >= 3 and bool(own) and own[-1] == "start"


def _wait_for(predicate, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.05)


def test_three_workers_share_the_budget_and_survive_a_killed_worker(postgres_url: str, tmp_path: Path) -> None:
    import optuna
    from optuna.trial import TrialState

    from baselines.rl.distributed import make_storage

    optuna.create_study(study_name="engine", storage=make_storage(postgres_url), direction="minimize")
    script, log = tmp_path / "worker.py", tmp_path / "calls.log"
    script.write_text(WORKER)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, str(script), postgres_url, "engine", str(BUDGET), str(log)]
    procs = [subprocess.Popen(cmd, cwd=ROOT, env=env) for _ in range(WORKERS)]
    try:
        victim = procs[0]
        # Kill the first worker in the middle of an evaluation, after a few have finished.
        _wait_for(lambda: _mid_evaluation(_log_lines(log), victim.pid))
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=30)
        before = {n for w, n, p in _log_lines(log) if w == "done"}
        for p in procs[1:]:
            assert p.wait(timeout=240) == 0
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    study = optuna.load_study(study_name="engine", storage=make_storage(postgres_url))
    trials = study.get_trials(deepcopy=False)
    complete = {t.number for t in trials if t.state == TrialState.COMPLETE}
    calls = _log_lines(log)
    started = [n for w, n, _ in calls if w == "start"]
    finished = [n for w, n, _ in calls if w == "done"]
    assert len(complete) == BUDGET
    assert len(started) == len(set(started)), "a trial was evaluated twice"
    assert before <= complete, "an evaluation finished before the kill was lost"
    assert set(finished) == complete
    killed = [n for w, n, p in calls if w == "start" and p == victim.pid and n not in finished]
    assert len(killed) == 1
    assert study._storage.get_trial(study._storage.get_trial_id_from_study_id_trial_number(
        study._study_id, killed[0])).state == TrialState.FAIL  # fmt: skip
    assert not [t for t in trials if t.state == TrialState.RUNNING]
