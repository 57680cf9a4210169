"""``ciberrato-gym bench``: env steps/s and reset time, the numbers of docs/performance.md.

Measures the ``CiberRato-v0`` env on the shipped RMI 2024/25 C4 lab with the official C4 noise
and the full C4 observation (4 IR, compass, 4 beacons, ground, collision), one process, actions
drawn uniformly in advance so the policy costs nothing. ``--profile`` adds where the time goes.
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
    ap.add_argument("--env", default=DEFAULT_ENV, help=f"registered env id to measure (default {DEFAULT_ENV})")
    ap.add_argument("--steps", type=int, default=50_000, help="random-action steps per run, >= 1 (default 50000)")
    ap.add_argument("--resets", type=int, default=500, help="reset() calls timed, >= 1 (default 500)")
    ap.add_argument("--repeats", type=int, default=3, help="report the best of this many step runs, >= 1 (default 3)")
    ap.add_argument("--profile", action="store_true", help="print the top functions by own time")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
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


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
