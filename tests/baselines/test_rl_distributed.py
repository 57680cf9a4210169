"""Optuna workers sharing one study on a real PostgreSQL server (started in a temp folder by the test).

Three worker processes run a cheap objective (a short sleep, no C4 episodes) through
``baselines.rl.distributed``; one is killed with SIGKILL in the middle of an evaluation. The study
must end with exactly the budget's complete evaluations, no trial evaluated twice, every
evaluation that finished before the kill kept, and the killed worker's trial failed (stale
heartbeat) and its share of the budget run by the survivors.

Workers killed inside ``ask()`` (the ``KILL_AFTER_ASK_ENV`` hook: SIGKILL right after ask returns,
before the trial has a heartbeat or an owner) leave trials RUNNING that nothing would ever fail
(issue 24): on PostgreSQL and on a journal file, a rerun must fail them and complete the budget,
and an enqueued trial killed so must still be evaluated.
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

ROOT = Path(__file__).resolve().parents[2]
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


ASK_WORKER = """
import sys
import optuna
from optuna.distributions import FloatDistribution
from baselines.rl.distributed import BudgetLock, Worker, make_storage

url, study_name, budget = sys.argv[1], sys.argv[2], int(sys.argv[3])
optuna.logging.set_verbosity(optuna.logging.WARNING)
study = optuna.load_study(study_name=study_name, storage=make_storage(url, heartbeat_s=1, grace_s=3),
                          sampler=optuna.samplers.RandomSampler(seed=int(sys.argv[4])))
