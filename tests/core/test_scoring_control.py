"""The C1 loop and live control score (spec §8.1, §14 [V] scoring-1 run)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ciberrato_gym.formats import Lab, Row, parse_grid, parse_lab, parse_params
from ciberrato_gym.physics.robot import Action
from ciberrato_gym.physics.simulator import Simulator
from ciberrato_gym.physics.world import World
from ciberrato_gym.scoring.control import ControlScorer, c1_loop

MAZES = Path(__file__).resolve().parents[2] / "ciberrato_gym" / "mazes"
START = (3.0, 11.0)


def _centre(cell: tuple[int, int]) -> tuple[float, float]:
    return 2 * cell[0] + 1.0, 2 * cell[1] + 1.0


HEADINGS = [(1, 0), (0, 1), (-1, 0), (0, -1)]  # east, north, west, south: +1 is a left turn


ORDERS = [("rmi-2425", "2425", (0, -1, 1)), ("rmi-2122", "2122", (-1, 0, 1))]  # §8.1's turn orders


@pytest.mark.parametrize(("year", "order", "turns"), ORDERS)
def test_official_loops_follow_the_rule(year: str, order: str, turns: tuple[int, ...]) -> None:
    # §8.1: from the start cell, first step east; then at each cell the first turn of the year's
    # order (2425: straight, right, left; 2122: right, straight, left) whose neighbour has no wall
    # between the centres; the walk stops back at the start cell.
    lab = parse_lab(MAZES / year / "C1-lab.xml")
    loop = c1_loop(lab, START, order)
    assert loop[0] == (1, 5) and loop[1] == (2, 5)
    world = World(lab)
    closed = loop + loop[:1]  # the step out of the start is east by rule, not by the turns
    for a, b, c in zip(closed, closed[1:], closed[2:]):
        heading = HEADINGS.index((b[0] - a[0], b[1] - a[1]))
        options = [(b[0] + HEADINGS[(heading + t) % 4][0], b[1] + HEADINGS[(heading + t) % 4][1]) for t in turns]
        first_open = next(o for o in options if world.reachable(_centre(b), _centre(o)))
        assert c == first_open, f"at {b}, heading {HEADINGS[heading]}"
    assert len(set(loop)) > 10  # a real tour of the maze, not a stub


def _open_lab(rows: dict[int, str] | None = None) -> Lab:
    return Lab("open", 28.0, 14.0, (), (), tuple(Row(p, s) for p, s in (rows or {}).items()))


def test_turn_order_decides_the_loop() -> None:
    # No inner walls. Right first: (1,5) → (2,5), right to (2,4), right to (1,4), right home.
    assert c1_loop(_open_lab(), START, "2122") == [(1, 5), (2, 5), (2, 4), (1, 4)]
    # Straight first: along the border forever, never back to (1, 5).
    with pytest.raises(ValueError, match="Lab has no Loop!"):
        c1_loop(_open_lab(), START, "2425")


def test_dead_end_has_no_loop() -> None:
    # Cell (2, 5) walled on its east, north and south sides.
    rows = {10: " " * 8 + "|", 11: " " * 6 + "--  ", 9: " " * 6 + "--  "}  # a run needs a closing space
    for order in ("2425", "2122"):
        with pytest.raises(ValueError, match="Lab has no Loop!"):
            c1_loop(_open_lab(rows), START, order)


def test_unknown_order_is_refused() -> None:
    with pytest.raises(ValueError, match="turn order"):
        c1_loop(_open_lab(), START, "2023")


def _c1_run() -> tuple[Simulator, object]:
    folder = MAZES / "rmi-2425"
    lab, grid = parse_lab(folder / "C1-lab.xml"), parse_grid(folder / "C1-grid.xml")
    params = parse_params(folder / "C1-config.xml").without_noise()
    sim = Simulator(lab, grid, params, seed=0, scorer=ControlScorer(lab, params.collision_wall_penalty, "2425"))
    robot = sim.add_robot("c1", 1)
    sim.start()
    sim.queue_action(1, Action(left=0.15, right=0.15))
    return sim, robot


def test_live_score_matches_the_real_simulator() -> None:
    # §14 [V]: driving straight at 0.15, +10 at t = 8, 21, 35, 48, …, then −5 at the first
    # collision (t = 98, x ≈ 17.41).
    sim, robot = _c1_run()
    changes = []
    last = 0
    for _ in range(110):
        sim.step()
        if robot.score.score != last:
            changes.append((sim.time, robot.score.score - last))
            last = robot.score.score
    assert changes[:4] == [(8, 10), (21, 10), (35, 10), (48, 10)]
    assert changes[-1] == (98, -5) and robot.x == pytest.approx(17.41, abs=0.02)
    assert robot.score.score == 7 * 10 - 5


def test_finish_keeps_only_the_penalty() -> None:
    sim, robot = _c1_run()
    for _ in range(100):
        sim.step()
    assert robot.score.score == 65  # 7 cells, one collision
    sim.queue_action(1, Action(end_led=True))
    sim.step()
    assert robot.score.score == -5


def test_the_scorer_counts_its_laps() -> None:
    # The open lab's 2122 loop is four cells (above); one walk round it is one lap of 4 × 10
    # points (§8.1), and Finish throws the control points, and so the laps, away.
    from types import SimpleNamespace

    scorer = ControlScorer(_open_lab(), 5.0, "2122")
    robot = SimpleNamespace(id=1, x=START[0], y=START[1], end_led=False, score=SimpleNamespace(score=0))
    assert scorer.laps(1) == 0  # not started
    scorer.on_start(None, robot)  # type: ignore[arg-type]
    for lap in (1, 2):
        for cell in [(2, 5), (2, 4), (1, 4), (1, 5)]:
            robot.x, robot.y = _centre(cell)
            scorer.update(None, robot, False)  # type: ignore[arg-type]
        assert scorer.laps(1) == lap and robot.score.score == 40 * lap
    robot.end_led = True
    scorer.update(None, robot, False)  # type: ignore[arg-type]
    assert scorer.laps(1) == 0 and robot.score.score == 0
