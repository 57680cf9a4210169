"""``python -m ciberrato_gym.bench_ir``: µs per robot-step of IR sensing, scalar, numpy batch, compiled.

For N robots at once (default N = 1 and 256) in one lab (default the RMI 2024/25 C4 lab), with
the four default IR sensors: (a) the scalar ``ir_distances``, one robot after the other; (b) the
numpy batch kernel ``BatchIR.distances``; (c) the compiled kernel ``FastIR.distances`` (the
``fast`` extra; for N = 1 also its scalar entry ``fast_ir_distances``). Poses are drawn once,
seeded: robots clear of every wall in the arena, random headings. Each method runs ``--repeats``
times in turn over the same poses (``--steps`` robot-steps each); the table gives min / median /
max µs per robot-step. For N = 1 the table also has the beacon line of sight of every beacon
(pymunk's segment query, and the compiled ``FastSight``). The compiled kernel is warmed up
first: its compile time, and the first call's time in a second process that loads the machine
code from numba's cache, are measured in fresh subprocesses with an empty cache directory
(``--no-compile-time`` skips them).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .bench_speed import spread
from .constants import ROBOT_RADIUS
from .formats import parse_lab
from .physics.batch_ir import BatchIR
from .physics.fast_beacon import fast_sight
from .physics.fast_ir import available, fast_ir, fast_ir_distances
from .physics.robot import default_ir_angles
from .physics.sensors import ir_distances
from .physics.world import World
from .resources import labs_dir

DEFAULT_LAB = "rmi-2425/C4-lab.xml"
DEFAULT_SIZES = (1, 256)
Pose = tuple[float, float, float]

# Run in a subprocess: import time of numba, then the first call (compiling, or loading the cache).
FIRST_CALL = """
import json, sys, time
start = time.perf_counter()
import numba
imported = time.perf_counter()
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics.fast_ir import fast_ir
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import labs_dir
world = World(parse_lab(labs_dir() / sys.argv[1]))
ready = time.perf_counter()
fast_ir(world).robot(3.0, 3.0, 0.0, (0.0, 1.0))
print(json.dumps({"import_numba_s": imported - start, "first_call_s": time.perf_counter() - ready}))
"""


def free_poses(world: World, n: int, seed: int) -> list[Pose]:
    """``n`` poses with the robot clear of every wall edge and outside every wall, seeded."""
    rng = np.random.default_rng(seed)
    lab, poses = world.lab, list[Pose]()
    while len(poses) < n:
        x, y = float(rng.uniform(0.0, lab.width)), float(rng.uniform(0.0, lab.height))
        if world.edge_distance(x, y, ROBOT_RADIUS) == math.inf and not world.inside_any_polygon(x, y):
            poses.append((x, y, float(rng.uniform(-math.pi, math.pi))))
    return poses


def _methods(world: World, n: int, angles: Sequence[float]) -> dict[str, Callable[[list[Pose]], object]]:
    """Each method by name: a function computing the distances of one batch of ``n`` poses."""

    def scalar(batch: list[Pose]) -> object:
        return [ir_distances(world, x, y, theta, angles) for x, y, theta in batch]

    methods: dict[str, Callable[[list[Pose]], object]] = {"scalar ir_distances": scalar}
    batch_kernel = BatchIR(world)
    methods["numpy BatchIR"] = lambda batch: batch_kernel.distances(batch, angles)
    if available():
        kernel = fast_ir(world)
        methods["numba FastIR"] = lambda batch: kernel.distances(batch, angles)
        if n == 1:
            methods["numba fast_ir_distances"] = lambda batch: fast_ir_distances(world, *batch[0], angles)
    if n == 1 and world.lab.beacons:  # beacon line of sight, every beacon of the lab
        filters = [(b.x, b.y, world.blocking_filter(b.height)) for b in world.lab.beacons]

        def sight(batch: list[Pose]) -> object:
            x, y, _ = batch[0]
            return [f is not None and world.segment_blocked((x, y), (bx, by), f) for bx, by, f in filters]

        methods["beacons: pymunk segment_blocked"] = sight
        if available():
            compiled = fast_sight(world)
            methods["beacons: numba FastSight"] = lambda batch: compiled.hidden(batch[0][0], batch[0][1])
    return methods


def _time(method: Callable[[list[Pose]], object], batches: list[list[Pose]]) -> tuple[float, float]:
    """Wall and CPU seconds of ``method`` over ``batches`` (CPU time: the share of a loaded machine
    this process got, which is steadier than the wall time there)."""
    wall, cpu = time.perf_counter(), time.process_time()
    for batch in batches:
        method(batch)
    return time.perf_counter() - wall, time.process_time() - cpu


def first_calls(lab: str) -> dict[str, Any]:
    """The compiled kernel's first call in a process: with an empty cache, then with that cache."""
    with tempfile.TemporaryDirectory(prefix="ciberrato-numba-cache-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        runs = []
        for _ in range(2):
            done = subprocess.run(
                [sys.executable, "-c", FIRST_CALL, lab], env=env, capture_output=True, text=True, timeout=600
            )
            if done.returncode:
                raise RuntimeError(f"the first-call subprocess failed: {done.stderr.strip().splitlines()[-1:]}")
            runs.append(json.loads(done.stdout))
    return {"compile": runs[0], "from_cache": runs[1]}


def run(lab: str, sizes: Sequence[int], steps: int, repeats: int, compile_time: bool) -> dict[str, Any]:
    """µs per robot-step of every method for every N, ``repeats`` times in turn."""
    world = World(parse_lab(labs_dir() / lab))
    angles = default_ir_angles()
    result: dict[str, Any] = {"lab": lab, "steps": steps, "repeats": repeats, "fast_available": available()}
    if compile_time and available():
        result["first_call"] = first_calls(lab)
    cases: dict[str, dict[str, Any]] = {}
    for n in sizes:
        poses = free_poses(world, max(n, steps), seed=n)
        batches = [poses[i : i + n] for i in range(0, max(n, steps) - n + 1, n)]
        robot_steps = n * len(batches)
        methods = _methods(world, n, angles)
        for method in methods.values():
            _time(method, batches)  # warm up: the compiled kernel, the vertex index's cell lists
        wall: dict[str, list[float]] = {name: [] for name in methods}
        cpu: dict[str, list[float]] = {name: [] for name in methods}
        for _ in range(repeats):
            for name, method in methods.items():
                seconds, cpu_seconds = _time(method, batches)
                wall[name].append(seconds / robot_steps * 1e6)
                cpu[name].append(cpu_seconds / robot_steps * 1e6)
        for name in methods:
            cases[f"N={n} {name}"] = {"wall": spread(wall[name]), "cpu": spread(cpu[name])}
    result["us_per_robot_step"] = cases
    result["load_average"] = [round(v, 2) for v in os.getloadavg()] if hasattr(os, "getloadavg") else None
    return result


def print_table(result: dict[str, Any]) -> None:
    lab, repeats = result["lab"], result["repeats"]
    print(f"IR sensing (and beacon sight), {lab}, 4 sensors; µs per robot-step, min / median / max of {repeats}")
    print(f"  {'':34s} {'wall time':>27s}   {'CPU time':>27s}")
    for name, clocks in result["us_per_robot_step"].items():
        wall, cpu = (" ".join(f"{s[k]:8.2f}" for k in ("min", "median", "max")) for s in clocks.values())
        print(f"  {name:34s} {wall}   {cpu}")
    if not result["fast_available"]:
        print("  (numba is not installed: no compiled kernel; pip install -e '.[fast]')")
    first = result.get("first_call")
    if first:
        c, w = first["compile"], first["from_cache"]
        print(f"  import numba {c['import_numba_s']:.2f} s; first call: compiling {c['first_call_s']:.2f} s,")
        print(f"  in a 2nd process, from numba's cache {w['first_call_s']:.2f} s (import {w['import_numba_s']:.2f} s)")
    print(f"  load average {result['load_average']}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ciberrato_gym.bench_ir", description=__doc__.split("\n\n")[0])
    ap.add_argument("--lab", default=DEFAULT_LAB, help=f"a lab under ciberrato_gym/mazes (default {DEFAULT_LAB})")
    ap.add_argument("--n", type=int, action="append", help="robots at once (repeatable; default 1 and 256)")
    ap.add_argument("--steps", type=int, default=2048, help="robot-steps per method per repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-compile-time", action="store_true", help="skip the compile and cache-load subprocesses")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    args = ap.parse_args(argv)
    sizes = args.n or list(DEFAULT_SIZES)
    if min(sizes) < 1 or args.steps < 1 or args.repeats < 1:
        ap.error("--n, --steps and --repeats must be at least 1")
    if not (labs_dir() / args.lab).is_file():
        ap.error(f"--lab: no lab {args.lab} under {labs_dir()}")
    result = run(args.lab, sizes, args.steps, args.repeats, not args.no_compile_time)
    if args.json:
        print(json.dumps(result))
    else:
        print_table(result)
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
