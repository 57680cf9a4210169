"""The official simulator's logs of the sample agents (reference-logs/README.md), replayed through
the core: every cycle's pose, robot state and live score must equal the log (spec §2.2, §8, §10)."""

from __future__ import annotations

import re

import pytest
from conftest import LABS_DIR, SHARED_DIR, file_id, shared_files

from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.logread import read_log
from ciberrato_gym.replay import LOG_FIELDS, compare_log, replay_log

LOGS = shared_files("reference-logs/*.log")
_NAME = re.compile(r"(?P<agent>\w+)-(?P<challenge>c\d)-(?P<year>\d{4})-m(?P<mode>\d)")


def _replay(path):
    """Lab and grid from the file name (README table), params nonoise_600.xml."""
    m = _NAME.match(path.stem)
    folder = LABS_DIR / f"rmi-{m['year']}"
    challenge = m["challenge"].upper()
    lab = parse_lab(folder / f"{challenge}-lab.xml")
    grid = parse_grid(folder / f"{challenge}-grid.xml")
    params = parse_params(SHARED_DIR / "reference-logs" / "nonoise_600.xml")
    log = read_log(path)
    return log, replay_log(log, lab, grid, params, int(m["mode"]))


def test_the_nine_reference_logs_are_present():
    assert [p.name for p in LOGS] == [
        "pc-c2-2122-m0.log", "pc-c2-2122-m2.log", "pc-c2-2324-m5.log", "pc-c3-2425-m3.log", "pc-c4-2122-m0.log",
        "pc-c4-2425-m0.log", "rs-c2-2122-m0.log", "rs-c2-2122-m2.log", "rs-c2-2425-m0.log",
    ]  # fmt: skip


@pytest.mark.parametrize("path", LOGS, ids=file_id)
def test_log_replays_with_zero_differences_at_every_cycle(path):
    log, ours = _replay(path)
    assert [t for t, _ in log.entries] == list(range(601))  # Time 0 .. SimTime
    cmp = compare_log(log, ours)
    assert cmp.compared == 601
    assert set(cmp.mismatches) == set(LOG_FIELDS)  # every field was really compared
    assert cmp.total == 0, cmp.first


def _column(log, name):
    return [getattr(robots[0], name) for _, robots in log.entries]


def test_mode_3_visiting_the_start_target_is_minus_100_unsigned():
    """README: in scoring 3, VisitingLed in the start target gives 4294967196 and mask "100"."""
    path = SHARED_DIR / "reference-logs" / "pc-c3-2425-m3.log"
    log, ours = _replay(path)
    assert ours[-1][1]["score"] == 2**32 - 100 == _column(log, "score")[-1]
    assert ours[-1][1]["visited_mask"] == "100"
    assert {rec[1]["arrival_time"] for rec in ours} == {0}  # a target visited at once freezes it at 0


def test_mode_0_states_follow_the_leds():
    """§8.6 / §2.4: with targets left to visit, ReturningLed finishes the robot; with every target
    visited and the robot in one, it starts Returning, and at SimTime +15 for not finishing."""
    many = SHARED_DIR / "reference-logs" / "pc-c4-2122-m0.log"  # four targets, one visited
    _, ours = _replay(many)
    assert [rec[1]["state"] for rec in ours[:4]] == ["Running", "Running", "Running", "Finished"]
    assert ours[1][1]["score"] == 100 + 100 * 4  # the starting penalty, −100 visited, +100 while visiting
    one = SHARED_DIR / "reference-logs" / "rs-c2-2425-m0.log"  # one target, visited at the start
    _, ours = _replay(one)
    assert ours[3][1]["state"] == "Returning"
    assert ours[-1][1]["score"] - ours[-2][1]["score"] == 15


def test_the_return_term_of_the_readme_worked_numbers():
    """README: ReturningLed in the start target at cycle 2 gives 99 at cycle 3 (the distance rounded
    to a float over the same distance as a double) and 100 at cycle 4 in mode 0; −101 then −200 in
    mode 2 (§8.6.1)."""
    _, m0 = _replay(SHARED_DIR / "reference-logs" / "pc-c2-2122-m0.log")
    assert [m0[t][1]["score"] for t in (3, 4)] == [99, 100]
    assert m0[3][1]["state"] == "Returning"
    _, m2 = _replay(SHARED_DIR / "reference-logs" / "pc-c2-2122-m2.log")
    assert [m2[t][1]["score"] for t in (3, 4)] == [2**32 - 101, 2**32 - 200]


def test_a_robot_returning_around_the_walls_scores_at_every_cycle():
    """pc-c2-2122-m0 wanders home for 598 cycles, mostly out of sight of its start: its live score
    is the §8.6.1 return term at every cycle, and the replay gives it at every cycle."""
    log, ours = _replay(SHARED_DIR / "reference-logs" / "pc-c2-2122-m0.log")
    logged = _column(log, "score")
    assert len(set(logged[3:])) > 100  # the term really varies along the wander
    assert [rec[1]["score"] for rec in ours] == logged
