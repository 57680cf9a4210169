"""``ciberrato-gym rollout``: run one episode on a maze and report what happened.

The default job of the README: the classical C4 agent (``baselines.classical``) on the shipped
RMI 2024/25 C4 lab with the official noise, printing cycles, collisions and official scores,
and optionally saving a picture of the trajectory. ``--policy wander`` is a tiny reactive
IR policy that needs nothing but the package.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import ciberrato_gym  # noqa: F401  (registers the envs)


class WanderPolicy:
    """Drive forward, turn away from the nearer side wall; a smoke-test policy, not a solver."""

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs: dict) -> np.ndarray:
        front, left, right = (float(v) for v in obs["ir"][:3])
        if front > 1.5:  # closer than ~0.7 units ahead: spin towards the more open side
            turn = 1.0 if right > left else -1.0
            return np.array([-0.5 * turn, 0.5 * turn, 0.0], dtype=np.float32)
        steer = float(np.clip(0.3 * (right - left), -0.4, 0.4))
        return np.array([0.8 + steer, 0.8 - steer, 0.0], dtype=np.float32)


def make_policy(name: str):
    if name == "wander":
        return WanderPolicy()
    from baselines.classical.agent import ClassicalAgent  # the optional classical baseline

    return ClassicalAgent()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ciberrato-gym rollout", description=__doc__.split("\n\n")[0])
    ap.add_argument("--lab", type=Path, help="lab file (default: shipped RMI 2024/25 C4)")
    ap.add_argument("--grid", type=Path, help="grid file (default: shipped RMI 2024/25 C4)")
    ap.add_argument("--param", type=Path, help="parameters file (default: shipped RMI 2024/25 C4)")
    ap.add_argument("--policy", choices=("classical", "wander"), default="classical")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--png", type=Path, help="save the final frame (trajectory, walls, robot) here")
    args = ap.parse_args(argv)
    try:
        policy = make_policy(args.policy)
    except ImportError as err:
        print(f"the classical baseline is not available ({err}); use --policy wander", file=sys.stderr)
        return 2
    env = gym.make(
        "ciberrato_gym:CiberRato-v0",
        lab=args.lab,
        grid=args.grid,
        params=args.param,
        leds=("end",),
        render_mode="rgb_array" if args.png else None,
    )
    obs, info = env.reset(seed=args.seed)
    policy.reset(args.seed)
    start = time.perf_counter()
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
    wall = time.perf_counter() - start
    status = "finished (Finish sent)" if terminated else "ran out of time (SimTime)"
    print(f"lab {env.unwrapped.lab.name!r}, policy {args.policy}, seed {args.seed}")
    print(f"{status} after {info['time']} cycles, {info['collisions']} collisions, {wall:.2f} s wall")
    report = getattr(policy, "report", None)
    if callable(report):
        print(report(env.unwrapped))
    if args.png:
        from PIL import Image

        Image.fromarray(env.render()).save(args.png)
        print(f"trajectory picture: {args.png}")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
