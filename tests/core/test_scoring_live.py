"""The live scores and robot states of every scoring mode (spec §8, §8.5, §8.6), from
:func:`ciberrato_gym.scoring.live.make_scorer`. Expected values come from the spec's text and
tables; the replays of the reference logs and traces are in test_reference_logs.py and
test_replay.py."""

from __future__ import annotations

import pytest
from conftest import LABS_DIR, lab_xml, quiet, rect, wall_xml

from ciberrato_gym.formats import FormatError, Grid, Position, parse_grid, parse_lab
from ciberrato_gym.physics import Action, Simulator
from ciberrato_gym.physics.robot import RobotState, ScoreInfo, signed_score, unsigned_score
from ciberrato_gym.physics.world import World
from ciberrato_gym.scoring.line_control import NoLoopError, loop_2022, loop_2023
from ciberrato_gym.scoring.live import make_scorer

# §8.5.5: lab, grid, mode-4 cells, mode-7 points (None: no loop)
LOOPS = [
    ("rmi-2223", "C1-lab.xml", "C1-grid.xml", 116, 232),
    ("rmi-2223", "C2-lab.xml", "C2-grid.xml", 32, 64),
    ("rmi-2223", "C3-lab.xml", "C3-grid.xml", 32, 64),
    ("rmi-2223", "C4-lab.xml", "C4-grid.xml", 32, 64),
    ("rmi-2223", "C2a-lab.xml", "C2a-grid.xml", None, None),
    ("rmi-2223", "C4XL-lab.xml", "C4XL-grid.xml", 12, 24),
    ("rmi-2324", "C1-lab.xml", "C1-grid.xml", None, 228),
    ("rmi-2324", "C1a-lab.xml", "C1-grid.xml", None, 220),
    ("rmi-2324", "C2-lab.xml", "C2-grid.xml", None, 32),
    ("rmi-2324", "C3-lab.xml", "C3-grid.xml", None, 32),
    ("rmi-2324", "C4-lab.xml", "C4-grid.xml", None, 32),
    ("rmi-2324", "C2-lab-min.xml", "C2-grid.xml", 12, 24),
    ("rmi-2324", "C3-lab-min.xml", "C3-grid.xml", 12, 24),
]


def _lab_grid(year: str, lab: str, grid: str):
    return parse_lab(LABS_DIR / year / lab), parse_grid(LABS_DIR / year / grid)


@pytest.mark.parametrize(("year", "lab", "grid", "cells", "points"), LOOPS, ids=lambda v: str(v))
def test_line_loop_sizes_match_the_spec_table(year, lab, grid, cells, points):
    lab_, grid_ = _lab_grid(year, lab, grid)
    world = World(lab_)
    start = (grid_.positions[0].x, grid_.positions[0].y)
    for walk, expected in ((loop_2022, cells), (loop_2023, points)):
        if expected is None:
            with pytest.raises(NoLoopError, match="Lab has no Loop! Does not fit for this challenge!"):
                walk(world, start)
        else:
            loop = walk(world, start)
            assert len(loop) == expected
            assert len(set(loop)) == expected  # the start is not repeated at the end


NO_LOOP_CASES = [(4, "rmi-2324", "C1"), (4, "rmi-2223", "C2a"), (7, "rmi-2223", "C2a")]  # [V] in §8.5.2


@pytest.mark.parametrize(("mode", "year", "lab"), NO_LOOP_CASES)
def test_a_lab_without_loop_is_a_clear_error_at_construction(mode, year, lab):
    """§8.5.2: where the official simulator hangs, the factory fails with the simulator's message."""
    lab_, grid_ = _lab_grid(year, f"{lab}-lab.xml", f"{lab}-grid.xml")
    with pytest.raises(FormatError, match="Lab has no Loop!") as err:
        make_scorer(mode, lab_, quiet(), grid=grid_)
    assert lab_.name in str(err.value)


