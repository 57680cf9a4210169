"""The classical agent where odometry has drifted: near IR readings decide walls, arcs turn only onto
clearly open sides, and exploration does not end with an unknown side in the robot's own cell
(issue 21's imperfect held-out runs)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.classical.config import PARAMETER_SETS
from baselines.classical.mapping import (
    DIRS,
    NEAR_PERPENDICULAR,
    NEAR_WALL,
    OPEN,
    WALL,
    MazeMap,
    sensor_geometry,
)
from baselines.classical.run import run_episode
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.mazegen import named_mazes
from ciberrato_gym.mazesets import resolve_mazes
from ciberrato_gym.scoring.grading import perfect

ANGLES = (0.0, math.pi / 2, -math.pi / 2, math.pi)


def test_near_readings_are_walls_anywhere_in_the_cell() -> None:
    """Noise-free readings of the core's ray casting at poses anywhere in a cell (heading up to the
    map's 10° alignment tolerance off an axis): a reading nearer than NEAR_WALL is always a wall on
    the side the sensor faces, and every wall the robot is past the centre towards reads that near."""
    from ciberrato_gym.physics import sensors as S
    from ciberrato_gym.physics.world import World

    rng = np.random.default_rng(1)
    labs = [named_mazes()[n] for n in ("rmi-2425-C4", "seed-4")] + resolve_mazes("gen:sparse:2000-2001")
    found = 0
    for lab in labs:
        world = World(parse_lab(lab))
        for _ in range(600):
            i, j, hd = int(rng.integers(14)), int(rng.integers(7)), int(rng.integers(4))
            u, e = rng.uniform(-0.45, 0.45, size=2)
            th = hd * math.pi / 2 + math.radians(rng.uniform(-10, 10))
            x, y = 2 * i + 1 + u, 2 * j + 1 + e
            readings = [S.ir_value(d, 0.0) for d in S.ir_distances(world, x, y, th, ANGLES, ())]
            for k, alpha in enumerate(ANGLES):
                g = sensor_geometry(x - 1.0, y - 1.0, th, alpha)  # any odd offset puts centres on (2i, 2j)
                if g is None or abs(g[3]) > NEAR_PERPENDICULAR:
                    continue
                _, d, along, _, _ = g
                a = (2 * i + 1, 2 * j + 1)
                b = (a[0] + 2 * DIRS[d][0], a[1] + 2 * DIRS[d][1])
                wall = not (0 < b[0] < 28 and 0 < b[1] < 14) or not world.reachable(a, b)
                near = readings[k] > 1.0 / NEAR_WALL
                assert wall or not near, (lab, x, y, math.degrees(th), k, readings[k])
                if wall and along >= 0.1:
                    assert near, (lab, x, y, math.degrees(th), k, readings[k])
                    found += 1
    assert found > 100


def test_a_near_reading_overrules_open_votes_at_once() -> None:
    m = MazeMap()
    for _ in range(3):
        m.vote((0, 0), 3, -1)  # drifted side readings took the border for an opening
    assert m.side((0, 0), 3) == OPEN
    # The front sensor, facing south 0.3 past the centre (as odometry thinks), reads 0.4 away.
    g = sensor_geometry(0.0, -0.3, -math.pi / 2, 0.0)
    m.observe_ir([g], np.array([2.5]), (0.0,))
    assert m.side((0, 0), 3) == WALL


@pytest.mark.parametrize(
    ("maze", "seed"),
    [
        # Drift of 0.2 across the run in the open sparse arena: the side sensors took the border
        # (0.1 farther than an inner wall) for an opening, the robot drove into it and stayed.
        ("gen:sparse:2002-2002", 0),
        # After a turn the old along-track error (0.18) is across the run: the side sensors voted
        # a known border wall back to unknown, and the map missed it.
        ("gen:rooms:2002-2002", 1),
    ],
)
def test_held_out_runs_that_failed_are_perfect(maze: str, seed: int) -> None:
    gains, config = PARAMETER_SETS["tuned-round2"]  # --gains tuned when these runs failed
    result = run_episode(resolve_mazes(maze)[0], seed, gains=gains, config=config)
    assert perfect(result), result


def test_weak_open_votes_do_not_make_a_side_clearly_open() -> None:
    """The border read 0.15 off by drift gives weak open votes: open, but not clear enough to arc onto."""
    m = MazeMap()
    for _ in range(3):
        m.vote((0, 0), 0, -1)
    assert m.side((0, 0), 0) == OPEN and not m.clearly_open((0, 0), 0)
    m.vote((1, 0), 2, -2)  # a clear opening, read from the cell on the other side
    assert m.clearly_open((0, 0), 0)


def test_no_long_arc_onto_a_border_voted_open() -> None:
    """Fresh held-out run of ``--gains tuned`` (racing-3700's values): a long arc turned onto the last
    column's border, voted open by side readings 0.15 off (weak votes); mid-arc no sensor faces an
    axis, so it collided and stayed stuck. Only a clearly open side may now be arced onto."""
    gains, config = PARAMETER_SETS["tuned"]
    result = run_episode(resolve_mazes("gen:sparse:4004-4004")[0], 0, gains=gains, config=config)
    assert perfect(result), result
