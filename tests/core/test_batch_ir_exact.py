"""The batched IR kernel (``ciberrato_gym.physics.batch_ir``) gives exactly what the scalar rule
gives (spec §5.2: three cone rays through pymunk, then the cone's vertices), sensor by sensor, on
random poses in every shipped official lab and the seed mazes: near vertices and walls, in the
open, touching a wall, outside the arena and at non-finite poses."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from ciberrato_gym.constants import ROBOT_RADIUS
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics.batch_ir import BatchIR
from ciberrato_gym.physics.robot import default_ir_angles
from ciberrato_gym.physics.sensors import ir_distances
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import labs_dir, official_challenges

LABS = sorted({c.lab for c in official_challenges().values()} | {f"seed-c4/C4_maze_{i}.xml" for i in range(1, 5)})
POSES_PER_LAB = 600


@cache
def _world(lab: str) -> World:
    return World(parse_lab(labs_dir() / lab))


def _poses(world: World, rng: np.random.Generator, n: int) -> list[tuple[float, float, float]]:
    """Uniform over the arena and a little beyond; a third within 0.6 of a vertex; some with the
    robot touching a wall (its centre one radius from an edge's end)."""
    lab = world.lab
    poses = []
    for i in range(n):
        theta = float(rng.uniform(-math.pi, math.pi))
        vx, vy = world.vertices[rng.integers(len(world.vertices))]
        if i % 3 == 1:
            x, y = vx + rng.uniform(-0.6, 0.6), vy + rng.uniform(-0.6, 0.6)
        elif i % 3 == 2:
            x, y = vx + ROBOT_RADIUS * math.cos(theta + math.pi), vy + ROBOT_RADIUS * math.sin(theta + math.pi)
        else:
            x, y = rng.uniform(-0.5, lab.width + 0.5), rng.uniform(-0.5, lab.height + 0.5)
        poses.append((float(x), float(y), theta))
    return poses


@pytest.mark.parametrize("lab", LABS)
def test_batched_distances_are_the_scalar_ones(lab: str) -> None:
    world = _world(lab)
    angles = default_ir_angles()
    poses = _poses(world, np.random.default_rng(len(lab)), POSES_PER_LAB)
    got = BatchIR(world).distances(poses, angles)
    want = [ir_distances(world, x, y, theta, angles) for x, y, theta in poses]
    assert got == want


def test_odd_poses_and_mountings() -> None:
    world = _world(LABS[0])
    angles = tuple(math.radians(a) for a in (0.0, 30.0, -30.0, 90.0, -90.0, 180.0, 45.0))
    poses = [(math.nan, 3.0, 0.0), (math.inf, 1.0, 0.5), (-50.0, -50.0, 1.0), (1.5, 1.5, 0.25), (3.0, 3.0, 7.0)]
    got = BatchIR(world).distances(poses, angles)
    want = [ir_distances(world, x, y, theta, angles) for x, y, theta in poses]
    assert [[repr(v) for v in row] for row in got] == [[repr(v) for v in row] for row in want]
    assert BatchIR(world).distances([], angles) == []
