"""PPO learns a C1 driving policy from the env's own reward (the live score), on the native vector env.

``python -m baselines.rl.ppo_policy --id CiberRato-C1-v0 --steps N --envs K --seed S --out DIR``

The env is the registered task as it is (official noise, SimTime 5000, reward = the live
score's change), batched by ``gymnasium.make_vec`` and handed to stable-baselines3 through
:class:`~baselines.rl.sb3_vec.GymnasiumVecEnv`. The policy sees the IR sensors, the collision
bit and, in the line labs, the 7 line bits (no compass or GPS in C1), normalised by
``VecNormalize`` and stacked over the last ``--stack`` cycles (the motors' inertia and the
line's last position are not in one reading). Writes ``DIR/curve.csv`` (one row per finished
training episode: env steps, wall seconds, return, laps, live score), ``DIR/rollouts.csv`` (the
mean reward per cycle of each rollout, times SimTime), ``DIR/model.zip`` and
``DIR/vecnormalize.pkl`` (the policy = both), then evaluates the saved policy (deterministic
actions) and the task's baseline (``classical``, or ``line`` in the line labs) on the same
``--eval-episodes`` seeds and writes ``DIR/result.json``; ``--plot`` draws the curve.
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecFrameStack, VecMonitor, VecNormalize
from tqdm import tqdm

import ciberrato_gym
from ciberrato_gym.helptext import at_least, description
from ciberrato_gym.policies import env_kwargs, load_factory, make_policy
from ciberrato_gym.rollout import env_id as full_id
from ciberrato_gym.rollout import run_episode

MODEL, NORMALISER, CURVE, ROLLOUTS, RESULT = "model.zip", "vecnormalize.pkl", "curve.csv", "rollouts.csv", "result.json"
OBS_KEYS = ("ir", "collision", "line")  # ground (target sensor) carries nothing in C1
CURVE_FIELDS = ("env_steps", "wall_s", "env", "return", "laps", "score", "collisions")
PPO_KWARGS: dict[str, Any] = {
    "n_steps": 256,
    "batch_size": 1024,
    "n_epochs": 10,
    "learning_rate": 3e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "ent_coef": 0.0,
    "clip_range": 0.2,
}
# A std of e^-0.5 ≈ 0.6 on actions in [-1, 1]: exploratory, but not saturating the motors half the time.
POLICY_KWARGS: dict[str, Any] = {"net_arch": [64, 64], "log_std_init": -0.5}


def make_env(env_id: str, num_envs: int, seed: int) -> VecEnv:
    """The registered task batched natively, as an SB3 ``VecEnv`` with episode stats, seeded ``seed + i``."""
    venv = gym.make_vec(full_id(env_id), num_envs=num_envs, vectorization_mode="vector_entry_point")
    keys = [k for k in OBS_KEYS if k in venv.single_observation_space.spaces]  # type: ignore[attr-defined]
    from .sb3_vec import GymnasiumVecEnv

    env = VecMonitor(GymnasiumVecEnv(venv, keys))
    env.seed(seed)
    return env


def policy_env(env: VecEnv, stack: int, normaliser: Path | None = None) -> VecEnv:
    """``env`` normalised (fresh, or loaded from ``normaliser`` frozen for evaluation) and frame-stacked."""
    if normaliser is None:
        norm = VecNormalize(env, gamma=PPO_KWARGS["gamma"])
    else:
        norm = VecNormalize.load(str(normaliser), env)
        norm.training, norm.norm_reward = False, False
    return VecFrameStack(norm, stack) if stack > 1 else norm


class CurveLog(BaseCallback):
    """Log each finished episode and each rollout's reward rate; a progress bar; stop at the wall budget."""

    def __init__(self, out: Path, total: int, sim_time: int, minutes: float | None) -> None:
        super().__init__()
        self.out, self.sim_time = out, sim_time
        self.deadline = None if minutes is None else time.monotonic() + 60 * minutes
        self.begin = time.monotonic()
        self.bar = tqdm(total=total, unit="step", desc="ppo", mininterval=5)
        self.curve = (out / CURVE).open("w", newline="")
        self.rows = csv.writer(self.curve)
        self.rows.writerow(CURVE_FIELDS)
        self.rollouts = (out / ROLLOUTS).open("w", newline="")
        self.rollout_rows = csv.writer(self.rollouts)
        self.rollout_rows.writerow(("env_steps", "wall_s", "reward_per_cycle", "score_per_episode_rate"))
        self.raw_sum, self.raw_n, self.last_return = 0.0, 0, float("nan")
        self.stopped = False  # by the wall budget
        self.stats: tuple[Any, Any] | None = None  # the normaliser's statistics when the rollout began

    def _on_rollout_start(self) -> None:
        norm = self.model.get_vec_normalize_env()
        if norm is not None:
            self.stats = (copy.deepcopy(norm.obs_rms), copy.deepcopy(norm.ret_rms))

    def restore_stats(self, norm: VecNormalize) -> None:
        """Undo the cut-short rollout's updates, so the saved normaliser is that of the learned rollouts."""
        if self.stopped and self.stats is not None:
            norm.obs_rms, norm.ret_rms = self.stats

    def _on_step(self) -> bool:
        norm = self.model.get_vec_normalize_env()
        raw = norm.get_original_reward() if norm is not None else self.locals["rewards"]
        self.raw_sum, self.raw_n = self.raw_sum + float(np.sum(raw)), self.raw_n + len(raw)
        wall = time.monotonic() - self.begin
        for i, info in enumerate(self.locals["infos"]):
            if "episode" in info:
                official = info.get("official", {})
                self.last_return = float(info["episode"]["r"])
                row = (self.num_timesteps, f"{wall:.1f}", i, f"{self.last_return:g}", official.get("laps", ""),
                       official.get("score", ""), official.get("collisions", ""))  # fmt: skip
                self.rows.writerow(row)
                self.curve.flush()
        self.bar.update(len(self.locals["infos"]))
        self.stopped = self.deadline is not None and time.monotonic() >= self.deadline
        return not self.stopped

    def _on_rollout_end(self) -> None:
        rate = self.raw_sum / max(self.raw_n, 1)
        wall = time.monotonic() - self.begin
        self.rollout_rows.writerow((self.num_timesteps, f"{wall:.1f}", f"{rate:.4f}", f"{rate * self.sim_time:.1f}"))
        self.rollouts.flush()
        self.bar.set_postfix(score_rate=f"{rate * self.sim_time:.0f}", last_return=f"{self.last_return:.0f}")
        self.raw_sum, self.raw_n = 0.0, 0

    def _on_training_end(self) -> None:
        self.bar.close()
        self.curve.close()
        self.rollouts.close()


