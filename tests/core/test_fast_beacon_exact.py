"""The compiled beacon line of sight (``physics.fast_beacon``, the ``fast`` extra) answers what
pymunk answers (spec §5.5: a wall at least as high as the beacon between the robot's centre and
it hides it), beacon by beacon: random poses in every shipped official lab with beacons and the
seed mazes, poses beside walls, on wall edges, and on the lines through a beacon and a wall
corner (a sight line grazing the corner, the rounding cases). Skipped without numba."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

pytest.importorskip("numba")

from ciberrato_gym.formats import parse_lab  # noqa: E402
from ciberrato_gym.physics.fast_beacon import fast_sight  # noqa: E402
from ciberrato_gym.physics.world import World  # noqa: E402
from ciberrato_gym.resources import labs_dir, official_challenges  # noqa: E402

LABS = sorted({c.lab for c in official_challenges().values()} | {f"seed-c4/C4_maze_{i}.xml" for i in range(1, 5)})
POINTS_PER_LAB = 1500


@cache
def _world(lab: str) -> World:
    return World(parse_lab(labs_dir() / lab))


def _pymunk(world: World, x: float, y: float) -> list[bool]:
    """What Robot.update_sensors asks pymunk, beacon by beacon."""
    hidden = []
    for beacon in world.lab.beacons:
        flt = world.blocking_filter(beacon.height)
        hidden.append(flt is not None and world.segment_blocked((x, y), (beacon.x, beacon.y), flt))
    return hidden


def _points(world: World, rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    """A third anywhere in (and a little beyond) the arena; a third on the line from a beacon
    through a corner, before or beyond it; a third on or beside a wall corner or edge."""
    lab, corners = world.lab, world.vertices
    beacons = [(b.x, b.y) for b in lab.beacons]
    points = []
    for i in range(n):
        cx, cy = corners[rng.integers(len(corners))]
        if i % 3 == 0:
            x, y = rng.uniform(-0.5, lab.width + 0.5), rng.uniform(-0.5, lab.height + 0.5)
        elif i % 3 == 1:
            bx, by = beacons[rng.integers(len(beacons))]
            k = rng.choice([rng.uniform(0.05, 3.0), -rng.uniform(0.05, 0.95)])
            x, y = cx + k * (cx - bx), cy + k * (cy - by)
        else:
            dx, dy = corners[rng.integers(len(corners))] - (cx, cy)
            u = rng.choice([0.0, 1.0, rng.uniform(0.0, 1.0)])
            x, y = cx + u * dx * (rng.random() < 0.5), cy + u * dy + rng.choice([0.0, 1e-12, 0.3])
        points.append((float(x), float(y)))
    return points


@pytest.mark.parametrize("lab", [lab for lab in LABS if _world(lab).lab.beacons])
def test_compiled_sight_is_pymunks(lab: str) -> None:
    world = _world(lab)
    sight = fast_sight(world)
    points = _points(world, np.random.default_rng([5, sum(map(ord, lab))]), POINTS_PER_LAB)
    want = [_pymunk(world, x, y) for x, y in points]
    assert [sight.hidden(x, y) for x, y in points] == want
    assert sight.blocked(points) == want


def test_the_beacons_own_cells_and_odd_points() -> None:
    world = _world("rmi-2425/C4-lab.xml")
    sight = fast_sight(world)
    points = [(b.x, b.y) for b in world.lab.beacons] + [(math.nan, 1.0), (math.inf, 2.0), (-1e6, 3.0), (0.0, 0.0)]
    assert [sight.hidden(x, y) for x, y in points] == [_pymunk(world, x, y) for x, y in points]
    assert sight.blocked(points) == [_pymunk(world, x, y) for x, y in points]
    assert sight.blocked([]) == []
