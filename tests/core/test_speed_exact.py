"""The speed indexes change no answer: the culled IR vertex rule and the polygon grid give exactly
what the all-vertex and all-polygon rules give (spec §5.2 cone vertices, §5.7 line sensor), on
random poses and points in every shipped official lab, line labs included.

The all-vertex rule below is the numpy code the package used before the vertex index; it stays
here only as the reference the index is checked against.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Sequence
from functools import cache

import numpy as np
import pytest

from ciberrato_gym.constants import IR_APERTURE, ROBOT_RADIUS
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics import sensors as S
from ciberrato_gym.physics.robot import default_ir_angles
from ciberrato_gym.physics.world import World, point_in_polygon
from ciberrato_gym.resources import labs_dir, official_challenges
from ciberrato_gym.scoring.linemap import LineNetwork

LABS = sorted({c.lab for c in official_challenges().values()} | {f"seed-c4/C4_maze_{i}.xml" for i in range(1, 5)})
POSES_PER_LAB = 400
POINTS_PER_LAB = 3000


@cache
def _world(lab: str) -> World:
    return World(parse_lab(labs_dir() / lab))


def reference_ir_distances(
    world: World, x: float, y: float, theta: float, angles: Sequence[float], others: Sequence[tuple[float, float]]
) -> list[float]:
    """The all-vertex rule: every vertex tested with numpy, then the min with the cone rays."""
    n = len(angles)
    geometry = np.empty((4, n))
    dists = [0.0] * n
    for k, alpha in enumerate(angles):
        phi = theta + alpha
        c, s = math.cos(phi), math.sin(phi)
        px, py = x + ROBOT_RADIUS * c, y + ROBOT_RADIUS * s
        geometry[:, k] = (px, py, c, s)
        dists[k] = world.cone_ray_distance(px, py, phi, IR_APERTURE)
    rel = world.vertex_rows[None, :, :] - geometry[:2, :].T[:, :, None]
    dist = np.sqrt((rel * rel).sum(axis=1))
    dot = np.einsum("kj,kjv->kv", geometry[2:, :].T, rel)
    dist[dot < dist * math.cos(IR_APERTURE)] = np.inf
    vertex = dist.min(axis=1).tolist()
    for k in range(n):
        d = min(dists[k], vertex[k])
        if others:
            px, py, c, s = geometry[:, k].tolist()
            d = min([d] + [S._robot_in_cone(px, py, c, s, ox, oy) for ox, oy in others])
        dists[k] = d
    return dists


def _poses(world: World, rng: np.random.Generator, n: int) -> list[tuple[float, float, float]]:
    """Uniform poses over the arena (and a little beyond), half of them within 0.6 of a vertex."""
    lab = world.lab
    poses = []
    for i in range(n):
        if i % 2:
            vx, vy = world.vertices[rng.integers(len(world.vertices))]
            x, y = vx + rng.uniform(-0.6, 0.6), vy + rng.uniform(-0.6, 0.6)
        else:
            x, y = rng.uniform(-0.5, lab.width + 0.5), rng.uniform(-0.5, lab.height + 0.5)
        poses.append((float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
    return poses


@pytest.mark.parametrize("lab", LABS)
def test_culled_vertex_rule_is_the_all_vertex_rule(lab: str) -> None:
    world = _world(lab)
    rng = np.random.default_rng(len(lab))
    default = default_ir_angles()
    for x, y, theta in _poses(world, rng, POSES_PER_LAB):
        angles = default if rng.random() < 0.5 else tuple(float(a) for a in rng.uniform(-math.pi, math.pi, 4))
        others = [] if rng.random() < 0.7 else [(x + float(rng.uniform(-2, 2)), y + float(rng.uniform(-2, 2)))]
        got = S.ir_distances(world, x, y, theta, angles, others)
        want = reference_ir_distances(world, x, y, theta, angles, others)
        assert got == want, (lab, x, y, theta, angles, others)


def test_vertex_rule_with_a_sensor_on_a_vertex() -> None:
    # Distance 0 to the vertex the sensor sits on: the cone test (0 ≥ 0) accepts it, as before.
    world = _world("rmi-2425/C4-lab.xml")
    for vx, vy in world.vertices[:40].tolist():
        for theta in (0.0, 1.0, -2.5):
            x, y = vx - ROBOT_RADIUS * math.cos(theta), vy - ROBOT_RADIUS * math.sin(theta)
            assert S.ir_distances(world, x, y, theta, (0.0,)) == reference_ir_distances(world, x, y, theta, (0.0,), [])


def _points(world: World, rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    """Uniform points, points near polygon corners, and the corners and edge midpoints themselves."""
    lab = world.lab
    corners = [c for w in lab.walls for c in w.corners]
    points = [(float(x), float(y)) for x, y in corners]
    for w in lab.walls:
        k = len(w.corners)
        points += [
            ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
            for a, b in ((w.corners[i], w.corners[(i + 1) % k]) for i in range(k))
        ]
    for i in range(n):
        if i % 2 and corners:
            cx, cy = corners[rng.integers(len(corners))]
            points.append((cx + float(rng.uniform(-0.3, 0.3)), cy + float(rng.uniform(-0.3, 0.3))))
        else:
            points.append((float(rng.uniform(-0.5, lab.width + 0.5)), float(rng.uniform(-0.5, lab.height + 0.5))))
    return points


@pytest.mark.parametrize("lab", LABS)
def test_polygon_grid_is_the_all_polygon_rule(lab: str) -> None:
    world = _world(lab)
    network = LineNetwork(world.lab)
    for x, y in _points(world, np.random.default_rng(len(lab) + 1), POINTS_PER_LAB):
        brute = any(point_in_polygon(x, y, w.corners) for w in world.lab.walls)
        assert world.inside_any_polygon(x, y) == brute, (lab, x, y)
        assert network.inside(x, y) == brute, (lab, x, y)


def test_polygon_grid_outside_and_non_finite_points() -> None:
    world = _world("rmi-2324/C1-lab.xml")
    for x, y in ((-1e9, 3.0), (1e9, 3.0), (3.0, math.inf), (math.nan, 2.0), (2.0, -math.inf)):
        assert world.inside_any_polygon(x, y) is False


def test_line_labs_have_lines_inside() -> None:
    # The comparison above must exercise "inside": the line labs have points inside their lines.
    world = _world("rmi-2324/C1-lab.xml")
    assert world.has_lines
    inside = [c for w in world.lab.walls for c in [_centroid(w.corners)] if world.inside_any_polygon(*c)]
    assert inside


def _centroid(corners: Sequence[tuple[float, float]]) -> tuple[float, float]:
    return sum(x for x, _ in corners) / len(corners), sum(y for _, y in corners) / len(corners)


def test_worlds_of_one_lab_share_one_vertex_index() -> None:
    # N envs of one lab hold the lazily built cell lists once; a pickled world finds them too.
    lab = parse_lab(labs_dir() / "rmi-2425/C4-lab.xml")
    a, b = World(lab), World(lab)
    assert a.vertex_index is b.vertex_index is pickle.loads(pickle.dumps(a)).vertex_index
    assert _world("rmi-2324/C1-lab.xml").vertex_index is not a.vertex_index
