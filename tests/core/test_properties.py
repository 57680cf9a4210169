"""Properties over arbitrary command sequences (hypothesis): the wall clearance invariant of §4
and seeding. Distances are computed here with plain segment geometry, not with the World."""

from __future__ import annotations

import numpy as np
from conftest import make_sim, polygon_edges, segment_distance
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ciberrato_gym.formats import SimParams, parse_lab
from ciberrato_gym.physics import Action
from ciberrato_gym.resources import preset

LAB = parse_lab(preset("rmi-2425", "C4")[0])
START = (3.0, 11.0, 0.0)
NOISY = SimParams()  # the built-in defaults: every noise on (motors 1.5 %, IR 0.1, compass 2°, …)
EDGES = [e for wall in LAB.walls if not wall.is_line for e in polygon_edges(wall.corners)] + polygon_edges(LAB.border)

# Power commands, including values beyond ±0.15 that the simulator clips, each held a few cycles.
power = st.floats(-0.3, 0.3, allow_nan=False)
commands = st.lists(st.tuples(power, power, st.integers(1, 12)), min_size=1, max_size=25)
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def clearance(x: float, y: float) -> float:
    return min(segment_distance(x, y, a, b) for a, b in EDGES)


def run(commands_list, params, seed):
    """Poses and measures of every cycle of one robot driven by ``commands_list``."""
    sim = make_sim(LAB, [START], params, seed=seed, gps_offset=None)
    trajectory = []
    for left, right, cycles in commands_list:
        sim.queue_action(1, Action(left=left, right=right))
        for _ in range(cycles):
            sim.step()
            r, m = sim.robots[1], sim.measures(1)
            trajectory.append(((r.x, r.y, r.theta), m.ir, m.compass, m.beacons, m.ground, m.collision, sim.gps_offset))
    return trajectory


@PROPERTY
@given(commands=commands, noisy=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_committed_centre_stays_at_least_half_a_unit_from_every_wall_edge(commands, noisy, seed):
    params = NOISY if noisy else NOISY.without_noise()
    for (x, y, _), *_ in run(commands, params, seed):
        assert clearance(x, y) >= 0.5 - 1e-9


@PROPERTY
@given(commands=commands, seed=st.integers(0, 2**32 - 1))
def test_the_same_seed_gives_identical_runs(commands, seed):
    assert run(commands, NOISY, seed) == run(commands, NOISY, seed)


@PROPERTY
@given(commands=commands, seed=st.integers(0, 2**32 - 2))
def test_different_seeds_give_different_noisy_runs(commands, seed):
    commands = [(0.1, 0.1, 5), *commands]  # at least 5 cycles: equal IR noise draws become negligible
    a, b = run(commands, NOISY, seed), run(commands, NOISY, seed + 1)
    assert a != b
    # the IR noise alone (σ 0.1 on every sensor, every cycle) differs somewhere, as do the poses
    assert [row[0] for row in a] != [row[0] for row in b]
    assert not np.array_equal([row[1] for row in a], [row[1] for row in b])
