"""PPO and SAC (stable-baselines3) on ``GainTuningEnv`` with ``--jobs`` envs in subprocesses.

Every env step is one evaluation (``episodes_per_eval`` episodes); a callback logs each step's
info as evaluation ``index`` = its order in the run, and stops learning at the budget (steps the
last batch of envs ran beyond it are dropped, not logged). Small rollouts (PPO: 8 steps × envs,
one minibatch) make a 370-episode budget several updates. The model is saved to ``DIR/model.zip`` (SAC
also its replay buffer) after every rollout; a rerun loads it, reseeds the envs past the logged
steps and learns the rest of the budget. Steps logged after the last save are kept (they were
run) but not learned from again.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from tqdm import tqdm

from .config import RunConfig, ignore_sigint, record
from .env import GainTuningEnv
from .gains import action_to_gains, gains_to_dict
from .log import RunLog

MODEL, REPLAY = "model.zip", "replay.pkl"
PPO_KWARGS = {"n_steps": 8, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.0, "gae_lambda": 1.0}
# A small replay buffer: SB3 preallocates it (1e6 steps would be a 50 MB file at every save).
SAC_KWARGS = {
    "buffer_size": 10_000,
    "learning_starts": 16,
    "batch_size": 32,
    "train_freq": 1,
    "gradient_steps": 1,
    "gamma": 0.0,
}
POLICY_KWARGS = {"net_arch": [64, 64]}
# PPO's policy starts at mean action ≈ 0 (the hand gains, KD and KDR mid-range); a std of e⁻¹ ≈ 0.37
# keeps its first samples within about a third of a decade of that instead of hitting the bounds.
PPO_LOG_STD_INIT = -1.0


def _worker_env(*args: Any, **kwargs: Any) -> GainTuningEnv:
    """A ``SubprocVecEnv`` worker's env; the worker leaves Ctrl-C to the main process."""
    ignore_sigint()
    return GainTuningEnv(*args, **kwargs)


def make_vec_env(cfg: RunConfig, seed: int) -> Any:
    fixed = cfg.episodes(0) if cfg.common_episodes else None
    args = (list(cfg.mazes), cfg.episodes_per_eval, cfg.params)
    vec: SubprocVecEnv | DummyVecEnv
    if cfg.workers > 1:
        vec = SubprocVecEnv([partial(_worker_env, *args, fixed_episodes=fixed)] * cfg.workers)
    else:
        vec = DummyVecEnv([partial(GainTuningEnv, *args, fixed_episodes=fixed)])
    vec.seed(seed)
    return vec


class LogSteps(BaseCallback):
    """Log every env step's evaluation, save the model after each rollout, stop at the budget."""

    def __init__(self, cfg: RunConfig, log: RunLog, model_path: Path) -> None:
        super().__init__()
        self.cfg, self.log, self.model_path = cfg, log, model_path
        self.index = len(log.records())
        total = cfg.evaluations * cfg.episodes_per_eval
        self.bar = tqdm(total=total, initial=log.episodes_done(), desc=cfg.method, unit="ep")

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if self.index < self.cfg.evaluations and "gains" in info:
                self.log.append(record(self.index, info["action"], info["reward"], info["episodes"], None))
                self.index += 1
                self.bar.update(self.cfg.episodes_per_eval)
        return self.index < self.cfg.evaluations

    def _on_rollout_end(self) -> None:
        save(self.model, self.model_path)

    def _on_training_end(self) -> None:
        save(self.model, self.model_path)
        self.bar.close()


def save(model: Any, path: Path) -> None:
    """Save the model (and SAC's replay buffer) atomically: a run killed mid-save keeps the old files."""
    parts = [(model.save, path)]
    if hasattr(model, "save_replay_buffer"):
        parts.append((model.save_replay_buffer, path.with_name(REPLAY)))
    for write, final in parts:
        tmp = final.with_name(f"{final.stem}.tmp{final.suffix}")  # SB3 keeps a .zip/.pkl suffix as is
        write(tmp)
        tmp.replace(final)


def load_or_create(cfg: RunConfig, vec: Any, path: Path) -> Any:
    algo = PPO if cfg.method == "ppo" else SAC
    if path.exists():
        model = algo.load(path, env=vec, device="cpu")
        if algo is SAC and path.with_name(REPLAY).exists():
            model.load_replay_buffer(path.with_name(REPLAY))  # type: ignore[union-attr]
        return model
    kwargs: dict[str, Any]
    if algo is PPO:
        # One minibatch = one rollout of all envs.
        kwargs = {**PPO_KWARGS, "batch_size": PPO_KWARGS["n_steps"] * cfg.workers}
        kwargs["policy_kwargs"] = {**POLICY_KWARGS, "log_std_init": PPO_LOG_STD_INIT}
    else:
        kwargs = {**SAC_KWARGS, "policy_kwargs": dict(POLICY_KWARGS)}  # SB3 adds keys to policy_kwargs
    return algo("MlpPolicy", vec, seed=cfg.seed, device="cpu", verbose=0, **kwargs)


def run_sb3(cfg: RunConfig) -> dict[str, Any]:
    torch.set_num_threads(1)  # the envs use the cores
    log, path = RunLog(cfg.out, cfg.method), cfg.out / MODEL
    done = len(log.records())
    if done < cfg.evaluations:
        # Seed past the logged steps so a resumed run draws fresh mazes instead of replaying them.
        vec = make_vec_env(cfg, cfg.seed * 100_003 + done)
        model = load_or_create(cfg, vec, path)
        callback = LogSteps(cfg, log, path)
        model.learn(total_timesteps=cfg.evaluations - done, callback=callback, reset_num_timesteps=False)
        vec.close()
    return {"policy_gains": policy_gains(cfg, path)}


def policy_gains(cfg: RunConfig, path: Path) -> dict[str, float] | None:
    """The trained policy's deterministic action as gains (what RL 'believes' is best)."""
    if not path.exists():
        return None
    model = (PPO if cfg.method == "ppo" else SAC).load(path, device="cpu")
    action, _ = model.predict(np.zeros(1, dtype=np.float32), deterministic=True)
    return gains_to_dict(action_to_gains(np.clip(action, -1.0, 1.0)))
