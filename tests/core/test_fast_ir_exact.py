"""The compiled IR kernel (``physics.fast_ir``, the ``fast`` extra) gives exactly what the scalar
rule gives (spec §5.2: three cone rays through pymunk, then the cone's vertices), bit for bit, and
what the numpy batch kernel gives: many poses in every shipped official lab, the named seed
mazes and some generated ones, near walls and corners, touching a wall, in the open, outside the
arena, at non-finite poses, and for arbitrary floats (seeded hypothesis). Skipped without numba.
"""

from __future__ import annotations

import gc
import math
import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("numba")

from ciberrato_gym.constants import ROBOT_RADIUS  # noqa: E402
from ciberrato_gym.formats import parse_lab  # noqa: E402
from ciberrato_gym.physics.batch_ir import BatchIR  # noqa: E402
from ciberrato_gym.physics.fast_ir import available, fast_ir, fast_ir_distances  # noqa: E402
from ciberrato_gym.physics.robot import default_ir_angles  # noqa: E402
from ciberrato_gym.physics.sensors import ir_distances  # noqa: E402
from ciberrato_gym.physics.world import World  # noqa: E402
from ciberrato_gym.resources import labs_dir, official_challenges  # noqa: E402

GENERATED = [f"generated/gen-{i}-lab.xml" for i in (1000, 1007, 1019)]
LABS = (
    sorted({c.lab for c in official_challenges().values()} | {f"seed-c4/C4_maze_{i}.xml" for i in range(1, 5)})
    + GENERATED
)
POSES_PER_LAB = 1000
C4 = "rmi-2425/C4-lab.xml"


@cache
def _world(lab: str) -> World:
    return World(parse_lab(labs_dir() / lab))


def _edges(world: World) -> np.ndarray:
    """Every wall edge as a row (ax, ay, bx, by)."""
    kernel = fast_ir(world)
    return np.stack([kernel._ax[:-1], kernel._ay[:-1], kernel._bx[:-1], kernel._by[:-1]], axis=1)


def _sample(world: World, rng: np.random.Generator, n: int) -> list[tuple[float, float, float]]:
    """A quarter each: anywhere in the arena (and 0.5 beyond it); beside a wall edge, the robot's
    centre within a few radii of it (a sensor on or next to the edge's line); within 0.3 of a
    corner; and touching a corner (the centre one radius from it, facing it or not)."""
    lab, edges, corners = world.lab, _edges(world), world.vertices
    poses = []
    for i in range(n):
        theta = float(rng.uniform(-math.pi, math.pi))
        kind = i % 4
        if kind == 0:
            x, y = rng.uniform(-0.5, lab.width + 0.5), rng.uniform(-0.5, lab.height + 0.5)
        elif kind == 1:
            ax, ay, bx, by = edges[rng.integers(len(edges))]
            u, gap = rng.uniform(0.0, 1.0), rng.choice([ROBOT_RADIUS, 2 * ROBOT_RADIUS]) * rng.uniform(0.5, 1.5)
            length = math.hypot(bx - ax, by - ay) or 1.0
            x = ax + u * (bx - ax) - gap * (by - ay) / length
            y = ay + u * (by - ay) + gap * (bx - ax) / length
        elif kind == 2:
            cx, cy = corners[rng.integers(len(corners))]
            x, y = cx + rng.uniform(-0.3, 0.3), cy + rng.uniform(-0.3, 0.3)
        else:
            cx, cy = corners[rng.integers(len(corners))]
            facing = theta + rng.choice([0.0, math.pi / 3, -math.pi / 3, math.pi])
            x, y = cx - ROBOT_RADIUS * math.cos(facing), cy - ROBOT_RADIUS * math.sin(facing)
        poses.append((float(x), float(y), theta))
    return poses


def _bits(rows: list[list[float]]) -> list[list[str]]:
    """repr tells -0.0 from 0.0 and NaN from NaN-unequal: equality of these is bit equality."""
    return [[repr(v) for v in row] for row in rows]


def test_the_kernel_is_available_here() -> None:
    assert available()


@pytest.mark.parametrize("lab", LABS)
def test_compiled_distances_are_the_scalar_and_batch_ones(lab: str) -> None:
    world = _world(lab)
    angles = default_ir_angles()
    poses = _sample(world, np.random.default_rng([23, len(lab), sum(map(ord, lab))]), POSES_PER_LAB)
    want = [ir_distances(world, x, y, theta, angles) for x, y, theta in poses]
    kernel = fast_ir(world)
    assert _bits(kernel.distances(poses, angles)) == _bits(want)
    assert _bits([kernel.robot(x, y, theta, angles) for x, y, theta in poses]) == _bits(want)
    assert _bits(BatchIR(world).distances(poses, angles)) == _bits(want)


def test_odd_poses_mountings_and_other_robots() -> None:
    world = _world(C4)
    angles = tuple(math.radians(a) for a in (0.0, 30.0, -30.0, 90.0, -90.0, 180.0, 45.0, 1e-9))
    poses = [
        (math.nan, 3.0, 0.0),
        (math.inf, 1.0, 0.5),
        (1.0, -math.inf, 0.5),
        (2.0, 2.0, math.nan),
        (-50.0, -50.0, 1.0),
        (1.5, 1.5, 0.25),
        (3.0, 3.0, 7.0),
        (3.0, 3.0, -1e6),
        (1e300, 1.0, 0.0),
    ]
    want = [ir_distances(world, x, y, theta, angles) for x, y, theta in poses]
    assert _bits(fast_ir(world).distances(poses, angles)) == _bits(want)
    assert _bits(fast_ir(world).distances([list(p) for p in poses], list(angles))) == _bits(want)
    assert fast_ir(world).distances([], angles) == []
    assert fast_ir(world).distances(poses[:2], ()) == [[], []]
    assert fast_ir_distances(world, 3.0, 3.0, 0.0, ()) == []
    others = [(3.5, 3.0), (2.0, 2.5)]
    assert fast_ir_distances(world, 3.0, 3.0, 0.2, angles, others) == ir_distances(world, 3.0, 3.0, 0.2, angles, others)


