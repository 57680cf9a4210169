"""The batched beacon line of sight (``ciberrato_gym.physics.batch_los``) gives exactly what the
scalar rule gives (spec §5.5: a pymunk segment query from the robot to the beacon through the
walls at least as high as the beacon), robot by robot and beacon by beacon, in every shipped
official lab and the seed mazes: random points, points near wall corners, points level with a
beacon or a corner (the segment grazes a corner), outside the arena and non-finite ones."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics.batch_los import BatchLOS
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import labs_dir, official_challenges

LABS = sorted({c.lab for c in official_challenges().values()} | {f"seed-c4/C4_maze_{i}.xml" for i in range(1, 5)})
POINTS_PER_LAB = 1200


@cache
def _world(lab: str) -> World:
    return World(parse_lab(labs_dir() / lab))


def _points(world: World, rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    lab = world.lab
    beacons = [(b.x, b.y) for b in lab.beacons] or [(lab.width / 2, lab.height / 2)]
    points = []
    for i in range(n):
        vx, vy = (float(v) for v in world.vertices[rng.integers(len(world.vertices))])
        bx, by = beacons[rng.integers(len(beacons))]
        kind = i % 4
        if kind == 0:
            x, y = rng.uniform(-0.5, lab.width + 0.5), rng.uniform(-0.5, lab.height + 0.5)
        elif kind == 1:
            x, y = vx + rng.uniform(-0.6, 0.6), vy + rng.uniform(-0.6, 0.6)
        elif kind == 2:  # level with a beacon, or with a corner, so the segment runs along a wall's edge
            x, y = (rng.uniform(0, lab.width), by) if rng.random() < 0.5 else (bx, rng.uniform(0, lab.height))
        else:  # on the line from the beacon through a corner: the segment passes the corner exactly
            s = rng.uniform(1.05, 3.0)
            x, y = bx + s * (vx - bx), by + s * (vy - by)
        points.append((float(x), float(y)))
    return points


def _scalar(world: World, points: list[tuple[float, float]]) -> list[list[bool]]:
    filters = [world.blocking_filter(b.height) for b in world.lab.beacons]
    return [
        [flt is not None and world.segment_blocked(p, (b.x, b.y), flt) for b, flt in zip(world.lab.beacons, filters)]
        for p in points
    ]


@pytest.mark.parametrize("lab", LABS)
def test_batched_line_of_sight_is_the_scalar_one(lab: str) -> None:
    world = _world(lab)
    points = _points(world, np.random.default_rng(len(lab) + 1), POINTS_PER_LAB)
    assert BatchLOS(world).blocked(points) == _scalar(world, points)


def test_odd_points() -> None:
    world = next(_world(lab) for lab in LABS if _world(lab).lab.beacons)
    b = world.lab.beacons[0]
    points = [(math.nan, 3.0), (math.inf, 1.0), (-50.0, -50.0), (b.x, b.y), (b.x + 1e-12, b.y), (1.5, 1.5)]
    assert BatchLOS(world).blocked(points) == _scalar(world, points)
    assert BatchLOS(world).blocked([]) == []
