"""Optuna workers sharing one study and one budget through the study's storage, on any number of machines.

A study is evaluated in *steps* (for tuning: one C4 episode each); a trial runs up to ``n_steps``
of them, reporting the running mean after each, and the pruner may stop it early. The budget
counts steps over the whole study: the steps reported by trials that did not fail, plus one in
flight for every running trial. A worker takes a step only under the study's *budget lock* —
a PostgreSQL advisory lock for ``postgresql://`` storages (so workers on different machines
share it), else a file lock next to the sqlite/journal file (one machine, or a file system
with working ``flock``) — so the study ends with exactly ``budget`` steps, none run twice.

A worker that dies leaves its trial RUNNING; the next worker to take the budget lock fails it:

* A worker *claims* the trial it asked for before it lets the lock go: first its heartbeat (RDB)
  then the ``owner`` user attribute (host, pid, process start time). So a running trial without
  an owner, seen under the lock, belongs to a worker that died between ``ask()`` and the claim —
  SIGKILL inside ``ask()`` — and is failed at once.
* With an RDB storage every worker sends heartbeats (``HEARTBEAT_S``) and trials silent for
  ``GRACE_S`` are failed (optuna's ``fail_stale_trials``; optuna's own check skips a trial with no
  heartbeat row, hence the claim). Optuna's journal storage has no heartbeat: there a running
  trial whose owner process (this host, its pid and start time) is gone is failed. A journal
  file serves the workers of one machine, as its ``flock`` budget lock does.

A failed trial's steps do not count, so the survivors (or a rerun) run its share of the budget
and the study completes; finished trials are in the storage already. A failed trial that was
enqueued (the hand set, warm starts) is enqueued again, so it is still evaluated.

Worker processes leave Ctrl-C to the main process: ``spawn_workers`` starts them with SIGINT
ignored, and on Ctrl-C terminates them (SIGTERM), which fails their running trials cleanly.
"""

from __future__ import annotations

import contextlib
import fcntl
import inspect
import multiprocessing
import os
import signal
import socket
import statistics
import sys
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
STOP_WAIT_S = 10.0  # after Ctrl-C, how long a worker may take to fail its trial before it is killed
OWNER = "owner"  # the trial's user attribute naming the worker that claimed it
# Test hook: a worker SIGKILLs itself right after its N-th ``ask()`` returns (a kill inside ask).
KILL_AFTER_ASK_ENV = "BASELINES_RL_KILL_AFTER_ASK"

Step = Callable[[dict[str, Any], int], float]  # (trial params, step index) → the step's value


def make_storage(url: str, heartbeat_s: int = HEARTBEAT_S, grace_s: int = GRACE_S) -> Any:
    """An optuna storage: ``journal:///path/file.log`` or an RDB URL (with heartbeats)."""
    import optuna
    from optuna.storages.journal import JournalFileBackend

    if url.startswith(JOURNAL_PREFIX):
        path = Path(url[len(JOURNAL_PREFIX) :])
        path.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(JournalFileBackend(str(path)))
    # optuna 4.9 renamed failed_trial_callback (optuna >= 3.5 is supported)
    new_name = "heartbeat_stale_trial_callback" in inspect.signature(optuna.storages.RDBStorage).parameters
    callback: dict[str, Any] = {
        "heartbeat_stale_trial_callback" if new_name else "failed_trial_callback": stale_trial_failed
    }
    with _quiet_heartbeat_warnings():  # heartbeats are "experimental" in optuna, but in use since 2.9
        return optuna.storages.RDBStorage(url, heartbeat_interval=heartbeat_s, grace_period=grace_s, **callback)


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


