"""Exploration choices: turn-aware (``turn_cost``), far-from-home first (``home_weight``) and the
endgame order (``endgame_cells``).

Turn cost: the nearest cell worth visiting, each change of direction costing extra.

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


# Exploration order near the end (``home_weight``, ``endgame_cells``): a corridor from the start
# north to (0, 2) and one east to (5, 0), each with its far end unexplored; the robot stands at
# (1, 0) facing west. The north end is nearer (3 cells against 4) but the east one is farther
# from home (5 against 2), so finishing at the north end leaves the shorter way back.
WEST = 2
NORTH_END = [(0, 0), (0, 1), (0, 2)]
EAST_END = [(2, 0), (3, 0), (4, 0), (5, 0)]


def two_corridors() -> MazeMap:
    m = MazeMap(8, 8)
    cells = [(0, 0), (0, 1), (0, 2), (1, 0), *EAST_END]
    for c in cells:
        for d in range(4):
            m.set_side(c, d, WALL)
    for a in [(0, 0), (1, 0), *EAST_END[:-1]]:
        m.set_side(a, EAST, OPEN)
    for a in [(0, 0), (0, 1)]:
        m.set_side(a, NORTH, OPEN)
    m.set_side((0, 2), NORTH, UNKNOWN)
    m.set_side((5, 0), EAST, UNKNOWN)
    return m


@pytest.mark.parametrize(("weight", "route"), [(0.0, NORTH_END), (0.5, NORTH_END), (-0.5, EAST_END)])
def test_a_negative_home_weight_explores_the_far_end_first(weight: float, route: list) -> None:
    # scores: north 3 + 2w, east 4 + 5w; w < -1/3 makes the east end cheaper.
    assert next_route(two_corridors(), (1, 0), WEST, need_visits=False, home_weight=weight) == route


@pytest.mark.parametrize(("endgame", "route"), [(0, NORTH_END), (1, NORTH_END), (2, EAST_END), (6, EAST_END)])
def test_the_endgame_takes_the_order_with_the_shortest_way_home(endgame: int, route: list) -> None:
    # north first: 3 + 7 + 5 = 15 cells to the end and home; east first: 4 + 7 + 2 = 13. With fewer
    # cells allowed than are left (1 < 2) the plain nearest-first rule still decides.
    assert next_route(two_corridors(), (1, 0), WEST, need_visits=False, endgame=endgame) == route


def test_home_weight_and_turn_cost_combine() -> None:
    # with a turn cost of 0.5 the north end costs 3.5 (one change of direction), the east end 4
    # plus 0.5 for turning round: the north end stays nearer at w = 0, the far end wins at w = -0.5.
    m = two_corridors()
    assert next_route(m, (1, 0), WEST, need_visits=False, turn_cost=0.5) == NORTH_END
    assert next_route(m, (1, 0), WEST, need_visits=False, turn_cost=0.5, home_weight=-0.5) == EAST_END
