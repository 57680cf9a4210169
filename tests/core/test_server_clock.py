"""The server's clock (``ciberrato_gym.server.clock``) on its own: no socket, no sleep, time given.

Real time is spec §2.1 (one cycle per ``CycleTime`` tick; the simulator does not wait for
agents). Sync mode's rule is docs/server.md's "Sync mode: when has a robot answered?": step as
soon as every robot that must answer has finished answering, or at the answer timeout; the
clock rule's quiet period is 4 x the largest gap inside an answer, at least 5 ms, at most
100 ms; a robot silent for ``--sync-silence`` seconds, counted from the later of its last
datagram and the last Start, is not waited for; ``/proc`` is asked at intervals growing from
20 us to 4 ms.
"""

from __future__ import annotations

import pytest

from ciberrato_gym.physics.robot import RobotState
from ciberrato_gym.server.answers import QuietPeriod, Verdict
from ciberrato_gym.server.clock import Clock, Hearing

CYCLE_S = 0.050  # CycleTime 50 ms, every config's (§2.1)
TIMEOUT_S = 1.0  # --sync-timeout's default (docs/server.md)
SILENCE_S = 2.0  # --sync-silence's default
QUIET_FLOOR_S, QUIET_CAP_S = 0.005, 0.100  # the clock rule's quiet period bounds


def _clock(sync: bool = True, settle_s: float = 0.0, now: float = 0.0) -> Clock:
    return Clock(
        sync=sync,
        period_s=CYCLE_S,
        answer_timeout_s=TIMEOUT_S,
        silent_after_s=SILENCE_S,
        settle_s=settle_s,
        now=now,
    )


def _robot(clock: Clock, heard_at: float | None = None, **fields: object) -> Hearing:
    """A robot's hearing as the session makes it (sharing the clock's quiet period); a Measures
    has just gone out; ``heard_at``: one datagram then."""
    hearing = Hearing(last_heard=0.0, quiet=clock.quiet, **fields)
    hearing.measures_sent()
    if heard_at is not None:
        hearing.datagram(heard_at)
    return hearing


class _Watch:
    """A stand-in for the /proc watch: says what it is told."""

    def __init__(self, verdict: Verdict) -> None:
        self.said, self.closed = verdict, False

    def verdict(self) -> Verdict:
        return self.said

    def snapshot(self) -> None:
        pass

    def close(self) -> None:
        self.closed = True


RUNNING = RobotState.RUNNING


# --- real time (§2.1) -------------------------------------------------------------------------


def test_real_time_ticks_every_cycle_time_and_skips_missed_ticks() -> None:
    clock = _clock(sync=False, now=10.0)
    assert clock.tick(10.0) == pytest.approx(10.05)
    assert clock.tick(10.06) == pytest.approx(10.10)  # the period counts from the last tick, not from now
    assert clock.tick(10.40) == pytest.approx(10.40)  # late: no burst of the missed ticks
    assert clock.tick(10.40) == pytest.approx(10.45)


def test_real_time_mode_never_waits_for_answers() -> None:
    assert not _clock(sync=False).waits_for_answers(running=True)  # §2.1: it does not wait for agents


def test_sync_mode_waits_only_while_running_and_ticks_otherwise() -> None:
    clock = _clock(sync=True)
    assert clock.waits_for_answers(running=True)
    assert not clock.waits_for_answers(running=False)  # stopped or finished: CycleTime ticks
    clock.resume(3.0)  # a sync wait ended at 3 s: the next tick is one period later
    assert clock.tick(3.0) == pytest.approx(3.05)


# --- sync mode: all answered --------------------------------------------------------------------


def test_a_cycle_runs_once_every_robot_has_answered() -> None:
    clock = _clock()
    deadline = clock.begin_wait(0.0)
    assert deadline == pytest.approx(TIMEOUT_S)
    first, second = _robot(clock, heard_at=0.001), _robot(clock)
    robots = [(RUNNING, first), (RUNNING, second)]
    assert clock.until_answered(robots, 0.020, deadline) is not None  # the second has sent nothing
    second.datagram(0.030)
    assert clock.until_answered(robots, 0.0349, deadline) is not None  # its quiet period runs to 35 ms
    assert clock.until_answered(robots, 0.0351, deadline) is None
    assert clock.timeouts == 0


def test_nothing_heard_waits_until_the_answer_timeout_which_is_counted() -> None:
    clock = _clock()
    clock.started(5.0)  # the run started as the Measures went out: the robot is not silent
    deadline = clock.begin_wait(5.0)
    robots = [(RUNNING, _robot(clock))]
    wake = clock.until_answered(robots, 5.5, deadline)
    assert wake is not None and 5.5 < wake <= deadline  # looks again, at the latest at the deadline
    assert clock.until_answered(robots, 5.0 + TIMEOUT_S, deadline) is None
    assert clock.timeouts == 1


def test_the_quiet_period_is_at_least_5_ms_after_the_last_datagram() -> None:
    clock = _clock()
    hearing = _robot(clock, heard_at=1.0)
    assert clock.answer_owed(hearing, 1.0049) == pytest.approx(1.0 + QUIET_FLOOR_S)  # when to look again
    assert clock.answer_owed(hearing, 1.0051) is None


