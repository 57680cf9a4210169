"""``ciberrato-gym bench --vector N …``: robot-steps/s of the native vector env next to CartPole-v1's.

For each N, the env's native vector env (``make_vec(..., vectorization_mode="vector_entry_point")``)
and Gymnasium's ``SyncVectorEnv`` of it, CartPole-v1's own vector env (its ``vector_entry_point``),
and the scalar env and scalar CartPole through ``gym.make``, all in one process and measured in
turn ``--repeats`` times, so machine noise spreads over all of them. Actions are drawn in advance
(uniformly from the action space: for C4 the Finish LED is on about every second step, so most
episodes last a few cycles and resets weigh a lot; ``--leds-off`` holds the LED channels off),
the vector envs autoreset and the scalar loops reset inside the timing. The resident set size
is read after each repeat (the first includes the warm-up's allocations): with a long
``--steps`` it shows whether memory stays flat.
"""

from __future__ import annotations

import gc
import os
import platform
import resource
import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym

from .bench_speed import CARTPOLE, draw_actions, spread, steps_per_second

CARTPOLE_FACTOR = 4  # CartPole is 10-20 times faster per step: more steps keep its timing above noise


def rss_mb() -> float:
    """This process's resident set size now, MB (Linux ``/proc``; elsewhere the peak so far)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * resource.getpagesize() / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10


def vector_actions(vec: gym.vector.VectorEnv, robot_steps: int, seed: int, leds_off: bool) -> list[Any]:
    """Batched actions for about ``robot_steps`` robot-steps (at least one vector step), seeded."""
    vec.action_space.seed(seed)
    actions = [vec.action_space.sample() for _ in range(max(1, robot_steps // vec.num_envs))]
    if leds_off and isinstance(vec.single_action_space, gym.spaces.Box):
        for a in actions:
            a[:, 2:] = -1.0
    return actions


def vector_robot_steps_per_second(vec: gym.vector.VectorEnv, actions: Sequence[Any], seed: int) -> float:
    """Robot-steps per second over ``actions`` (autoresets inside the timing)."""
    vec.reset(seed=seed)
    step = vec.step
    start = time.perf_counter()
    for action in actions:
        step(action)
    return len(actions) * vec.num_envs / (time.perf_counter() - start)


def _scalar_actions(env: gym.Env, steps: int, leds_off: bool) -> list[Any]:
    actions = draw_actions(env, steps, 1)
    if leds_off and isinstance(env.action_space, gym.spaces.Box):
        for a in actions:
            a[2:] = -1.0
    return actions


def _cases(
    env_id: str, sizes: Sequence[int], steps: int, leds_off: bool, fast: bool = False
) -> dict[str, Callable[[int], float]]:
    """Each measured configuration by name: a function of the repeat's seed giving robot-steps/s."""
    cases: dict[str, Callable[[int], float]] = {}

    def scalar(name: str, steps: int, label: str = "", **kwargs: Any) -> None:
        env = gym.make(name, **kwargs)
        actions = _scalar_actions(env, steps, leds_off)
        cases[f"{name} scalar{label}"] = lambda seed: steps_per_second(env, actions, seed)

    def vector(name: str, mode: str, n: int, steps: int, label: str = "", **kwargs: Any) -> None:
        vec = gym.make_vec(name, num_envs=n, vectorization_mode=mode, **kwargs)
        actions = vector_actions(vec, steps, 1, leds_off)
        cases[f"{name} {mode}{label} N={n}"] = lambda seed: vector_robot_steps_per_second(vec, actions, seed)

    scalar(CARTPOLE, steps * CARTPOLE_FACTOR)
    for n in sizes:
        vector(CARTPOLE, "vector_entry_point", n, steps * CARTPOLE_FACTOR)
    scalar(env_id, steps)
    if fast:
        scalar(env_id, steps, " fast", fast=True)
    for n in sizes:
        vector(env_id, "vector_entry_point", n, steps)
        if fast:
            vector(env_id, "vector_entry_point", n, steps, " fast", fast=True)
        vector(env_id, "sync", n, steps)
    return cases


def run(
    env_id: str, sizes: Sequence[int], steps: int, repeats: int, leds_off: bool = False, fast: bool = False
) -> dict[str, Any]:
    """Every configuration ``repeats`` times, in turn; ratios are to the same repeat's scalar env."""
    cases = _cases(env_id, sizes, steps, leds_off, fast)
    rates: dict[str, list[float]] = {name: [] for name in cases}
    rss = []  # after each repeat: the first one includes the warm-up's allocations
    for r in range(repeats):
        for name, measure in cases.items():
            rates[name].append(measure(r))
        gc.collect()
        rss.append(round(rss_mb(), 1))
    scalar = rates[f"{env_id} scalar"]
    return {
        "env": env_id,
        "sizes": list(sizes),
        "steps": steps,
        "repeats": repeats,
        "leds_off": leds_off,
        "rss_mb_after_repeat": rss,
        # The machine may be shared: its load during the run tells how far to trust the figures.
        "load_average": [round(v, 2) for v in os.getloadavg()] if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cases": {
            name: {
                "robot_steps_per_s": spread(values),
                "vs_scalar": spread([a / b for a, b in zip(values, scalar)]),
            }
            for name, values in rates.items()
        },
    }


def print_table(result: dict[str, Any]) -> None:
    def fmt(s: dict[str, float], form: str) -> str:
        return " / ".join(format(s[k], form) for k in ("min", "median", "max"))

    leds = ", LEDs off" if result["leds_off"] else ""
    print(
        f"{result['repeats']} repeats; {result['steps']:,} robot-steps per run ({CARTPOLE}: ×{CARTPOLE_FACTOR}){leds}; "
        f"min / median / max; × is to the same repeat's scalar {result['env']}"
    )
    print(f"{'configuration':48} {'robot-steps/s':>30} {'× scalar':>22}")
    for name, c in result["cases"].items():
        print(f"{name:48} {fmt(c['robot_steps_per_s'], ',.0f'):>30} {fmt(c['vs_scalar'], '.2f'):>22}")
    rss = result["rss_mb_after_repeat"]
    print(f"RSS after each repeat (MB): {', '.join(f'{v:.1f}' for v in rss)}")
    if result["load_average"] is not None:
        print(f"load average at the end (1, 5, 15 min): {', '.join(map(str, result['load_average']))}")


def check_sizes(sizes: Sequence[int]) -> list[int]:
    """``--vector`` sizes: each an integer >= 1 (one error line otherwise)."""
    bad = [n for n in sizes if n < 1]
    if bad:
        raise ValueError(f"--vector sizes must be at least 1, got {bad[0]}")
    return list(sizes)
