"""``ciberrato-gym bench``: env steps/s and reset time, the numbers of docs/performance.md.

Measures the ``CiberRato-v0`` env on the shipped RMI 2024/25 C4 lab with the official C4 noise
and the full C4 observation (4 IR, compass, 4 beacons, ground, collision), one process, actions
drawn uniformly in advance so the policy costs nothing. ``--profile`` adds where the time goes.
``--vector N …`` measures robot-steps/s of the native vector env (default env ``CiberRato-C4-v0``)
at each N next to CartPole-v1's, SyncVectorEnv's and the scalar env's, min / median / max of
``--repeats`` (:mod:`ciberrato_gym.bench_vector`).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import platform
import pstats
import time

import gymnasium as gym
import numpy as np

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym.helptext import at_least, description
from ciberrato_gym.rollout import env_id

DEFAULT_ENV = "ciberrato_gym:CiberRato-v0"
DEFAULT_VECTOR_ENV = "ciberrato_gym:CiberRato-C4-v0"
VECTOR_STEPS = 5_000  # robot-steps per run and configuration in --vector mode


def measure_steps(env: gym.Env, steps: int, seed: int) -> float:
    """Steps per second over ``steps`` random actions, resetting at episode ends."""
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, *env.action_space.shape)).astype(np.float32)  # type: ignore[misc]
    env.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def measure_reset(env: gym.Env, resets: int) -> float:
    """Mean wall time of ``reset()`` in milliseconds."""
    start = time.perf_counter()
    for k in range(resets):
        env.reset(seed=k)
    return (time.perf_counter() - start) / resets * 1e3


def measure_make(env_id: str, repeats: int = 5) -> float:
    """Mean wall time of ``gym.make`` (parsing the XML and building the pymunk world), ms."""
    start = time.perf_counter()
    for _ in range(repeats):
        gym.make(env_id).close()
    return (time.perf_counter() - start) / repeats * 1e3


def profile_steps(env: gym.Env, steps: int) -> str:
    profiler = cProfile.Profile()
    profiler.enable()
    measure_steps(env, steps, 1)
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(12)
    return out.getvalue()


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ciberrato-gym bench", description=description(__doc__))
    ap.add_argument(
        "--env", help=f"registered env id to measure (default {DEFAULT_ENV}; with --vector {DEFAULT_VECTOR_ENV})"
    )
    ap.add_argument(
        "--steps",
        type=int,
        help=f"random-action steps per run, >= 1 (default 50000; with --vector robot-steps, default {VECTOR_STEPS})",
    )
    ap.add_argument("--resets", type=int, default=500, help="reset() calls timed, >= 1 (default 500)")
    ap.add_argument("--repeats", type=int, default=3, help="report the best of this many step runs, >= 1 (default 3)")
    ap.add_argument("--profile", action="store_true", help="print the top functions by own time")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    ap.add_argument(
        "--vector",
        type=int,
        nargs="+",
        metavar="N",
        help="measure the native vector env with N robots (several N: each), next to CartPole-v1's",
    )
    ap.add_argument("--leds-off", action="store_true", help="with --vector: hold the LED (Finish) channels off")
    ap.add_argument(
        "--fast", action="store_true", help='with --vector: also the compiled kernels (numba, extra "fast")'
    )
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.vector is not None:
        return _main_vector(args)
    args.steps = 50_000 if args.steps is None else args.steps
    args.env = args.env or DEFAULT_ENV
    for flag in ("steps", "resets", "repeats"):  # 0 would print a rate of 0, a negative count a numpy error
        at_least(f"--{flag}", getattr(args, flag), 1)
    args.env = env_id(args.env)  # an unknown id is one error line, not gymnasium's traceback
    env = gym.make(args.env).unwrapped  # no wrappers: measure the simulator, not the checkers
    rates = [measure_steps(env, args.steps, seed) for seed in range(args.repeats)]
    result = {
        "env": args.env,
        "observation": sorted(env.observation_space.spaces),  # type: ignore[attr-defined]
        "steps_per_s": round(max(rates)),
        "steps_per_s_runs": [round(r) for r in rates],
        "reset_ms": round(measure_reset(env, args.resets), 4),
        "make_ms": round(measure_make(args.env), 2),
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"env            {result['env']}  (observation keys: {', '.join(result['observation'])})")
        print(f"steps/s        {result['steps_per_s']:,}  (best of {args.repeats} × {args.steps:,}; runs {rates})")
        print(f"reset          {result['reset_ms']:.3f} ms")
        print(f"gym.make       {result['make_ms']:.1f} ms")
    if args.profile:
        print(profile_steps(env, min(args.steps, 20_000)))
    return 0


def _main_vector(args: argparse.Namespace) -> int:
    from ciberrato_gym import bench_vector

    sizes = bench_vector.check_sizes(args.vector)
    steps = at_least("--steps", VECTOR_STEPS if args.steps is None else args.steps, 1)
    at_least("--repeats", args.repeats, 1)
    name = env_id(args.env or DEFAULT_VECTOR_ENV).split(":", 1)[1]
    if args.fast:
        from ciberrato_gym.physics import fast_ir

        fast_ir.require()  # one line naming the extra when numba is missing (before any measuring)
    result = bench_vector.run(name, sizes, steps, args.repeats, args.leds_off, fast=args.fast)
    if args.json:
        print(json.dumps(result))
    else:
        bench_vector.print_table(result)
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