def _rectangle_loop_lab():
    """A 140×120 arena with one rectangular line loop of 2·(130 + 110) = 480 units."""
    strips = [rect(5, 4.9, 135, 5.1), rect(134.9, 5, 135.1, 115), rect(5, 114.9, 135, 115.1), rect(4.9, 5, 5.1, 115)]
    return parse_lab(lab_xml("".join(wall_xml(s, height=0) for s in strips), width=140, height=120))


def test_mode_7_refuses_a_loop_of_more_than_500_points_and_mode_4_has_no_limit():
    """§8.5.4: past 500 points the simulator exits (no message); §8.5.3: mode 4 has no limit."""
    world = World(_rectangle_loop_lab())
    assert len(loop_2022(world, (20.0, 5.0))) == 480
    with pytest.raises(NoLoopError, match="500"):
        loop_2023(world, (20.0, 5.0))


def test_the_score_is_unsigned_32_bit_printed_signed_in_measures():
    """§8.1: −40 is logged 4294967256; Measures print %d."""
    assert unsigned_score(-40) == 4294967256
    assert ScoreInfo(score=-100).unsigned == 4294967196
    assert signed_score(4294967196) == -100
    assert signed_score(2**32 + 7) == 7


def test_every_mode_has_a_scorer_and_others_are_refused():
    lab = parse_lab(lab_xml(wall_xml(rect(1, 4.9, 19, 5.1), height=0)))
    for mode in range(8):
        assert make_scorer(mode, lab, quiet()) is not None
    with pytest.raises(ValueError, match="--scoring 8"):
        make_scorer(8, lab, quiet())


def _sim(body: str, mode: int, start: tuple[float, float], params=None):
    lab = parse_lab(lab_xml(body))
    params = params or quiet()
    grid = Grid(positions=(Position(start[0], start[1], 0.0),))
    sim = Simulator(lab, grid, params, seed=0, scorer=make_scorer(mode, lab, params))
    robot = sim.add_robot("r", 1)
    sim.start()
    return sim, robot


def _steps(sim, n: int, action: Action | None = None) -> None:
    for _ in range(n):
        if action is not None:
            sim.queue_action(1, action)
        sim.step()


@pytest.mark.parametrize("mode", [5, 6])
def test_modes_5_and_6_count_10_per_cycle_away_from_every_line(mode):
    """§8.5.7: +10 per Running cycle farther than 0.5 from every wall edge (lines, border)."""
    line = wall_xml(rect(1, 7.9, 19, 8.1), height=0)  # a line along y = 8
    sim, robot = _sim(line, mode, (5.0, 4.0))  # 3.9 from the line, 4 from the border
    _steps(sim, 3)
    assert robot.score.score == 30
    sim, robot = _sim(line, mode, (5.0, 8.5))  # 0.4 from the line's edge at y = 8.1
    _steps(sim, 3)
    assert robot.score.score == 0
    assert robot.state is RobotState.RUNNING


def test_modes_2_to_7_finish_on_endled_and_ignore_the_other_leds():
    """§8.5.2: Running → Finished on EndLed, no Returning or Waiting (mode 1: test_scoring_control)."""
    target = '<Target X="5" Y="4" Radius="1"/>'
    for mode in range(2, 8):
        body = target + wall_xml(rect(4, 3.9, 19, 4.1), height=0) + wall_xml(rect(18.9, 4, 19.1, 9), height=0)
        body += wall_xml(rect(4, 8.9, 19, 9.1), height=0) + wall_xml(rect(3.9, 4, 4.1, 9), height=0)
        sim, robot = _sim(body, mode, (5.0, 4.0))
        _steps(sim, 2, Action(visiting_led=True, returning_led=True))
        assert robot.state is RobotState.RUNNING, mode
        _steps(sim, 1, Action(end_led=True))
        assert robot.state is RobotState.FINISHED, mode


