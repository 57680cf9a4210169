"""``ciberrato-gym rollout``: run one episode on a maze and report what happened.

The default job of the README: the classical C4 agent (``baselines.classical``) in the
``CiberRato-C4-v0`` task (shipped RMI 2024/25 C4 lab, official noise), printing cycles,
collisions and the official map and path scores of the files it hands in, and optionally
saving a picture of the trajectory. ``--policy wander`` is a tiny reactive IR policy that
needs nothing but the package (it hands in nothing, so it scores 0).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym.errors import IMAGE_SUFFIXES, check_output_path


class WanderPolicy:
    """Drive forward, turn away from the nearer side wall; a smoke-test policy, not a solver."""

    ir_angles = (0.0, 60.0, -60.0, 180.0)

    def reset(self, seed: int | None = None, n_targets: int | None = None) -> None:
        pass

    def map_text(self) -> str | None:
        return None

    def path_text(self) -> str | None:
        return None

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
    check_output_path(args.png, "--png", IMAGE_SUFFIXES)  # before the episode, not after it
    try:
        policy = make_policy(args.policy)
    except ImportError as err:
        print(f"the classical baseline is not available ({err}); use --policy wander", file=sys.stderr)
        return 2
    env = gym.make(
        "ciberrato_gym:CiberRato-C4-v0",
        lab=args.lab,
        grid=args.grid,
        params=args.param,
        ir_angles=policy.ir_angles,
        render_mode="rgb_array" if args.png else None,
    )
    task = env.unwrapped
    obs, info = env.reset(seed=args.seed)
    policy.reset(seed=args.seed, n_targets=info["n_beacons"])
    begin = time.perf_counter()
    terminated = truncated = False
    while not (terminated or truncated):
        action = policy.act(obs)
        if action[2] > 0 or info["time"] + 1 >= task.params.sim_time:
            # The files an agent writes when it finishes (or runs out of time) are what the
            # official graders score; hand them to the task so it scores them on this step.
            task.submit(map_text=policy.map_text(), path_text=policy.path_text())
        obs, _, terminated, truncated, info = env.step(action)
    wall = time.perf_counter() - begin
    official = info["official"]
    status = "finished (Finish sent)" if terminated else "ran out of time (SimTime)"
    print(f"lab {task.lab.name!r}, policy {args.policy}, seed {args.seed}")
    print(f"{status} after {info['time']} cycles, {info['collisions']} collisions, {wall:.2f} s wall")
    print(f"map score {official['map_score']:g} / {official['map_max']:g}, path score {official['path_score']:g} / 1")
    if args.png:
        from PIL import Image

        Image.fromarray(env.render()).save(args.png)
        print(f"trajectory picture: {args.png}")
    env.close()
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
