"""A lazy noise block draws the same stream as the eager one (one seeded Generator, a fixed
number of draws per robot per cycle): whatever the cycle at which another consumer of the
Generator appears, every value each of them is given is the eager rule's."""

from __future__ import annotations

import numpy as np
import pytest

from ciberrato_gym.constants import LINE_SENSOR_ELEMENTS
from ciberrato_gym.physics.simulator import _BLOCK, _Noise

N_NORMAL = 14


def _run(lazy: bool, switch_at: int, cycles: int) -> tuple[list[object], list[object]]:
    """Robot A from cycle 0, robot B from ``switch_at`` on (A turns eager first); both streams."""
    rng = np.random.default_rng(2024)
    a = _Noise(rng, N_NORMAL, lazy)
    b: _Noise | None = None
    got_a, got_b = [], []
    for t in range(cycles):
        if t == switch_at:
            a.eager()
            b = _Noise(rng, N_NORMAL)
        z, u = a.next()
        got_a.append((z, u if not lazy or t >= switch_at else None))
        if b is not None:
            got_b.append(b.next())
    return got_a, got_b


def _block_rule(cycles: int) -> list[tuple[list[float], list[float]]]:
    """A lone robot's draws by the rule itself: per block, its normals then its uniforms."""
    rng = np.random.default_rng(2024)
    rows: list[tuple[list[float], list[float]]] = []
    while len(rows) < cycles:
        z = rng.standard_normal((_BLOCK, N_NORMAL)).tolist()
        u = rng.random((_BLOCK, LINE_SENSOR_ELEMENTS)).tolist()
        rows += zip(z, u)
    return rows[:cycles]


@pytest.mark.parametrize("lazy", [False, True])
def test_a_lone_robot_draws_whole_blocks(lazy: bool) -> None:
    """Whatever the chunks the rows are converted in, a lone robot's rows are the blocks' rows."""
    cycles = 2 * _BLOCK + 40
    rule = _block_rule(cycles)
    got, _ = _run(lazy, 10**9, cycles)
    assert [z for z, _ in got] == [z for z, _ in rule]
    if not lazy:  # a lazy robot never reads its uniforms
        assert [u for _, u in got] == [u for _, u in rule]


# A second consumer at every row of the first block and its neighbours (every chunk edge), then later.
@pytest.mark.parametrize("switch_at", [*range(_BLOCK + 2), 2 * _BLOCK - 1, 2 * _BLOCK + 7, 10**9])
def test_lazy_blocks_draw_the_eager_stream(switch_at: int) -> None:
    cycles = min(switch_at, 2 * _BLOCK) + _BLOCK + 20
    eager_a, eager_b = _run(False, switch_at, cycles)
    lazy_a, lazy_b = _run(True, switch_at, cycles)
    for t, ((z_lazy, u_lazy), (z_eager, u_eager)) in enumerate(zip(lazy_a, eager_a)):
        assert z_lazy == z_eager, t
        if u_lazy is not None:  # once eager, the uniforms are the eager ones too
            assert u_lazy == u_eager, t
    assert lazy_b == eager_b


def test_a_second_robot_in_a_simulator_draws_what_it_drew_before() -> None:
    """Through the Simulator: registering a second robot late leaves both robots' noise as the eager rule's."""
    from ciberrato_gym.envs.ciberrato_env import load_grid, load_lab, load_params
    from ciberrato_gym.formats.grid import Grid, Position
    from ciberrato_gym.physics.simulator import Simulator

    lab, grid, params = load_lab(None), load_grid(None), load_params(None)
    p0 = grid.positions[0]
    grid = Grid((p0, Position(p0.x + 2.0, p0.y, 90.0)))

    def readings(line_sensor: bool) -> list[object]:
        # A line sensor reads the uniforms, so its robots draw eager blocks; without, lazy ones.
        sim = Simulator(lab, grid, params, seed=5, line_sensor=line_sensor)
        sim.add_robot("a", 1)
        assert sim._noise[1].lazy is not line_sensor
        sim.start()
        out = []
        for t in range(_BLOCK + 40):
            if t == _BLOCK + 3:
                sim.stop()
                sim.add_robot("b", 2)
                sim.start()
            sim.step()
            out += [(sim.robots[r].ir, sim.robots[r].compass, sim.robots[r].beacons) for r in sorted(sim.robots)]
        return out

    assert readings(False) == readings(True)
