"""``python -m ciberrato_gym.bench_speed``: scalar steps/s of the CiberRato tasks next to CartPole-v1.

Every env is built with ``gym.make`` (the default wrappers, as a user gets it) in one process and
stepped with actions drawn from its action space in advance, so the policy costs nothing; an
episode end calls ``reset()`` inside the timed loop (resets included). The envs are measured in
turn, ``--repeats`` times, so machine noise spreads over all of them; each figure is given as
min / median / max over the repeats, and each ratio to CartPole is taken within one repeat.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym

import ciberrato_gym  # noqa: F401  (registers the envs)

CARTPOLE = "CartPole-v1"
DEFAULT_ENVS = ("CiberRato-v0", "CiberRato-C4-v0", "CiberRato-C1-2324-v0")


def draw_actions(env: gym.Env, steps: int, seed: int) -> list[Any]:
    """``steps`` actions sampled from the env's action space, seeded."""
    env.action_space.seed(seed)
    return [env.action_space.sample() for _ in range(steps)]


def steps_per_second(env: gym.Env, actions: Sequence[Any], seed: int) -> float:
    """Steps per second over ``actions``, resetting (inside the timing) at every episode end."""
    env.reset(seed=seed)
    step, reset = env.step, env.reset
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = step(action)
        if terminated or truncated:
            reset()
    return len(actions) / (time.perf_counter() - start)


def reset_ms(env: gym.Env, resets: int, seed: int) -> float:
    """Mean wall time of one seeded ``reset()``, milliseconds."""
    start = time.perf_counter()
    for k in range(resets):
        env.reset(seed=seed + k)
    return (time.perf_counter() - start) / resets * 1e3


def spread(values: Sequence[float]) -> dict[str, float]:
    """min / median / max of the repeats."""
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def run(
    env_ids: Sequence[str], steps: int, cartpole_steps: int, repeats: int, resets: int, fast: bool = False
) -> dict[str, Any]:
    """Measure every env ``repeats`` times, in turn; ratios are to the same repeat's CartPole.
    ``fast``: each CiberRato id also as ``gym.make(id, fast=True)`` (the compiled kernels), named ``id fast``."""
    made: dict[str, tuple[str, dict[str, Any]]] = {CARTPOLE: (CARTPOLE, {})}
    made.update({i: (i, {}) for i in env_ids})
    if fast:
        made.update({f"{i} fast": (i, {"fast": True}) for i in env_ids})
    ids = list(made)
    envs = {name: gym.make(env_id, **kwargs) for name, (env_id, kwargs) in made.items()}
    actions = {i: draw_actions(envs[i], cartpole_steps if i == CARTPOLE else steps, 1) for i in ids}
    rates: dict[str, list[float]] = {i: [] for i in ids}
    resets_ms: dict[str, list[float]] = {i: [] for i in ids}
    for r in range(repeats):
        for i in ids:
            rates[i].append(steps_per_second(envs[i], actions[i], seed=r))
            resets_ms[i].append(reset_ms(envs[i], resets, seed=1000 * r))
    for env in envs.values():
        env.close()
    result: dict[str, Any] = {"python": platform.python_version(), "machine": platform.machine(), "envs": {}}
    for i in ids:
        ratios = [a / b for a, b in zip(rates[i], rates[CARTPOLE])]
        result["envs"][i] = {"steps_per_s": spread(rates[i]), "ratio": spread(ratios), "reset_ms": spread(resets_ms[i])}
    return result


def _fmt(s: dict[str, float], form: str) -> str:
    return " / ".join(format(s[k], form) for k in ("min", "median", "max"))


def print_table(result: dict[str, Any], steps: int, cartpole_steps: int, repeats: int) -> None:
    """One line per env: steps/s, ratio to CartPole, reset time (each min / median / max)."""
    print(
        f"{repeats} repeats; {steps:,} steps per CiberRato env, {cartpole_steps:,} for {CARTPOLE}; min / median / max"
    )
    print(f"{'env':30} {'steps/s':>26} {'× CartPole':>22} {'reset ms':>24}")
    for env_id, r in result["envs"].items():
        rate, ratio, reset = _fmt(r["steps_per_s"], ",.0f"), _fmt(r["ratio"], ".3f"), _fmt(r["reset_ms"], ".3f")
        print(f"{env_id:30} {rate:>26} {ratio:>22} {reset:>24}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ciberrato_gym.bench_speed", description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", action="append", help=f"env id to measure (repeatable; default {', '.join(DEFAULT_ENVS)})")
    ap.add_argument("--steps", type=int, default=5_000, help="steps per CiberRato env per repeat")
    ap.add_argument("--cartpole-steps", type=int, default=50_000, help="steps of CartPole-v1 per repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--resets", type=int, default=20, help="timed resets per env per repeat")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--fast", action="store_true", help='also each env with fast=True (compiled kernels, extra "fast")')
    args = ap.parse_args(argv)
    for flag in ("steps", "cartpole_steps", "repeats", "resets"):
        if getattr(args, flag) < 1:
            ap.error(f"--{flag.replace('_', '-')} must be at least 1")
    env_ids = args.env or list(DEFAULT_ENVS)
    result = run(env_ids, args.steps, args.cartpole_steps, args.repeats, args.resets, args.fast)
    if args.json:
        print(json.dumps(result))
    else:
        print_table(result, args.steps, args.cartpole_steps, args.repeats)
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
