"""Turn-aware exploration (``turn_cost``): the nearest cell worth visiting, each change of direction costing extra.

A cross of known corridors from the start facing east: an unexplored cell two cells north (one
turn) and one three cells east (straight on). Plain breadth-first search takes the nearer one;
with a turn cost above one cell the straight one is cheaper, below one cell the nearer one still is.
"""

from __future__ import annotations

import pytest

from baselines.classical.exploration import next_route
from baselines.classical.mapping import OPEN, UNKNOWN, WALL, MazeMap

EAST, NORTH = 0, 1
NORTH_ROUTE = [(0, 1), (0, 2)]
EAST_ROUTE = [(1, 0), (2, 0), (3, 0)]


def cross() -> MazeMap:
    m = MazeMap(8, 8)
    cells = [(0, 0), *NORTH_ROUTE, *EAST_ROUTE]
    for c in cells:
        for d in range(4):
            m.set_side(c, d, WALL)
    for a in [(0, 0), *EAST_ROUTE[:-1]]:
        m.set_side(a, EAST, OPEN)
    for a in [(0, 0), (0, 1)]:
        m.set_side(a, NORTH, OPEN)
    m.set_side((0, 2), NORTH, UNKNOWN)  # the two cells with something left to learn
    m.set_side((3, 0), EAST, UNKNOWN)
    return m


@pytest.mark.parametrize(("turn_cost", "route"), [(0.0, NORTH_ROUTE), (0.5, NORTH_ROUTE), (2.0, EAST_ROUTE)])
def test_the_turn_cost_trades_distance_for_turns(turn_cost: float, route: list) -> None:
    assert next_route(cross(), (0, 0), EAST, need_visits=False, turn_cost=turn_cost) == route


def test_facing_north_the_north_cell_needs_no_turn() -> None:
    assert next_route(cross(), (0, 0), NORTH, need_visits=False, turn_cost=2.0) == NORTH_ROUTE


def test_nothing_left_to_explore_gives_no_route() -> None:
    m = cross()
    m.set_side((0, 2), NORTH, WALL)
    m.set_side((3, 0), EAST, WALL)
    assert next_route(m, (0, 0), EAST, need_visits=False, turn_cost=2.0) is None