def train(args: argparse.Namespace) -> dict[str, Any]:
    """Learn for ``args.steps`` env steps (or ``args.minutes``); save the model and normaliser."""
    torch.set_num_threads(1)  # a 2-core shared machine; the net is tiny
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    env = policy_env(make_env(args.id, args.envs, args.seed), args.stack)
    task = env.unwrapped.venv.unwrapped.envs[0]  # type: ignore[attr-defined]
    ppo_kwargs = {**PPO_KWARGS, **({"n_steps": args.n_steps} if args.n_steps else {})}
    ppo_kwargs["batch_size"] = min(ppo_kwargs["batch_size"], ppo_kwargs["n_steps"] * args.envs)
    model = PPO("MlpPolicy", env, seed=args.seed, policy_kwargs=POLICY_KWARGS, device="cpu", verbose=0, **ppo_kwargs)
    log = CurveLog(out, args.steps, int(task.params.sim_time), args.minutes)
    begin = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=log)
    wall = time.perf_counter() - begin
    model.save(out / MODEL)
    norm = model.get_vec_normalize_env()
    assert norm is not None
    log.restore_stats(norm)
    norm.save(str(out / NORMALISER))
    env.close()
    noise = {k: getattr(task.params, k) for k in ("motors_noise", "obstacle_noise", "line_sensor_true_prob")}
    # Stopped by --minutes mid-rollout, the model and normaliser are those of the whole rollouts
    # before; --steps of that many rollouts (same seed) learns the same policy.
    rollout = ppo_kwargs["n_steps"] * args.envs
    learned = int(model.num_timesteps) // rollout * rollout if log.stopped else int(model.num_timesteps)
    return {"env_steps": int(model.num_timesteps), "learned_steps": learned, "train_wall_s": round(wall, 1),
            "steps_per_s": round(model.num_timesteps / wall, 1), "ppo": ppo_kwargs, "policy": POLICY_KWARGS,
            "stack": args.stack, "envs": args.envs, "seed": args.seed, "noise": noise}  # fmt: skip