def _start_time(pid: int) -> str:
    """The process's start time in clock ticks since boot (Linux), so a reused pid is not taken for the
    dead worker; "" where /proc is not there."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii")
    except OSError:
        return ""
    return stat.rpartition(")")[2].split()[19]  # field 22; the name in parentheses may hold spaces


def owner() -> str:
    """``host:pid:start`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}:{_start_time(os.getpid())}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def owner_gone(name: str) -> bool:
    """The ``owner`` of a trial is a process of this host that no longer runs (False: alive, or elsewhere)."""
    parts = name.split(":")
    if len(parts) == 2:  # owners recorded before the start time was: host:pid
        parts.append("")
    if len(parts) != 3 or parts[0] != socket.gethostname() or not parts[1].isdigit():
        return False
    pid, start = int(parts[1]), parts[2]
    return not _pid_alive(pid) or bool(start and _start_time(pid) not in ("", start))


def heartbeat_interval(storage: Any) -> int | None:
    """The storage's heartbeat interval, None without heartbeats (journal). A study's storage is
    optuna's cache around the ``RDBStorage``, so ask the storage, not its type."""
    getter = getattr(storage, "get_heartbeat_interval", None)
    return getter() if getter is not None else None


def requeue(study: Any, trial: Any) -> None:
    """Enqueue a failed trial again if it was enqueued (the hand set, a warm start): it must still be evaluated."""
    fixed = trial.system_attrs.get("fixed_params")
    if fixed is not None:
        study.enqueue_trial(fixed, user_attrs={"retry_of": trial.number})


def stale_trial_failed(study: Any, trial: Any) -> None:
    """Optuna's heartbeat-stale callback (and ``fail_stale``'s): say so once, and requeue the trial."""
    print(f"{study.study_name}: trial {trial.number} was left running by a worker that is gone; failed it "
          "(its steps go back to the budget)", file=sys.stderr)  # fmt: skip
    requeue(study, trial)


def _fail(study: Any, trial: Any) -> None:
    import optuna
    from optuna.trial import TrialState

    try:
        study._storage.set_trial_state_values(trial._trial_id, state=TrialState.FAIL)
    except optuna.exceptions.UpdateFinishedTrialError:
        return  # it finished meanwhile
    stale_trial_failed(study, trial)


def fail_stale(study: Any) -> None:
    """Fail running trials whose worker is gone (call it under the budget lock): trials with no owner
    (the worker died before it claimed them), trials whose owner process on this host is gone, and
    with heartbeats (RDB) trials silent for the grace period."""
    import optuna
    from optuna.trial import TrialState

    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        name = t.user_attrs.get(OWNER)
        if name is None or owner_gone(str(name)):
            _fail(study, t)
    if heartbeat_interval(study._storage):
        with _quiet_heartbeat_warnings():
            optuna.storages.fail_stale_trials(study)


@contextmanager
def _quiet_heartbeat_warnings() -> Iterator[None]:
    """Optuna warns that heartbeats are experimental and meant for ``optimize()``; this module runs them
    itself for ask/tell (``claim``, ``_Heartbeat``), so the warnings say nothing to the user."""
    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        warnings.filterwarnings("ignore", "Heartbeat of storage is supposed to be used with Study.optimize")
        yield


def claim(study: Any, trial: Any) -> None:
    """Mark a new trial as this worker's (under the lock): the heartbeat row first, then the owner."""
    if heartbeat_interval(study._storage):
        study._storage.record_heartbeat(trial._trial_id)
    trial.set_user_attr(OWNER, owner())


def _kill_hook(asked: int) -> None:
    """The test hook of ``KILL_AFTER_ASK_ENV``: die like a SIGKILL inside ``ask()``."""
    if os.environ.get(KILL_AFTER_ASK_ENV) == str(asked):
        os.kill(os.getpid(), signal.SIGKILL)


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
        self._stop = threading.Event()
        storage = study._storage
        self._thread = None
        interval = heartbeat_interval(storage)
        if interval:  # the first beat was recorded by ``claim``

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
        self.asked = 0

    def _ask(self) -> Any | None:
        """A new trial if the budget has a step left for it; None to wait (or stop: see ``finished``)."""
        with self.lock.held():
            fail_stale(self.study)
            done, running = spent(self.study)
            if done + running >= self.budget:
                return None
            with _quiet_heartbeat_warnings():
                trial = self.study.ask(self.space)
            self.asked += 1
            _kill_hook(self.asked)
            claim(self.study, trial)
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
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOPS)  # a stop held by run() lands here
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
        except BaseException:  # Ctrl-C, SIGTERM, an error: fail the trial now, not after the grace period
            with contextlib.suppress(Exception):
                self.study.tell(trial, state=TrialState.FAIL)
                requeue(self.study, self.study._storage.get_trial(trial._trial_id))
            raise
        finally:
            heartbeat.stop()

    def run(self) -> int:
        """Work until the study's budget is spent; returns the trials this worker ran."""
        n = 0
        while not self.finished():
            # A stop asked for while a trial is being created waits until the trial is ours to
            # fail (run_trial lets it in), so that no stop leaves a trial RUNNING with no owner.
            signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS)
            trial = self._ask()
            if trial is None:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOPS)
                time.sleep(POLL_S)
                continue
            self.run_trial(trial)
            n += 1
        return n


_TERMINATED: list[int] = []  # the signal that asked this worker to stop, once it has
_STOPS = {signal.SIGTERM, signal.SIGALRM}  # a worker's stop, and its repeat (_unraisable)


@contextmanager
def stops_held() -> Iterator[None]:
    """Hold a worker's stop (SIGTERM, and its SIGALRM repeat) while a trial is created and labelled:
    a stop between optuna's ``ask`` and the trial's labels would leave a RUNNING trial that no rerun
    knows to fail. The held stop lands as the block ends."""
    signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOPS)


def _terminated(signum: int, frame: Any) -> None:
    _TERMINATED.append(signum)
    raise SystemExit(128 + signum)


def _unraisable(hook: Any) -> None:
    """A SIGTERM that lands inside a C callback (pymunk's ffi.gc freeing a body) cannot unwind
    from there: Python would report the SystemExit as "Exception ignored" and go on. Swallow it
    and ask again in 10 ms (SIGALRM, :func:`_stop_again`), when the worker is back in Python code;
    anything else goes to the usual hook. (Re-sending SIGTERM here would raise inside this hook.)"""
    if isinstance(hook.exc_value, SystemExit) and _TERMINATED:
        signal.setitimer(signal.ITIMER_REAL, 0.01)
        return
    sys.__unraisablehook__(hook)


def _stop_again(signum: int, frame: Any) -> None:
    raise SystemExit(128 + _TERMINATED[0])


def _stop_on_sigterm() -> None:
    """A worker's stop: SIGTERM unwinds (failing the running trial), even from inside a C callback."""
    signal.signal(signal.SIGTERM, _terminated)
    signal.signal(signal.SIGALRM, _stop_again)
    sys.unraisablehook = _unraisable


def _child(target: Callable[..., Any], args: tuple[Any, ...]) -> None:
    """A worker process: Ctrl-C is the main process's to report; SIGTERM unwinds (failing the running trial)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _stop_on_sigterm()
    try:
        target(*args)
    except BaseException:
        # The SIGTERM can land inside a storage's own clean-up (the journal file's lock release),
        # which then fails with an error of its own: the stop was asked for, so end as stopped,
        # without a traceback; a rerun fails the trial this worker left (it has no live owner).
        if _TERMINATED:
            sys.exit(128 + _TERMINATED[0])
        raise


def _stop(procs: list[Any]) -> None:
    """Terminate the workers still running, then kill those that do not end within ``STOP_WAIT_S``."""
    for p in procs:
        if p.is_alive():
            p.terminate()
    end = time.monotonic() + STOP_WAIT_S
    for p in procs:
        p.join(max(0.0, end - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join()


def spawn_workers(target: Callable[..., Any], worker_args: list[tuple[Any, ...]]) -> list[int]:
    """Run ``target(*args)`` in one fresh process per entry (spawned: storage connections must not
    be forked), wait for all, and return the non-zero exit codes. On Ctrl-C the workers are
    terminated and ``KeyboardInterrupt`` is raised again, for the caller to report once."""
    context = multiprocessing.get_context("spawn")
    procs = [context.Process(target=_child, args=(target, args)) for args in worker_args]
    # Ignored while they start (children inherit it), so a Ctrl-C before a child sets its own
    # handler cannot reach it; only the main thread may set handlers.
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        for p in procs:
            p.start()
    finally:
        if main:
            signal.signal(signal.SIGINT, previous if previous is not None else signal.SIG_DFL)
    try:
        for p in procs:
            p.join()
    except KeyboardInterrupt:
        if main:  # a second Ctrl-C must not cut the stopping short (and print a traceback)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            _stop(procs)
        finally:
            if main:
                signal.signal(signal.SIGINT, previous if previous is not None else signal.SIG_DFL)
        raise
    return [int(p.exitcode or 0) for p in procs if p.exitcode != 0]