# Arbitrary floats in and around the arena, and arbitrary mounting angles (the C4 lab is 28 × 14).
coords = st.floats(min_value=-3.0, max_value=31.0, allow_nan=False)
headings = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False)


@settings(max_examples=300, derandomize=True, deadline=None)
@given(st.lists(st.tuples(coords, coords, headings), min_size=1, max_size=40), st.lists(headings, max_size=6))
def test_arbitrary_poses(poses: list[tuple[float, float, float]], angles: list[float]) -> None:
    world = _world(C4)
    want = [ir_distances(world, x, y, theta, angles) for x, y, theta in poses]
    assert _bits(fast_ir(world).distances(poses, angles)) == _bits(want)


def test_a_robot_that_moves_little_between_cycles() -> None:
    """A trajectory's consecutive poses differ in the last bits: each gets the scalar answer."""
    world = _world(C4)
    angles = default_ir_angles()
    x, y, theta = 1.0, 7.0, 0.0
    poses = []
    for k in range(2000):
        theta += 1e-3 * math.sin(k / 50.0)
        x, y = x + 0.01 * math.cos(theta), y + 0.01 * math.sin(theta)
        poses.append((x, y, theta))
        poses.append((math.nextafter(x, math.inf), y, math.nextafter(theta, -math.inf)))
    want = [ir_distances(world, px, py, pt, angles) for px, py, pt in poses]
    assert _bits([fast_ir_distances(world, px, py, pt, angles) for px, py, pt in poses]) == _bits(want)


# In a fresh process with an empty cache (numba does not disassemble code it loaded from its cache):
# compile both functions and print whether their machine code holds an FMA instruction.
FRESH_COMPILE = """
import numba
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics import fast_kernels as k
from ciberrato_gym.physics.fast_ir import fast_ir
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import labs_dir
f = fast_ir(World(parse_lab(labs_dir() / "rmi-2425/C4-lab.xml")))
f.robot(3.0, 3.0, 0.0, (0.0, 1.0))
f.distances([(3.0, 3.0, 0.0)], (0.0, 1.0))
geom, grid, edges, vertices, counts, all_edges, all_vertices = f._tables
k.cone_rays(3.1, 3.0, 1.0, 0.0, 0.0, geom, all_edges, 3)
k.vertex_rule(3.1, 3.0, 1.0, 0.0, 1.0, 0.5, all_vertices, 3)
k.cone_distance(3.1, 3.0, 1.0, 0.0, 0.0, f._tables)
k.sensor(3.0, 3.0, 0.0, 1.0, 0.5)
from ciberrato_gym.physics.fast_beacon import fast_sight
sight = fast_sight(f.world)
sight.hidden(3.0, 3.0)
sight.blocked([(3.0, 3.0)])
for name in sorted(vars(k)):
    function = getattr(k, name)
    if isinstance(function, numba.core.registry.CPUDispatcher):
        fused = any("fma" in asm.lower() for asm in function.inspect_asm().values())
        print(name, bool(function.signatures), bool(function.targetoptions.get("fastmath")), fused)
"""


def test_no_fused_multiply_add_in_the_machine_code(tmp_path: Path) -> None:
    """fastmath stays off: LLVM may not contract a·b + c into one FMA (rounded once, not twice)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run(
        [sys.executable, "-c", FRESH_COMPILE], env=env, capture_output=True, text=True, timeout=600, check=True
    )
    compiled = {name: rest for name, *rest in (line.split() for line in done.stdout.splitlines())}
    names = {"cone_distance", "cone_rays", "robot", "robots", "sensor", "vertex_rule", "sight", "sights", "cos_sin"}
    # _first_hit is inlined (numba IR) into cone_rays: no machine code of its own
    assert compiled == {name: ["True", "False", "False"] for name in names} | {
        "_first_hit": ["False", "False", "False"]
    }


def test_a_platform_whose_compiled_trig_differs_is_refused_in_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    from ciberrato_gym.errors import describe
    from ciberrato_gym.physics import fast_ir as module

    monkeypatch.setattr(module, "_trig_agrees", lambda: False)
    assert not module.available()
    with pytest.raises(ImportError) as raised:
        module.FastIR(_world(C4))
    assert describe(raised.value) == module.TRIG_HINT


def test_worlds_of_one_lab_share_one_kernel() -> None:
    """N sub-envs build N World objects of one lab: one kernel serves them (and answers alike)."""
    path = labs_dir() / "rmi-2122/C4-lab.xml"
    first, second = World(parse_lab(path)), World(parse_lab(path))
    assert fast_ir(first) is fast_ir(second) is fast_ir(first)
    assert fast_ir(first) is not fast_ir(_world(C4))
    angles = default_ir_angles()
    assert fast_ir_distances(second, 2.0, 2.0, 0.3, angles) == ir_distances(second, 2.0, 2.0, 0.3, angles)
    key = id(second)  # the kernel keeps the world it was built from (first); second can go
    del second
    gc.collect()
    assert key not in fast_ir._by_world  # a collected world's entry goes with it