def evaluate_ppo(out: Path, env_id: str, stack: int, seed: int, episodes: int) -> list[dict[str, Any]]:
    """The saved policy's grade (deterministic actions) on seeds ``seed … seed + episodes - 1``."""
    env = policy_env(make_env(env_id, episodes, seed), stack, out / NORMALISER)
    model = PPO.load(out / MODEL, device="cpu")
    obs = env.reset()
    grades: list[dict[str, Any] | None] = [None] * episodes
    while any(g is None for g in grades):
        action, _ = model.predict(obs, deterministic=True)  # type: ignore[arg-type]
        obs, _, dones, infos = env.step(action)
        for i in np.flatnonzero(dones):
            if grades[i] is None:
                grades[i] = dict(infos[i]["official"], seed=seed + int(i))
    env.close()
    return [g for g in grades if g is not None]


def evaluate_baseline(env_id: str, policy: str, seed: int, episodes: int) -> list[dict[str, Any]]:
    """The named policy's grade on the same seeds, one ``rollout`` episode each."""
    factory = load_factory(policy)
    grades = []
    for s in range(seed, seed + episodes):
        env = gym.make(full_id(env_id), **env_kwargs(factory))
        official, *_ = run_episode(env, make_policy(factory, env), s)
        grades.append(dict(official, seed=s))
        env.close()
    return grades


def summary(grades: list[dict[str, Any]]) -> dict[str, Any]:
    """Median, min and max of the laps and live scores of ``grades``."""
    out: dict[str, Any] = {"episodes": len(grades)}
    for key in ("laps", "score"):
        values = [float(g[key]) for g in grades]
        out.update({f"{key}_median": statistics.median(values), f"{key}_min": min(values), f"{key}_max": max(values)})
    return out


def default_baseline(env_id: str) -> str:
    """``line`` for the line years' C1 (the obs has ``line``), else ``classical``."""
    kwargs = ciberrato_gym.ENV_SPECS[full_id(env_id).split(":", 1)[1]][1]
    return "line" if kwargs.get("year") in ("rmi-2223", "rmi-2324") else "classical"