def test_the_quiet_period_is_four_times_the_largest_gap_inside_an_answer_capped_at_100_ms() -> None:
    clock = _clock()
    hearing = _robot(clock, heard_at=1.0)
    hearing.datagram(1.010)  # LED, then motors 10 ms later: one answer with a 10 ms gap
    assert clock.answer_owed(hearing, 1.010 + 0.039) is not None
    assert clock.answer_owed(hearing, 1.010 + 0.041) is None
    hearing.measures_sent()
    hearing.datagram(2.0)
    hearing.datagram(2.060)  # a 60 ms gap: 4 x 60 ms is capped
    assert clock.answer_owed(hearing, 2.060 + QUIET_CAP_S - 0.001) is not None
    assert clock.answer_owed(hearing, 2.060 + QUIET_CAP_S + 0.001) is None


def test_a_gap_between_two_answers_is_not_a_gap_inside_one() -> None:
    quiet = QuietPeriod()
    hearing = Hearing(last_heard=0.0, quiet=quiet)
    hearing.measures_sent()
    hearing.datagram(1.0)
    hearing.measures_sent()  # the next Measures: the next datagram starts a new answer
    hearing.datagram(1.5)
    assert quiet.seconds == pytest.approx(QUIET_FLOOR_S)


def test_sync_settle_replaces_the_rule_by_a_fixed_quiet_period() -> None:
    clock = _clock(settle_s=0.020)
    hearing = _robot(clock, heard_at=1.0)
    assert clock.answer_owed(hearing, 1.019) is not None
    assert clock.answer_owed(hearing, 1.021) is None


# --- who is waited for ------------------------------------------------------------------------


@pytest.mark.parametrize("state", [RobotState.RUNNING, RobotState.RETURNING, RobotState.WAITING])
def test_robots_that_must_answer_are_waited_for(state: RobotState) -> None:
    clock = _clock()
    assert clock.owed_until([(state, _robot(clock))], 0.010) is not None


@pytest.mark.parametrize("state", [RobotState.STOPPED, RobotState.REMOVED])
def test_stopped_and_removed_robots_are_not_waited_for(state: RobotState) -> None:
    clock = _clock()
    assert clock.owed_until([(state, _robot(clock))], 0.010) is None


def test_a_finished_robot_is_waited_for_only_while_it_still_answers() -> None:
    clock = _clock()
    hearing = _robot(clock, heard_at=0.001)  # it answered Measures T
    hearing.measures_sent()  # Measures T+1 goes out
    assert clock.owed_until([(RobotState.FINISHED, hearing)], 0.010) is not None
    hearing.measures_sent()  # it sent nothing for T+1: its agent is done
    assert clock.owed_until([(RobotState.FINISHED, hearing)], 0.010) is None


# --- silence (--sync-silence) -------------------------------------------------------------------


def test_a_silent_robot_is_dropped_after_sync_silence() -> None:
    clock = _clock()
    clock.started(0.0)
    hearing = _robot(clock)  # last heard at 0 s, nothing since
    assert clock.owed_until([(RUNNING, hearing)], SILENCE_S - 0.1) is not None
    assert not clock.is_silent(hearing, SILENCE_S - 0.1)
    assert clock.is_silent(hearing, SILENCE_S + 0.1)
    assert clock.owed_until([(RUNNING, hearing)], SILENCE_S + 0.1) is None
    hearing.datagram(SILENCE_S + 0.2)  # it speaks again: waited for again
    hearing.measures_sent()
    assert clock.owed_until([(RUNNING, hearing)], SILENCE_S + 0.3) is not None


def test_silence_is_counted_from_the_last_start_at_the_earliest() -> None:
    clock = _clock()
    hearing = _robot(clock)  # heard at 0 s, then the run was stopped for long
    clock.started(100.0)
    assert not clock.is_silent(hearing, 100.0 + SILENCE_S - 0.1)
    assert clock.owed_until([(RUNNING, hearing)], 100.0 + SILENCE_S - 0.1) is not None
    assert clock.is_silent(hearing, 100.0 + SILENCE_S + 0.1)


# --- the /proc rule ---------------------------------------------------------------------------


def test_proc_rule_waits_while_the_agent_is_busy_and_steps_once_it_waits() -> None:
    clock = _clock()
    watch = _Watch(Verdict.BUSY)
    hearing = _robot(clock, watch=watch)
    assert clock.answer_owed(hearing, 0.5) == pytest.approx(0.5 + clock.poll)
    watch.said = Verdict.WAITING  # it read its Measures, answered (or not) and waits again
    assert clock.answer_owed(hearing, 0.5) is None


def test_proc_rule_busy_but_silent_for_sync_silence_is_not_waited_for() -> None:
    clock = _clock()
    hearing = _robot(clock, watch=_Watch(Verdict.BUSY))  # alive but no longer reading
    assert clock.answer_owed(hearing, SILENCE_S + 0.1) is None


def test_proc_rule_an_exited_agent_is_never_waited_for_again() -> None:
    clock = _clock()
    watch = _Watch(Verdict.GONE)
    hearing = _robot(clock, watch=watch)
    assert clock.answer_owed(hearing, 0.1) is None
    assert hearing.gone and hearing.watch is None and watch.closed
    assert clock.owed_until([(RUNNING, hearing)], 0.2) is None


def test_proc_polling_grows_from_20_us_to_4_ms_and_restarts_on_a_datagram() -> None:
    clock = _clock()
    clock.begin_wait(0.0)
    assert clock.poll == pytest.approx(20e-6)
    for _ in range(20):
        clock.idle()
    assert clock.poll == pytest.approx(0.004)
    clock.heard()
    assert clock.poll == pytest.approx(20e-6)
