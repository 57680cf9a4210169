"""Mapping, exploration and planning of the classical agent on crafted and true maps."""

from __future__ import annotations

import itertools
import random

import pytest

from baselines.classical.exploration import next_route, shortest_route
from baselines.classical.mapping import DIRS, OPEN, UNKNOWN, WALL, MazeMap, ir_excess, ir_vote
from baselines.classical.planning import path_text, tour_path
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.mazegen import named_mazes
from ciberrato_gym.scoring.cells import CellGraph
from ciberrato_gym.scoring.mapscore import score_map
from ciberrato_gym.scoring.pathscore import score_path
from ciberrato_gym.scoring.reference import planning_out

START_XY = (3.0, 11.0)


def true_map(lab_name: str) -> MazeMap:
    """The agent's map filled in from the lab (every side known), targets included."""
    lab = parse_lab(named_mazes()[lab_name])
    graph, m = CellGraph(lab), MazeMap()
    s0 = (1, 5)
    for cell in graph.cells():
        rel = (cell[0] - s0[0], cell[1] - s0[1])
        for d, (dx, dy) in enumerate(DIRS):
            n = (cell[0] + dx, cell[1] + dy)
            m.set_side(rel, d, OPEN if graph.inside(n) and graph.is_open(cell, n) else WALL)
    for k, t in enumerate(lab.targets):
        m.targets[k] = (int(t.x // 2) - s0[0], int(t.y // 2) - s0[1])
    return m


def random_open_map(seed: int, width: int = 6, height: int = 4, p_wall: float = 0.3) -> MazeMap:
    rng = random.Random(seed)
    m = MazeMap(width, height)
    for i, j in itertools.product(range(width), range(height)):
        for d in (0, 1):
            n = (i + DIRS[d][0], j + DIRS[d][1])
            inside = n[0] < width and n[1] < height
            m.set_side((i, j), d, OPEN if inside and rng.random() > p_wall else WALL)
        if i == 0:
            m.set_side((i, j), 2, WALL)
        if j == 0:
            m.set_side((i, j), 3, WALL)
    return m


@pytest.mark.parametrize("name", ["rmi-2425-C4", "rmi-2122-C4", "seed-1", "seed-4"])
def test_true_map_text_and_tour_score_the_maximum(name: str) -> None:
    lab = parse_lab(named_mazes()[name])
    reference = planning_out(lab, START_XY)
    m = true_map(name)
    ms = score_map(reference, m.to_text())
    assert ms.score == ms.max
    ps = score_path(reference, path_text(tour_path(m)))
    assert ps.score == pytest.approx(1.0) and ps.error is None


@pytest.mark.parametrize("seed", range(15))
def test_tour_is_optimal_against_brute_force(seed: int) -> None:
    m = random_open_map(seed)
    reach = m.reachable()
    rng = random.Random(seed)
    cells = sorted(reach - {(0, 0)})
    for k, c in enumerate(rng.sample(cells, min(4, len(cells))), start=1):
        m.targets[k] = c
    m.targets[0] = (0, 0)
    path = tour_path(m)
    assert path[0] == path[-1] == (0, 0)
    assert set(m.targets.values()) <= set(path)
    for a, b in zip(path, path[1:]):
        assert m.side(a, DIRS.index((b[0] - a[0], b[1] - a[1]))) == OPEN
    others = [c for k, c in m.targets.items() if k]

    def dist(a, b):
        return 0 if a == b else len(shortest_route(m, a, b))

    best = min(sum(dist(a, b) for a, b in zip(((0, 0), *p), (*p, (0, 0)))) for p in itertools.permutations(others))
    assert len(path) - 1 == best


def test_tour_without_targets_and_with_unreachable_ones() -> None:
    m = random_open_map(1)
    assert tour_path(m) == [(0, 0)]
    m.targets[1] = (40, 40)  # not on the explored map: left out, no crash
    assert tour_path(m) == [(0, 0)]
    assert path_text([(0, 0)]) == "0 0\n"


def test_target_in_the_last_cell_is_included() -> None:
    m = MazeMap(3, 1)
    for i in range(3):
        m.set_side((i, 0), 0, OPEN if i < 2 else WALL)
    m.observe_ground((2, 0), 2)  # ground 2 = target 1, seen in the corridor's last cell
    assert tour_path(m) == [(0, 0), (1, 0), (2, 0), (1, 0), (0, 0)]


def test_exploration_goes_to_the_nearest_unknown_and_skips_known_cells() -> None:
    m = MazeMap(4, 1)
    for d in (1, 3):
        for i in range(4):
            m.set_side((i, 0), d, WALL)
    m.set_side((0, 0), 2, WALL)
    m.set_side((0, 0), 0, OPEN)
    m.set_side((1, 0), 0, OPEN)  # (1, 0) fully known, (2, 0) still has an unknown east side
    m.visit((0, 0))
    assert next_route(m, (0, 0), 0, need_visits=False) == [(1, 0), (2, 0)]
    assert next_route(m, (0, 0), 0, need_visits=True) == [(1, 0)]  # unvisited counts while targets miss
    m.set_side((2, 0), 0, WALL)
    assert next_route(m, (0, 0), 0, need_visits=False) is None


def test_ir_votes_separate_walls_from_openings() -> None:
    # On the centre facing a wall 0.4 away (reading 2.5): strong wall; the border (face at 1.0) still a wall.
    assert ir_vote(ir_excess(2.5, 0.0, 0.0), lengthwise=False) == 2
    assert ir_vote(ir_excess(2.0, 0.0, 0.0), lengthwise=True) > 0
    # An opening: the next thing is ≥ 1.8 away.
    assert ir_vote(ir_excess(0.5, 0.0, 0.0), lengthwise=False) == -2
    assert ir_vote(ir_excess(0.5, 0.0, 0.0), lengthwise=True) == -2


def test_votes_need_agreement_and_the_maze_size_bounds_openings() -> None:
    m = MazeMap(3, 1)
    m.vote((0, 0), 0, -1)
    assert m.side((0, 0), 0) == UNKNOWN
    m.vote((0, 0), 0, -1)
    assert m.side((0, 0), 0) == OPEN
    m.visit((-1, 0))
    m.visit((1, 0))
    m.vote((1, 0), 0, -2)  # a 4th column cannot exist in a 3-wide maze
    assert m.side((1, 0), 0) == WALL
    assert m.side((2, 0), 0) == WALL  # beyond the grid


def test_ir_votes_never_contradict_the_simulators_ir_model() -> None:
    """Noise-free readings from the core's ray casting, at poses where the agent votes (front and
    back sensors from the widest ``sense_ahead`` the tuner may choose): no wrong vote."""
    import math

    import numpy as np

    from baselines.classical.config import RANGES
    from baselines.classical.mapping import SENSE_ALONG, SENSE_PERPENDICULAR, sensor_geometry
    from ciberrato_gym.physics import sensors as S
    from ciberrato_gym.physics.world import World

    rng = np.random.default_rng(0)
    angles = (0.0, math.pi / 2, -math.pi / 2, math.pi)
    ahead = next(r.high for r in RANGES if r.name == "sense_ahead")  # the widest window the tuner may pick
    for name in ("rmi-2425-C4", "rmi-2122-C4", "seed-4"):
        world = World(parse_lab(named_mazes()[name]))
        for _ in range(700):
            i, j, hd = int(rng.integers(14)), int(rng.integers(7)), int(rng.integers(4))
            u, e = rng.uniform(-0.45, 0.45), rng.uniform(-0.1, 0.1)
            th = hd * math.pi / 2 + math.radians(rng.uniform(-3, 3))
            c, s = math.cos(hd * math.pi / 2), math.sin(hd * math.pi / 2)
            x, y = 2 * i + 1 + u * c - e * s, 2 * j + 1 + u * s + e * c
            readings = [S.ir_value(d, 0.0) for d in S.ir_distances(world, x, y, th, angles, ())]
            for k, alpha in enumerate(angles):
                g = sensor_geometry(x - 3.0, y - 11.0, th, alpha)
                cell, d, along, perpendicular, dev = g
                lengthwise = k in (0, 3)
                low = -ahead if lengthwise else SENSE_ALONG[0]
                if abs(perpendicular) > SENSE_PERPENDICULAR[lengthwise] or not low <= along <= SENSE_ALONG[1]:
                    continue
                a = (2 * i + 1, 2 * j + 1)
                b = (a[0] + 2 * DIRS[d][0], a[1] + 2 * DIRS[d][1])
                wall = not (0 < b[0] < 28 and 0 < b[1] < 14) or not world.reachable(a, b)
                vote = ir_vote(ir_excess(readings[k], along, dev), lengthwise)
                assert vote == 0 or (vote > 0) == wall, (name, x, y, math.degrees(th), k, readings[k])