def plot(out: Path, image: Path, title: str) -> None:
    """Episode returns and laps vs env steps, the reward rate per rollout, the baseline as a line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result = json.loads((out / RESULT).read_text())
    with (out / CURVE).open() as f:
        rows = list(csv.DictReader(f))
    with (out / ROLLOUTS).open() as f:
        rates = list(csv.DictReader(f))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    x = [int(r["env_steps"]) for r in rows]
    top.plot([int(r["env_steps"]) for r in rates], [float(r["score_per_episode_rate"]) for r in rates],
             color="tab:blue", alpha=0.5, label="rollout: mean reward per cycle × SimTime")  # fmt: skip
    top.scatter(x, [float(r["return"]) for r in rows], s=10, color="tab:blue", label="training episode return")
    bottom.scatter(x, [float(r["laps"] or 0) for r in rows], s=10, color="tab:blue", label="training episode laps")
    for axis, key, unit in ((top, "score", "live score"), (bottom, "laps", "laps")):
        base, ppo = result["baseline"], result["ppo"]
        axis.axhline(base[f"{key}_median"], color="tab:red", linestyle="--",
                     label=f"baseline {result['baseline_policy']} (median of {base['episodes']})")  # fmt: skip
        axis.axhline(ppo[f"{key}_median"], color="tab:green", linestyle=":", label="final PPO policy, deterministic")
        axis.set_ylabel(unit)
        axis.legend(fontsize=7, loc="best")
    bottom.set_xlabel(f"env steps (robot-cycles); {result['train_wall_s'] / 60:.0f} min wall")
    top.set_title(title)
    fig.tight_layout()
    image.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(image, dpi=110)
    plt.close(fig)


def _plain(value: Any) -> Any:
    """A numpy scalar of the vector env's infos as the Python number it holds (for JSON)."""
    return value.item() if isinstance(value, np.generic) else str(value)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m baselines.rl.ppo_policy", description=description(__doc__))
    ap.add_argument("--id", default="CiberRato-C1-v0", help="registered C1 id (default CiberRato-C1-v0)")
    ap.add_argument("--steps", type=int, default=1_000_000, help="env steps (robot-cycles) to learn, >= 1")
    ap.add_argument("--envs", type=int, default=32, help="sub-envs of the vector env, >= 1 (default 32)")
    ap.add_argument("--seed", type=int, default=0, help="seed, >= 0 (default 0)")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--minutes", type=float, help="stop learning after this wall time (default: no limit)")
    ap.add_argument("--n-steps", type=int, help=f"PPO rollout length per env (default {PPO_KWARGS['n_steps']})")
    ap.add_argument("--stack", type=int, default=4, help="observations stacked, >= 1 (default 4)")
    ap.add_argument("--eval-episodes", type=int, default=10, help="evaluation episodes, >= 1 (default 10)")
    ap.add_argument("--eval-seed", type=int, default=1000, help="first evaluation seed, >= 0 (default 1000)")
    ap.add_argument("--baseline", help="policy to compare with (default: classical, or line in the line labs)")
    ap.add_argument("--plot", type=Path, help="draw the learning curve to this PNG")
    ap.add_argument("--eval-only", action="store_true", help="evaluate (and plot) the policy saved in --out")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    for flag in ("steps", "envs", "stack", "eval_episodes"):
        at_least(f"--{flag.replace('_', '-')}", getattr(args, flag), 1)
    at_least("--seed", args.seed, 0)
    at_least("--eval-seed", args.eval_seed, 0)
    full_id(args.id)  # an unknown id fails here, as one line
    baseline = args.baseline or default_baseline(args.id)
    result_path = args.out / RESULT
    if args.eval_only:
        result = json.loads(result_path.read_text())
    else:
        result = {
            "id": args.id,
            "command": " ".join(["python -m baselines.rl.ppo_policy", *sys.argv[1:]]),
            **train(args),
        }
    ppo = evaluate_ppo(args.out, args.id, result["stack"], args.eval_seed, args.eval_episodes)
    base = evaluate_baseline(args.id, baseline, args.eval_seed, args.eval_episodes)
    result.update(
        ppo=summary(ppo), baseline=summary(base), baseline_policy=baseline, ppo_episodes=ppo, baseline_episodes=base
    )
    result_path.write_text(json.dumps(result, indent=1, default=_plain) + "\n")
    print(f"{args.id}: PPO laps {result['ppo']['laps_median']:g}, score {result['ppo']['score_median']:g}; "
          f"{baseline}: laps {result['baseline']['laps_median']:g}, score {result['baseline']['score_median']:g} "
          f"(medians of {args.eval_episodes} seeds from {args.eval_seed}); {result['env_steps']} steps in "
          f"{result['train_wall_s']:.0f} s ({result['steps_per_s']:.0f} steps/s)")  # fmt: skip
    if args.plot:
        plot(args.out, args.plot, f"PPO on {args.id} (official noise, reward = live score)")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
