"""PPO over the whole search space (gains + structure) on the race's episodes, at the racing budget.

``python -m baselines.rl.sb3_race --budget 370 --episodes-per-step 3 --jobs 2 --seed S --out DIR``

RL's fair shot next to racing: the same 36-component vector (``baselines.rl.space``), the same
common training episodes (the first ``--episodes-per-step`` of the race drawn with ``--seed``),
the same perfection cost (reward = −mean cost / 1000), the same episode budget. Each env step
runs several episodes so one noisy maze does not decide a step's reward. The best logged step
(lowest mean cost) is the result; the policy's deterministic mean action is recorded too.
Writes ``DIR/steps.jsonl`` and ``DIR/best.json`` (readable by ``baselines.rl.evaluate``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ciberrato_gym.cli import keep_old_spelling
from ciberrato_gym.helptext import description
from ciberrato_gym.mazesets import short_name

from .episodes import Episode, Runner, training_mazes
from .evaluator import episode_cost
from .racing import race_episodes
from .space import DIM, params_to_dict, vector_to_params

PPO_KWARGS: dict[str, Any] = {"n_steps": 8, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.0, "gae_lambda": 1.0}
LOG_STD_INIT = -1.0
STEP_KEYS = ("vector", "params", "costs", "cost")  # first samples within about a third of the range around the hand set


class ParamTuningEnv(gym.Env):
    """A one-step bandit: the action is a search-space vector, the reward −mean cost/1000 on fixed episodes.

    **Action space** ``Box(-1, 1, (DIM,))`` (``baselines.rl.space``; ``HAND_VECTOR`` is the hand set);
    **observation** always ``[0]``; every episode ends after its one step; ``info`` holds the
    vector, the parameters and the episodes' costs. ``runner``: the episode function
    (``baselines.classical.run.run_episode`` by default).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, episodes: Sequence[Episode], runner: Runner | None = None) -> None:
        self.episodes = [(str(m), int(s)) for m, s in episodes]
        self.runner = runner
        self.action_space = spaces.Box(-1.0, 1.0, (DIM,), dtype=np.float32)
        self.observation_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        from baselines.classical.run import run_episode

        runner = self.runner or run_episode
        vector = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        gains, config = vector_to_params(vector)
        costs = [episode_cost(runner(m, s, gains, config=config)) for m, s in self.episodes]
        cost = statistics.fmean(costs)
        info = {"vector": vector.tolist(), "params": params_to_dict(gains, config), "costs": costs, "cost": cost}
        return np.zeros(1, dtype=np.float32), -cost / 1000.0, True, False, info


def run(out: Path, budget: int, per_step: int, seed: int, workers: int) -> dict[str, Any]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    torch.set_num_threads(1)
    episodes = race_episodes(seed, training_mazes("train"), per_step)
    make = partial(ParamTuningEnv, episodes)
    vec = SubprocVecEnv([make] * workers) if workers > 1 else DummyVecEnv([make])
    vec.seed(seed)
    steps_total, log = budget // per_step, out / "steps.jsonl"
    logged: list[dict[str, Any]] = []

    class LogSteps(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if len(logged) < steps_total and "cost" in info:
                    # the VecEnv adds its own keys (terminal_observation): keep the env's
                    logged.append({"index": len(logged), **{k: info[k] for k in STEP_KEYS}})
                    with log.open("a", encoding="utf-8") as f:
                        f.write(json.dumps(logged[-1]) + "\n")
            return len(logged) < steps_total

    kwargs = {**PPO_KWARGS, "batch_size": PPO_KWARGS["n_steps"] * workers}
    policy = {"net_arch": [64, 64], "log_std_init": LOG_STD_INIT}
    model = PPO("MlpPolicy", vec, seed=seed, device="cpu", verbose=0, policy_kwargs=policy, **kwargs)
    model.learn(total_timesteps=steps_total, callback=LogSteps())
    vec.close()
    mean_action, _ = model.predict(np.zeros(1, dtype=np.float32), deterministic=True)
    best = min(logged, key=lambda r: r["cost"])
    return {
        "method": "ppo-space",
        "gains": best["params"],
        "vector": best["vector"],
        "mean_cost": best["cost"],
        "step": best["index"],
        "policy_params": params_to_dict(*vector_to_params(np.clip(mean_action, -1, 1))),
        "budget": budget,
        "episodes_per_step": per_step,
        "steps": len(logged),
        "seed": seed,
        "train_episodes": [[short_name(m), s] for m, s in episodes],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.sb3_race", description=description(__doc__))
    parser.add_argument("--budget", type=int, default=370, help="C4 episodes in total (default 370)")
    parser.add_argument("--episodes-per-step", type=int, default=3, help="episodes per env step (default 3)")
    jobs = parser.add_argument("--jobs", dest="workers", type=int, default=2, metavar="N",
                               help="envs in subprocesses (default 2)")  # fmt: skip
    keep_old_spelling(parser, jobs)
    parser.add_argument("--seed", type=int, default=0, help="seed of the episodes and the learner (default 0)")
    parser.add_argument("-o", "--out", type=Path, required=True, help="run folder (required)")
    args = parser.parse_args(argv)
    if args.budget < args.episodes_per_step or args.episodes_per_step < 1:
        parser.error("--budget must cover at least one step of --episodes-per-step ≥ 1 episodes")
    args.out.mkdir(parents=True, exist_ok=True)
    if (args.out / "steps.jsonl").exists():
        parser.error(f"{args.out}: holds a run already (steps.jsonl); use a new --out")
    start = time.perf_counter()
    summary = run(args.out, args.budget, args.episodes_per_step, args.seed, args.workers)
    summary["wall_s"] = round(time.perf_counter() - start, 1)
    (args.out / "best.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    print(f"ppo-space: {summary['steps']} steps, best mean cost {summary['mean_cost']:.1f} at step {summary['step']}")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
