"""A campaign: every run of a plan on ``jobs`` worker processes, each result appended to the JSONL as it ends.

Each worker runs one server at a time (its own loopback address, :func:`.run.prefer_address`)
with the agent as its subprocess. Workers ignore Ctrl-C (the terminal sends it to the whole
foreground group); the campaign's process catches it (and SIGTERM, SIGHUP), terminates the
workers, whose SIGTERM handler kills their agents' process groups, and reports in one line what
was kept. The run in
progress is not recorded, so ``--resume`` runs it again: no run is lost or recorded twice.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import queue
import shutil
import signal
import statistics
import sys
import tempfile
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..formats import FormatError
from . import result as results
from .agent import AgentSpec
from .episode import Episode
from .result import RunResult
from .run import kill_running, prefer_address, run_episode, when_launched
from .summary import finish_time

Job = tuple[AgentSpec, Episode, dict[str, str], str, "str | None"]  # agent, episode, values, root, keep
POLL_S = 0.5  # how often the campaign looks whether its workers are still alive
STOP_S = 5.0  # a worker's time to end after SIGTERM (it kills its agent: SIGTERM, 1 s, SIGKILL)


@dataclass
class Outcome:
    """What a campaign did: the runs recorded (earlier ones too, with ``--resume``) and whether it was cut short."""

    records: list[dict[str, Any]]
    ran: int
    planned: int
    interrupted: str | None = None  # what stopped it: "Ctrl-C", "SIGTERM", "SIGHUP"

    @property
    def exit_status(self) -> int:
        """128 + the signal's number, as a shell reports a process that a signal stopped."""
        name = "SIGINT" if self.interrupted == "Ctrl-C" else self.interrupted
        return 128 + signal.Signals[name].value if name else 0


class _Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, handled as Ctrl-C is: the workers and their agents are stopped first."""


@contextmanager
def _stop_signals() -> Iterator[None]:
    """While the campaign runs, SIGTERM and SIGHUP end it as Ctrl-C does (no worker left behind)."""

    def stop(signum: int, frame: object) -> None:
        raise _Stopped(signal.Signals(signum).name)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _worker(index: int, tasks: Any, done: Any) -> None:
    """A worker process: runs the jobs it is handed until it gets ``None``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the campaign's process handles them for all
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_term)
    prefer_address(index)
    while (job := tasks.get()) is not None:
        done.put(_job(job))


def _on_term(signum: int, frame: object) -> None:
    if when_launched(lambda: _on_term(signum, frame)):
        return  # an agent is being started: stopped once it is recorded, so that it is killed too
    kill_running()
    os._exit(128 + signum)


def _job(job: Job) -> dict[str, Any]:
    agent, episode, values, root, keep = job
    try:
        return run_episode(agent, episode, values, root=root, keep=keep).as_dict()
    except Exception as err:  # a run the grader could not do is a recorded result too
        failed = RunResult(agent.label, episode.maze, episode.lab, episode.seed, episode.pos, episode.challenge,
                           episode.scoring, "", 0, "error", values=values)  # fmt: skip
        failed.output_tail = [*traceback.format_exception_only(err)][-3:]
        return failed.as_dict()


def pending(episodes: Sequence[Episode], out: Path, resume: bool) -> tuple[list[dict[str, Any]], list[Episode]]:
    """(runs already in ``out``, runs still to do). Without ``resume`` an existing non-empty
    ``out`` is refused, so that two campaigns never mix in one file."""
    if not out.exists() or out.stat().st_size == 0:
        return [], list(episodes)
    if not resume:
        raise FormatError(str(out), "exists: add --resume to continue that campaign, or give another --out")
    results.drop_partial_line(out)
    earlier = results.read(out)
    done = results.done_keys(earlier)
    return earlier, [e for e in episodes if e.key not in done]


class _Workers:
    """``jobs`` worker processes, each with its own loopback address, fed from one queue.

    Plain processes rather than a ``multiprocessing.Pool``: a Pool replaces a worker that exits and
    its ``terminate`` can then wait for ever on the replacement; these are started once, stopped by
    ``None`` when the work is done, and on an interruption SIGTERMed (then SIGKILLed) one by one."""

    def __init__(self, jobs: int, work: list[Job]) -> None:
        context = mp.get_context("fork")
        self.tasks, self.done = context.Queue(), context.Queue()
        for job in work:
            self.tasks.put(job)
        for _ in range(jobs):
            self.tasks.put(None)
        self.procs = [context.Process(target=_worker, args=(k, self.tasks, self.done), daemon=True)
                      for k in range(jobs)]  # fmt: skip
        for proc in self.procs:
            proc.start()

    def results(self, count: int) -> Iterator[dict[str, Any]]:
        """The next ``count`` results, as runs end; stops early if every worker died."""
        while count:
            try:
                record = self.done.get(timeout=POLL_S)
            except queue.Empty:
                if not any(p.is_alive() for p in self.procs):
                    return
                continue
            count -= 1
            yield record

    def stop(self, finished: bool) -> None:
        """Join the workers (they got ``None``); when interrupted, terminate them first (SIGTERM:
        each kills its agent's process group), and kill any that does not go."""
        for proc in self.procs:
            if not finished and proc.is_alive():
                proc.terminate()
        for proc in self.procs:
            proc.join(STOP_S)
            if proc.is_alive():
                proc.kill()
                proc.join(STOP_S)
        for q in (self.tasks, self.done):
            q.cancel_join_thread()  # what the workers left unread must not block this process's exit
            q.close()


def run_campaign(
    agent: AgentSpec,
    episodes: Sequence[Episode],
    out: Path,
    jobs: int,
    resume: bool = False,
    values: Mapping[str, str] | None = None,
    keep: Path | None = None,
    progress: bool = True,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> Outcome:
    """Run every episode not yet in ``out``; append each result to ``out`` as it ends."""
    earlier, todo = pending(episodes, out, resume)
    records = list(earlier)
    outcome = Outcome(records, 0, len(todo))
    if not todo:
        return outcome
    root = tempfile.mkdtemp(prefix="ciberrato-grade-")
    work: list[Job] = [(agent, e, dict(values or {}), root, str(keep) if keep else None) for e in todo]
    bar = workers = None
    try:
        workers = _Workers(min(jobs, len(work)), work)
        with _stop_signals(), open(out, "a", encoding="utf-8") as stream:
            bar = _progress(len(todo), progress)  # after the fork: the bar's thread stays in this process
            for record in workers.results(len(work)):
                results.append(stream, record)
                records.append(record)
                outcome.ran += 1
                if on_result is not None:
                    on_result(record)
                _advance(bar, records)
    except KeyboardInterrupt as stop:
        outcome.interrupted = str(stop) if isinstance(stop, _Stopped) else "Ctrl-C"
    finally:
        if workers is not None:
            workers.stop(finished=outcome.interrupted is None and outcome.ran == len(work))
        if bar is not None:
            bar.close()
        shutil.rmtree(root, ignore_errors=True)
    return outcome


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="runs", unit="run", file=sys.stderr, dynamic_ncols=True)


def _advance(bar: Any, records: list[dict[str, Any]]) -> None:
    """One more run on the bar, with the running median of the finish cycles (the table's) and the perfect runs."""
    if bar is None:
        return
    median = statistics.median(finish_time(r) for r in records)  # as the table counts: unfinished = +inf
    perfect = sum(bool(r.get("perfect")) for r in records)
    shown = "-" if math.isinf(median) else f"{median:.0f}"
    bar.set_postfix_str(f"median {shown} cycles, {perfect}/{len(records)} perfect", refresh=False)
    bar.update(1)
