"""The classical agent's fast paths give what the plain rules give.

* The map keeps one evidence value per side: a side voted from one cell is the same side seen
  from its neighbour, and beyond the grid (twice the maze size each way) every side is a wall.
* The written-out compass update is filterpy's generic Kalman update with H = [1, 0, 0].
* The route home may stop searching at home: it is the route the whole breadth-first search gives.
* The remembered side states follow every change of the evidence and of the visited extent.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from baselines.classical.exploration import bfs, route_to, shortest_route
from baselines.classical.heading import HeadingFilter
from baselines.classical.mapping import DIRS, OPEN, UNKNOWN, WALL, MazeMap


def test_a_side_voted_from_one_cell_is_its_neighbours_side_and_the_grid_ends_in_walls() -> None:
    m = MazeMap(4, 3)  # cells −3..3 × −2..2
    for i in range(-3, 4):
        for j in range(-2, 3):
            for d, (dx, dy) in enumerate(DIRS):
                n = (i + dx, j + dy)
                assert m.side((i, j), d) == (UNKNOWN if m.inside(n) else WALL)
                if not m.inside(n):
                    continue
                m.vote((i, j), d, 2)
                assert m.side(n, (d + 2) % 4) == WALL, ((i, j), d)
                m.vote(n, (d + 2) % 4, -2)  # back to no evidence, from the other side
                assert m.side((i, j), d) == UNKNOWN
    for off in [(4, 0), (-4, 0), (0, 3), (0, -3), (9, 9)]:
        assert [m.side(off, d) for d in range(4)] == [WALL] * 4


def test_votes_on_every_side_stay_apart() -> None:
    m = MazeMap(4, 3)
    sides = [((i, j), d) for i in range(-3, 3) for j in range(-2, 3) for d in (0,)]
    sides += [((i, j), d) for i in range(-3, 4) for j in range(-2, 2) for d in (1,)]
    for k, (cell, d) in enumerate(sides):
        m.vote(cell, d, 2 if k % 2 else -2)
    assert [m.side(cell, d) for cell, d in sides] == [WALL if k % 2 else OPEN for k in range(len(sides))]


@pytest.mark.parametrize("compass_deg", [0.5, -3.0, 12.0])
def test_the_compass_update_is_filterpys_kalman_update(compass_deg: float) -> None:
    heading = HeadingFilter()
    heading.reset(math.radians(1.0))
    for left, right in [(0.1, 0.12), (0.15, -0.05), (0.02, 0.0)]:
        heading.predict(left, right)
    reference = KalmanFilter(dim_x=3, dim_z=1)
    reference.x, reference.P = heading.kf.x.copy(), heading.kf.P.copy()
    reference.H, reference.R = heading.kf.H.copy(), heading.kf.R.copy()
    reference.update(np.array([[math.radians(compass_deg)]]))  # no wrap needed this near
    heading.update(compass_deg)
    np.testing.assert_allclose(heading.kf.x, reference.x, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(heading.kf.P, reference.P, rtol=1e-9, atol=1e-18)
    assert heading.theta == heading.kf.x[0, 0]


def test_the_route_home_is_the_whole_searchs_route() -> None:
    rng = random.Random(5)
    m = MazeMap(6, 5)
    for i in range(-5, 6):
        for j in range(-4, 5):
            for d in (0, 1):
                m.set_side((i, j), d, OPEN if rng.random() < 0.6 else WALL)
    cells = [(i, j) for i in range(-5, 6) for j in range(-4, 5)]
    for start in rng.sample(cells, 8):
        for heading in range(4):
            parent, _ = bfs(m, start, heading)
            for goal in cells:
                expected = route_to(parent, goal) if goal in parent else None
                assert shortest_route(m, start, goal, heading) == expected


def test_the_remembered_sides_follow_every_vote_and_visit() -> None:
    """``sides`` remembers states between changes; a vote, a forced side or a visit that
    widens the extent (a cell beyond the maze's width can no longer exist) shows at once."""
    m = MazeMap(3, 3)  # cells −2..2: the maze is 3 wide
    cell = (0, 0)
    assert m.sides(cell) == (UNKNOWN,) * 4
    m.vote(cell, 0, -2)
    assert m.sides(cell)[0] == OPEN
    m.set_side(cell, 1, WALL)
    assert m.sides(cell)[:2] == (OPEN, WALL)
    m.visit((-1, 0))  # with (−1, 0) there, (1, 0) still fits in 3 columns
    assert m.sides(cell)[0] == OPEN
    m.visit((-2, 0))  # now (1, 0) would make 4 columns: that side is a wall
    assert m.sides(cell)[0] == WALL
    for c in [(i, j) for i in range(-3, 4) for j in range(-3, 4)]:
        assert m.sides(c) == tuple(m.side(c, d) for d in range(4))
