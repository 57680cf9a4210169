"""Optuna workers sharing one study and one budget through the study's storage, on any number of machines.

A study is evaluated in *steps* (for tuning: one C4 episode each); a trial runs up to ``n_steps``
of them, reporting the running mean after each, and the pruner may stop it early. The budget
counts steps over the whole study: the steps reported by trials that did not fail, plus one in
flight for every running trial. A worker takes a step only under the study's *budget lock* —
a PostgreSQL advisory lock for ``postgresql://`` storages (so workers on different machines
share it), else a file lock next to the sqlite/journal file (one machine, or a file system
with working ``flock``) — so the study ends with exactly ``budget`` steps, none run twice.

A worker that dies leaves its trial RUNNING. With an RDB storage every worker sends heartbeats
(``HEARTBEAT_S``) and trials silent for ``GRACE_S`` are failed by the next worker that looks
(optuna's ``fail_stale_trials``); with a journal file, a running trial whose owner process (this
host, its pid) is gone is failed. A failed trial's steps do not count, so the survivors run its
share of the budget and the study still completes; finished trials are in the storage already.
"""

from __future__ import annotations

import fcntl
import multiprocessing
import os
import socket
import statistics
import threading
import time
import warnings
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

JOURNAL_PREFIX = "journal://"
HEARTBEAT_S, GRACE_S = 5, 20
POLL_S = 0.2  # how often a worker that must wait for running trials looks again

Step = Callable[[dict[str, Any], int], float]  # (trial params, step index) → the step's value


def make_storage(url: str, heartbeat_s: int = HEARTBEAT_S, grace_s: int = GRACE_S) -> Any:
    """An optuna storage: ``journal:///path/file.log`` or an RDB URL (with heartbeats)."""
    import optuna
    from optuna.storages.journal import JournalFileBackend

    if url.startswith(JOURNAL_PREFIX):
        path = Path(url[len(JOURNAL_PREFIX) :])
        path.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(JournalFileBackend(str(path)))
    with warnings.catch_warnings():  # heartbeats are "experimental" in optuna, but in use since 2.9
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.storages.RDBStorage(url, heartbeat_interval=heartbeat_s, grace_period=grace_s)


def _lock_path(url: str) -> Path:
    if url.startswith(JOURNAL_PREFIX):
        return Path(url[len(JOURNAL_PREFIX) :] + ".budget.lock")
    if url.startswith("sqlite:///"):
        return Path(url[len("sqlite:///") :] + ".budget.lock")
    raise ValueError(
        f"{url.split('@')[-1]}: no budget lock for this storage (use postgresql://, sqlite:/// or journal://)"
    )


class BudgetLock:
    """Mutual exclusion for count-then-take between all workers of a study."""

    def __init__(self, url: str, study_name: str) -> None:
        self.url, self.key = url, zlib.crc32(study_name.encode())  # advisory lock keys are integers
        self._engine = None
        if url.startswith("postgresql"):
            import sqlalchemy

            self._engine = sqlalchemy.create_engine(url, poolclass=sqlalchemy.pool.NullPool)
        else:
            _lock_path(url).parent.mkdir(parents=True, exist_ok=True)

    @contextmanager
    def held(self) -> Iterator[None]:
        if self._engine is not None:
            from sqlalchemy import text

            with self._engine.connect() as conn:
                conn.execute(text("SELECT pg_advisory_lock(:k)"), {"k": self.key})
                try:
                    yield
                finally:
                    conn.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": self.key})
            return
        with _lock_path(self.url).open("a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)


def owner() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def fail_stale(study: Any) -> None:
    """Fail running trials whose worker is gone (heartbeats for RDB, the owner's pid for a journal)."""
    import optuna
    from optuna.trial import TrialState

    storage = study._storage
    if isinstance(storage, optuna.storages.RDBStorage):
        optuna.storages.fail_stale_trials(study)
        return
    host = socket.gethostname()
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        name, _, pid = str(t.user_attrs.get("owner", "")).rpartition(":")
        if name == host and pid.isdigit() and not _pid_alive(int(pid)):
            study.tell(t.number, state=TrialState.FAIL)


def spent(study: Any) -> tuple[int, int]:
    """(steps reported by trials that did not fail, running trials): the budget used and in flight."""
    from optuna.trial import TrialState

    done = running = 0
    for t in study.get_trials(deepcopy=False):
        if t.state == TrialState.FAIL:
            continue
        done += len(t.intermediate_values)
        running += t.state == TrialState.RUNNING
    return done, running


class _Heartbeat:
    """Records the trial's heartbeat every interval in a thread (ask/tell does not do it itself)."""

    def __init__(self, study: Any, trial: Any) -> None:
        import optuna

        self._stop = threading.Event()
        storage = study._storage
        self._thread = None
        if isinstance(storage, optuna.storages.RDBStorage) and storage.get_heartbeat_interval():
            interval = storage.get_heartbeat_interval()
            storage.record_heartbeat(trial._trial_id)

            def beat() -> None:
                while not self._stop.wait(interval):
                    storage.record_heartbeat(trial._trial_id)

            self._thread = threading.Thread(target=beat, daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


class Worker:
    """One process's loop over a shared study: take budget, ask, run steps, report, tell."""

    def __init__(self, study: Any, lock: BudgetLock, budget: int, n_steps: int, step: Step, space: Any) -> None:
        self.study, self.lock, self.budget = study, lock, budget
        self.n_steps, self.step, self.space = n_steps, step, space

    def _ask(self) -> Any | None:
        """A new trial if the budget has a step left for it; None to wait (or stop: see ``finished``)."""
        with self.lock.held():
            fail_stale(self.study)
            done, running = spent(self.study)
            if done + running >= self.budget:
                return None
            trial = self.study.ask(self.space)
            trial.set_user_attr("owner", owner())
            return trial

    def _may_step(self) -> bool:
        """A trial's next step fits in the budget (its own in-flight step is already counted)."""
        with self.lock.held():
            fail_stale(self.study)
            done, running = spent(self.study)
            return done + running <= self.budget

    def finished(self) -> bool:
        return spent(self.study)[0] >= self.budget

    def run_trial(self, trial: Any) -> None:
        from optuna.trial import TrialState

        heartbeat, values = _Heartbeat(self.study, trial), []
        try:
            for k in range(self.n_steps):
                if k > 0 and not self._may_step():
                    trial.set_user_attr("cut_by_budget", True)
                    self.study.tell(trial, state=TrialState.PRUNED)
                    return
                values.append(self.step(trial.params, k))
                trial.report(statistics.fmean(values), k + 1)
                if k + 1 < self.n_steps and trial.should_prune():
                    self.study.tell(trial, state=TrialState.PRUNED)
                    return
            self.study.tell(trial, statistics.fmean(values))
        finally:
            heartbeat.stop()

    def run(self) -> int:
        """Work until the study's budget is spent; returns the trials this worker ran."""
        n = 0
        while not self.finished():
            trial = self._ask()
            if trial is None:
                time.sleep(POLL_S)
                continue
            self.run_trial(trial)
            n += 1
        return n


def spawn_workers(target: Callable[..., Any], worker_args: list[tuple[Any, ...]]) -> list[int]:
    """Run ``target(*args)`` in one fresh process per entry (spawned: storage connections must not
    be forked), wait for all, and return the non-zero exit codes."""
    context = multiprocessing.get_context("spawn")
    procs = [context.Process(target=target, args=args) for args in worker_args]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
    return [int(p.exitcode or 0) for p in procs if p.exitcode != 0]