Worker(study, BudgetLock(url, study_name), budget, 1, lambda p, k: p["x"] ** 2, {"x": FloatDistribution(-1, 1)}).run()
"""
ASK_BUDGET, ENQUEUED = 6, {"x": 0.25}


@pytest.fixture(params=["postgresql", "journal"])
def any_storage(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "postgresql":
        return request.getfixturevalue("postgres_url")
    return f"journal://{tmp_path / 'study.log'}"


def _ask_worker(script: Path, url: str, study: str, seed: int, kill_after: int | None) -> tuple[int, str]:
    from baselines.rl.distributed import KILL_AFTER_ASK_ENV

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop(KILL_AFTER_ASK_ENV, None)
    if kill_after is not None:
        env[KILL_AFTER_ASK_ENV] = str(kill_after)
    cmd = [sys.executable, str(script), url, study, str(ASK_BUDGET), str(seed)]
    done = subprocess.run(cmd, cwd=ROOT, env=env, timeout=120, capture_output=True, text=True)
    return done.returncode, done.stderr


def test_a_rerun_completes_the_budget_after_workers_died_inside_ask(any_storage: str, tmp_path: Path) -> None:
    import optuna
    from optuna.trial import TrialState

    from baselines.rl.distributed import OWNER, make_storage, spent

    name = f"ask-kill-{tmp_path.name}"
    study = optuna.create_study(study_name=name, storage=make_storage(any_storage), direction="minimize")
    study.enqueue_trial(ENQUEUED)
    script = tmp_path / "worker.py"
    script.write_text(ASK_WORKER)
    # One worker dies in its first ask (the enqueued trial); the next one fails that trial, runs two
    # steps (the enqueued trial again first) and dies in its third ask.
    orphans, said = [], ""
    for seed in (1, 2):
        code, err = _ask_worker(script, any_storage, name, seed, kill_after=2 * seed - 1)
        assert code == -signal.SIGKILL
        said += err
        running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
        assert len(running) == 1 and OWNER not in running[0].user_attrs
        orphans += running
    # The rerun: two workers at once, which must neither sleep forever nor overshoot.
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, str(script), any_storage, name, str(ASK_BUDGET)]
    procs = [subprocess.Popen([*cmd, str(s)], cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True) for s in (3, 4)]
    try:
        outputs = [p.communicate(timeout=120)[1] for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert [p.returncode for p in procs] == [0, 0], outputs
    study = optuna.load_study(study_name=name, storage=make_storage(any_storage))
    trials = study.get_trials(deepcopy=False)
    assert spent(study) == (ASK_BUDGET, 0)
    assert sum(t.state == TrialState.COMPLETE for t in trials) == ASK_BUDGET
    assert {t.number for t in trials if t.state == TrialState.FAIL} == {t.number for t in orphans}
    retried = [t for t in trials if t.state == TrialState.COMPLETE and t.params == ENQUEUED]
    assert len(retried) == 1 and retried[0].user_attrs["retry_of"] == orphans[0].number
    said += "".join(outputs)
    assert all(said.count(f"trial {t.number} was left running") == 1 for t in orphans), said
    assert "Warning" not in said and "Traceback" not in said, said


def test_a_trial_owner_is_gone_when_its_process_is_or_its_pid_was_reused() -> None:
    from baselines.rl.distributed import owner, owner_gone

    me = owner()
    host, pid, start = me.split(":")
    assert not owner_gone(me)
    assert owner_gone(f"{host}:{pid}:{int(start) + 1}")  # the same pid, another process
    child = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                           text=True, timeout=30)  # fmt: skip
    assert owner_gone(f"{host}:{child.stdout.strip()}")
    assert not owner_gone(f"another-{host}:{pid}:{start}")  # elsewhere: only heartbeats can tell


@pytest.mark.filterwarnings("ignore:Heartbeat of storage is supposed to be used with Study.optimize")
def test_a_trial_of_another_machine_is_failed_when_its_heartbeat_stops(postgres_url: str) -> None:
    import optuna
    from optuna.distributions import FloatDistribution
    from optuna.trial import TrialState

    from baselines.rl.distributed import OWNER, claim, fail_stale, make_storage

    study = optuna.create_study(study_name="silent", storage=make_storage(postgres_url, heartbeat_s=1, grace_s=1))
    trial = study.ask({"x": FloatDistribution(-1, 1)})
    claim(study, trial)
    trial.set_user_attr(OWNER, "a-machine-elsewhere:1:1")  # no pid to look at: only the heartbeat tells
    fail_stale(study)
    assert study.get_trials(deepcopy=False)[0].state == TrialState.RUNNING
    time.sleep(2.5)  # past the grace period, with no heartbeat since the claim
    fail_stale(study)
    assert study.get_trials(deepcopy=False)[0].state == TrialState.FAIL


def test_a_stop_that_lands_inside_a_c_callback_still_ends_the_worker_silently() -> None:
    # A SIGTERM raised inside pymunk's ffi.gc callback reaches Python as an unraisable SystemExit;
    # the worker must still end with 128 + SIGTERM and print nothing (the Ctrl-C line stays alone).
    code = (
        "import sys, time, types\n"
        "from baselines.rl import distributed as d\n"
        "d._stop_on_sigterm()\n"
        "d._TERMINATED.append(15)\n"
        "sys.unraisablehook(types.SimpleNamespace(exc_value=SystemExit(143), exc_type=SystemExit,\n"
        "    exc_traceback=None, err_msg=None, object=None))\n"
        "time.sleep(10)\n"
        "sys.exit(0)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 128 + 15 and done.stderr == "", done.stderr


def test_a_stop_sent_while_a_trial_is_labelled_lands_after_the_labels() -> None:
    """optuna_tpe's ``_ask`` holds stops (``stops_held``): a SIGTERM sent between ``ask`` and the trial's
    labels lands once they are set, so a rerun can tell the stopped run's RUNNING trial by its label."""
    code = """
import os, signal, sys
from baselines.rl.distributed import stops_held
def stop(signum, frame):
    print("stopped", flush=True)
    raise SystemExit(143)
signal.signal(signal.SIGTERM, stop)
with stops_held():
    os.kill(os.getpid(), signal.SIGTERM)
    print("labelled", flush=True)
print("not reached", flush=True)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.stdout.split() == ["labelled", "stopped"] and done.returncode == 143
