"""The pymunk world: both query paths (raw Chipmunk calls and pymunk's public API) agree, and a
world survives pickling and deep-copying (rebuilt from its lab)."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
from conftest import make_lab, rect, segment_distance, wall_xml

from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.physics import Action, Simulator
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import preset

# A wall block, a lower block (beacon height classes) and a painted line (height 0).
BODY = wall_xml(rect(4, 2, 6, 8), 3.0) + wall_xml(rect(10, 4, 12, 5), 1.0) + wall_xml(rect(14, 1, 14.2, 9), 0.0)


def _probes(seed: int = 0, n: int = 200) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    return [
        (float(x), float(y), float(a))
        for x, y, a in zip(rng.uniform(0, 20, n), rng.uniform(0, 10, n), rng.uniform(-4, 4, n))
    ]


def _answers(world: World) -> list[tuple]:
    flt = world.blocking_filter(2.0)
    out = []
    for x, y, a in _probes():
        out.append(
            (
                world.edge_distance(x, y, 3.0),
                world.ray_distance(x, y, a),
                world.ray_distance(x, y, a, flt),
                world.cone_ray_distance(x, y, a, math.radians(30)),
                world.segment_blocked((x, y), (20 - x, 10 - y)),
                world.outline_distance(x, y, 3.0),
            )
        )
    return out


def test_public_pymunk_path_answers_exactly_like_the_raw_path() -> None:
    lab = make_lab(BODY)
    raw, public = World(lab), World(lab, raw_queries=False)
    assert raw._solid.raw and not public._solid.raw
    assert _answers(raw) == _answers(public)


def test_edge_distance_is_the_plain_geometry_distance() -> None:
    """Both paths measure the distance to the nearest wall edge (§4), checked by plain geometry."""
    lab = make_lab(wall_xml(rect(4, 2, 6, 8)))
    corners = rect(4, 2, 6, 8)
    edges = list(zip(corners, corners[1:] + corners[:1]))
    for world in (World(lab), World(lab, raw_queries=False)):
        for x, y in ((3.5, 5.0), (5.0, 8.4), (6.3, 1.8)):
            expected = min(segment_distance(x, y, a, b) for a, b in edges)
            assert world.edge_distance(x, y, 2.0) == pytest.approx(expected, abs=1e-12)


def test_edge_within_answers_as_the_edge_distance_query_along_a_walk() -> None:
    """The bumper's test (§4) with its clear-disc shortcut: the same answer as
    ``edge_distance(x, y, R) < R`` at every point of random walks (steps up to 0.15, as a robot
    moves), hugging walls too, for both query paths."""
    lab = make_lab(BODY)
    rng = np.random.default_rng(3)
    for world in (World(lab), World(lab, raw_queries=False)):
        for start in ((3.4, 5.0), (8.0, 5.0), (13.5, 3.0), (1.0, 1.0)):
            x, y = start
            for step in rng.uniform(-0.15, 0.15, (400, 2)):
                x, y = x + float(step[0]), y + float(step[1])
                for radius in (0.5, 0.3):
                    assert world.edge_within(x, y, radius) == (world.edge_distance(x, y, radius) < radius)
        # On the boundary: exactly R from an edge is not within R, a hair nearer is.
        world.edge_within(3.0, 5.0, 0.5)  # a clear disc around (3, 5), the wall at x = 4
        assert world.edge_within(3.5, 5.0, 0.5) == (world.edge_distance(3.5, 5.0, 0.5) < 0.5)
        assert world.edge_within(math.nextafter(3.5, 4.0), 5.0, 0.5)


def test_a_whole_noisy_episode_is_the_same_on_either_path() -> None:
    lab_path, grid_path, param_path = preset()
    lab, grid, params = parse_lab(lab_path), parse_grid(grid_path), parse_params(param_path)
    runs = []
    for raw in (True, False):
        sim = Simulator(lab, grid, params, seed=9, world=World(lab, raw_queries=raw))
        robot = sim.add_robot("r", 1)
        sim.start()
        poses = []
        for t in range(400):
            sim.queue_action(1, Action(left=0.15, right=0.15 if (t // 40) % 2 else 0.05))
            sim.step()
            poses.append((robot.x, robot.y, robot.theta, tuple(robot.ir), robot.collisions))
        runs.append(poses)
    assert runs[0] == runs[1]


@pytest.mark.parametrize("raw", [True, False])
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_world_copies_rebuild_the_same_geometry(raw: bool, how: str) -> None:
    world = World(make_lab(BODY), raw_queries=raw)
    twin = pickle.loads(pickle.dumps(world)) if how == "pickle" else copy.deepcopy(world)
    assert twin.space is not world.space and twin.raw_queries is raw and twin._solid.raw is raw
    assert _answers(twin) == _answers(world)


@pytest.mark.parametrize("year", ["rmi-2425", "rmi-2324"])  # a wall maze and a line lab
def test_the_balanced_insertion_order_changes_no_answer(year: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The World inserts its edges in a balanced order (linear-time builds); the order the lab
    lists them in, as before, gives exactly the same answers, on both query paths."""
    import ciberrato_gym.physics.world as world_module

    lab = parse_lab(preset(year, "C4")[0])
    balanced = [_answers(World(lab, raw_queries=raw)) for raw in (True, False)]
    monkeypatch.setattr(world_module, "balanced_order", lambda points: list(range(len(points))))
    listed = [_answers(World(lab, raw_queries=raw)) for raw in (True, False)]
    assert balanced == listed


def test_a_long_row_of_walls_builds_in_a_balanced_tree() -> None:
    """The order is a permutation that starts at the median of the Z-order sort (the tree's root)."""
    from ciberrato_gym.physics.world import balanced_order

    points = np.array([(float(i), 0.0) for i in range(1000)])
    order = balanced_order(points)
    assert sorted(order) == list(range(1000)) and order[0] == 500 and set(order[1:3]) == {250, 750}
