"""When may the next cycle run? The server's clock, a pure object: no socket, no sleep, no clock
of its own (every method is told ``now``).

In real time (spec §2.1) a cycle runs every ``CycleTime`` ms; a late cycle skips the ticks it
missed rather than bursting to catch up. In sync mode, while the run is RUNNING, the next cycle
runs as soon as every robot that must answer has finished answering its last Measures (the rule
is :mod:`.answers`'s: ``/proc`` for a local agent, else a learned quiet period), at most the
answer timeout after the wait began. A robot silent for ``silent_after_s`` (``--sync-silence``),
counted from the last Start at the earliest, is not waited for until it speaks again.

What the clock knows of one robot is its :class:`Hearing`, which the transport updates on each
datagram and the session on each Measures sent.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

from ..physics.robot import RobotState
from .answers import QuietPeriod, Verdict

ANSWERING_STATES = (RobotState.RUNNING, RobotState.RETURNING, RobotState.WAITING)  # must answer each Measures
POLL_FIRST_S, POLL_MAX_S = 0.00002, 0.004  # how often /proc is asked while an answer is owed
NO_DATAGRAM_WAKE_S = 1.0  # nothing heard yet: look again after this long (or on a datagram)


class Watch(Protocol):
    """What the clock asks of a :class:`~.answers.ProcessWatch` (a fake one in tests)."""

    def verdict(self) -> Verdict: ...

    def snapshot(self) -> None: ...

    def close(self) -> None: ...


@dataclass
class Hearing:
    """What has been heard from one client: its datagrams since the last Measures, and when."""

    last_heard: float
    answers: int = 0  # valid datagrams since the last Measures
    answered_last: bool = False  # it answered the Measures before the last one
    gone: bool = False  # /proc saw the agent's process exit
    watch: Watch | None = None  # the /proc rule for a local agent (sync mode)
    quiet: QuietPeriod | None = None  # robots: gaps inside answers are noted here
    last_cycle: int = 0  # the simulator's Time when its last datagram was applied
    silent_since: int | None = None  # the last cycle it was heard in, while it is silent

    def datagram(self, now: float) -> None:
        """A valid datagram arrived at ``now``."""
        if self.answers and self.quiet is not None:
            self.quiet.gap(now - self.last_heard)
        self.answers += 1
        self.last_heard = now

    def measures_sent(self) -> None:
        """A new Measures went out: answers are counted afresh."""
        self.answered_last, self.answers = self.answers > 0, 0


class Clock:
    """The cycle clock of one server: real-time ticks, or sync mode's wait for the answers."""

    def __init__(
        self,
        *,
        sync: bool,
        period_s: float,
        answer_timeout_s: float,
        silent_after_s: float,
        settle_s: float = 0.0,
        now: float = 0.0,
    ) -> None:
        """``settle_s`` > 0: a fixed quiet period after the last datagram (``--sync-settle``)
        replaces the rule of :mod:`.answers`."""
        self.sync, self.period_s, self.answer_timeout_s = sync, period_s, answer_timeout_s
        self.silent_after_s, self.settle_s = silent_after_s, settle_s
        self.quiet = QuietPeriod()  # the clock rule's quiet period, shared by all robots
        self.poll = POLL_FIRST_S
        self.next_tick = now
        self.run_resumed = now  # the last Start: silence is counted from it
        self.timeouts = 0  # sync waits that lasted the whole answer timeout

    # --- real time ------------------------------------------------------------------------------

    def waits_for_answers(self, running: bool) -> bool:
        """Sync mode waits for answers only while the run is RUNNING; otherwise real-time ticks."""
        return self.sync and running

    def tick(self, now: float) -> float:
        """The next real-time tick, one period after the last; late, ``now`` (missed ticks are skipped)."""
        self.next_tick = max(self.next_tick + self.period_s, now)
        return self.next_tick

    def resume(self, now: float) -> None:
        """A sync wait ended at ``now``: real-time ticks count from here."""
        self.next_tick = now

    def started(self, now: float) -> None:
        """A Start at ``now``: a robot's silence is counted from it at the earliest."""
        self.run_resumed = now

    # --- sync mode ------------------------------------------------------------------------------

    def begin_wait(self, now: float) -> float:
        """A sync wait begins: returns its deadline (``now`` + the answer timeout)."""
        self.poll = POLL_FIRST_S
        return now + self.answer_timeout_s

    def until_answered(self, robots: Iterable[tuple[RobotState, Hearing]], now: float, deadline: float) -> float | None:
        """None if the cycle may run: every robot waited for has answered, or ``deadline`` has
        passed (counted in ``timeouts``); else when to look again (or on the next datagram)."""
        wake = self.owed_until(robots, now)
        if wake is None:
            return None
        if now >= deadline:
            self.timeouts += 1
            return None
        return min(wake, deadline)

    def heard(self) -> None:
        """A robot's datagram was read: ask ``/proc`` often again."""
        self.poll = POLL_FIRST_S

    def idle(self) -> None:
        """Nothing was read: ask ``/proc`` less often while the agent thinks."""
        self.poll = min(2.0 * self.poll, POLL_MAX_S)

    def answer_done(self) -> None:
        """The wait is over: old gaps of the quiet period fade."""
        self.quiet.answer_done()

    def owed_until(self, robots: Iterable[tuple[RobotState, Hearing]], now: float) -> float | None:
        """None if no robot owes an answer; else when to look again (or on the next datagram)."""
        wake: float | None = None
        for state, hearing in robots:
            if not self.waited_for(state, hearing):
                continue
            until = self.answer_owed(hearing, now)
            if until is not None:
                wake = until if wake is None else min(wake, until)
        return wake

    @staticmethod
    def waited_for(state: RobotState, hearing: Hearing) -> bool:
        """Sync mode waits for the answers of a robot that must answer (Running, Returning,
        Waiting), and of a Finished one that still answers: its datagrams no longer move it, but
        its LEDs are logged (§10), so they must land in the cycle they answer. A Finished robot
        that sent nothing in answer to the Measures before is not waited for (its agent is done)."""
        if state in ANSWERING_STATES:
            return True
        return state is RobotState.FINISHED and hearing.answered_last

    def answer_owed(self, hearing: Hearing, now: float) -> float | None:
        """None if the robot has answered its last Measures, else when to look again (§2.2)."""
        if hearing.gone:
            return None
        if hearing.watch is not None:  # the /proc rule (never with --sync-settle)
            verdict = hearing.watch.verdict()
            if verdict is Verdict.GONE:
                hearing.watch.close()
                hearing.watch, hearing.gone = None, True  # its process has exited: never waited for again
                return None
            if verdict is Verdict.WAITING or self.is_silent(hearing, now):
                return None  # answered; or alive but not reading (issue 24): not waited for
            return now + self.poll
        if self.is_silent(hearing, now):
            return None  # silent for long: not waited for until it speaks again
        quiet = self.settle_s if self.settle_s > 0 else self.quiet.seconds
        if hearing.answers and now - hearing.last_heard >= quiet:
            return None
        # when the quiet period after the last datagram ends (no datagram yet: on one, or later)
        return hearing.last_heard + quiet if hearing.answers else now + NO_DATAGRAM_WAKE_S

    def is_silent(self, hearing: Hearing, now: float) -> bool:
        """Nothing heard for ``silent_after_s``, counted from the last Start at the earliest (an
        agent waiting for the Start sends nothing, and is not silent then)."""
        return now - max(hearing.last_heard, self.run_resumed) >= self.silent_after_s