def test_mode_2_visitingled_outside_a_target_adds_5_per_cycle():
    """§8.6 (modes 2/3 from 0): +5 per cycle VisitingLed is on outside every target; while it is
    on, the score shows BASESCORE 100 on top of the penalty (reference logs m2/m3/m0)."""
    sim, robot = _sim('<Target X="15" Y="5" Radius="1"/>', 2, (5.0, 5.0))
    _steps(sim, 3, Action(visiting_led=True))
    assert robot.score.score == 100 + 3 * 5
    _steps(sim, 1, Action(visiting_led=False))
    assert robot.score.score == 15
    assert robot.score.visited_mask == "0"


def test_mode_0_return_term_is_100_times_distance_to_start_over_distance_at_arrival():
    """§8.6: start penalty 100 + 100·n; −100 for the visited target; ReturningLed in a target with
    every target visited starts Returning; then score = penalty + 100·dist/dist_at_arrival."""
    sim, robot = _sim('<Target X="9" Y="5" Radius="1"/>', 0, (4.0, 5.0))
    robot.x = 9.0  # at the target, 5 units from the start along a free straight line
    _steps(sim, 1, Action(visiting_led=True))
    assert robot.score.visited_mask == "1"
    assert robot.score.score == 100 + (200 - 100)  # BASESCORE while visiting, penalty 200 − 100
    _steps(sim, 1, Action(visiting_led=False, returning_led=True))
    assert robot.state is RobotState.RETURNING
    assert robot.score.score == (100 - 100) + 100  # the return costs −100; distance ratio 1
    robot.x = 6.5  # halfway home
    _steps(sim, 3)
    assert robot.score.score == 50
    assert robot.score.returning_time == 3
    _steps(sim, 1, Action(end_led=True))
    assert robot.state is RobotState.FINISHED
    frozen = robot.score.score
    _steps(sim, 5)
    assert robot.score.score == frozen


def test_mode_0_returningled_before_visiting_every_target_finishes():
    sim, robot = _sim('<Target X="4" Y="5" Radius="1"/><Target X="15" Y="5" Radius="1"/>', 0, (4.0, 5.0))
    _steps(sim, 1, Action(visiting_led=True))
    assert robot.score.visited_mask == "10"
    _steps(sim, 1, Action(visiting_led=False, returning_led=True))
    assert robot.state is RobotState.FINISHED
    assert robot.score.score == 100 + 100 * 2 - 100  # the penalty alone once VisitingLed is off


def test_the_log_prints_the_score_unsigned_and_the_reader_takes_it_back(tmp_path):
    """§10: the log's <Scores Score> is %u (−100 → 4294967196); a log that is not XML is refused
    with its file name."""
    from ciberrato_gym.logread import read_log
    from ciberrato_gym.server.log import record_head

    sim, robot = _sim("", 2, (5.0, 5.0))
    robot.score.score = -100
    assert 'Score="4294967196"' in record_head(robot)
    bad = tmp_path / "broken.log"
    bad.write_text("<Log><LogInfo Time='0'>")
    with pytest.raises(FormatError, match="broken.log"):
        read_log(bad)


def test_modes_5_and_6_measure_the_walls_above_minus_one() -> None:
    # §8.5.7: the distance is to the edges of walls of height > −1 (every line, and the border);
    # a wall of height −2 is not one of them.
    from ciberrato_gym.formats import Lab, Wall
    from ciberrato_gym.scoring.line_control import LineAwayScorer

    deep = Wall(((10.0, 6.0), (12.0, 6.0), (12.0, 6.2), (10.0, 6.2)), -2.0)
    line = Wall(((10.0, 9.0), (12.0, 9.0), (12.0, 9.2), (10.0, 9.2)), 0.0)
    lab = Lab("away", 28.0, 14.0, (), (), (deep, line))
    for world in (None, World(lab)):
        scorer = LineAwayScorer(lab, quiet(), world)
        assert scorer.away(11.0, 6.5)  # 0.3 from the −2 wall only
        assert not scorer.away(11.0, 9.5)  # 0.3 from the line
        assert not scorer.away(0.3, 7.0)  # 0.3 from the border
        assert scorer.away(11.0, 7.6)
