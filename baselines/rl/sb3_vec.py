"""A gymnasium ``VectorEnv`` as a stable-baselines3 ``VecEnv`` (SB3 2.9 does not take one directly).

SB3's vector API differs from gymnasium's in three ways this adapter bridges:

* **autoreset**: gymnasium's ``NEXT_STEP`` mode resets a finished sub-env on the *next* step
  (ignoring its action); SB3 expects the step that ends an episode to return the *reset*
  observation already, with the last one in ``infos[i]["terminal_observation"]``. The adapter
  resets the finished sub-envs at once (``reset(options={"reset_mask": done})``), so no step
  is wasted on gymnasium's reset step;
* **dones and infos**: one ``done = terminated | truncated`` array, a list of per-env info dicts
  (gymnasium's dict of arrays with ``_key`` masks is split), and
  ``infos[i]["TimeLimit.truncated"]`` so that PPO bootstraps from the value of a truncated
  episode's last observation (C1 episodes end by SimTime, a truncation);
* **observations**: the ``Dict`` observation is flattened to one ``float32`` vector of the chosen
  ``keys`` (in that order), which ``VecNormalize`` and ``VecFrameStack`` take as they are.

Seeds follow SB3: ``seed(s)`` makes the next ``reset()`` seed sub-env i with ``s + i``; the resets
after an episode draw from each sub-env's own generator, so a seeded run is reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

Info = dict[str, Any]


def split_infos(info: Info, n: int) -> list[Info]:
    """Gymnasium's batched info (each key an array over sub-envs plus its ``_key`` mask) as n dicts."""
    out: list[Info] = [{} for _ in range(n)]
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}", np.ones(n, dtype=bool))
        nested = split_infos(value, n) if isinstance(value, dict) else None
        for i in np.flatnonzero(mask):
            out[i][key] = nested[i] if nested is not None else value[i]
    return out


def flat_space(space: spaces.Dict, keys: Sequence[str]) -> spaces.Box:
    """The ``float32`` box of ``keys`` of ``space`` laid end to end (a ``Discrete`` is one number)."""
    lows, highs = [], []
    for key in keys:
        sub = space.spaces[key]
        if isinstance(sub, spaces.Discrete):
            low, high = np.array([sub.start]), np.array([sub.start + sub.n - 1])
        elif isinstance(sub, spaces.MultiBinary):
            low, high = np.zeros(sub.n), np.ones(sub.n)
        elif isinstance(sub, spaces.Box):
            low, high = sub.low.ravel(), sub.high.ravel()
        else:
            raise TypeError(f"observation key {key!r}: cannot flatten a {type(sub).__name__} space")
        lows.append(low)
        highs.append(high)
    return spaces.Box(np.concatenate(lows).astype(np.float32), np.concatenate(highs).astype(np.float32))


def flatten_obs(obs: dict[str, np.ndarray], keys: Sequence[str], n: int) -> np.ndarray:
    """A batched dict observation as an ``(n, dim)`` ``float32`` array of ``keys``."""
    return np.concatenate([np.asarray(obs[key], dtype=np.float32).reshape(n, -1) for key in keys], axis=1)


class GymnasiumVecEnv(VecEnv):
    """SB3's ``VecEnv`` over a gymnasium ``VectorEnv`` with ``NEXT_STEP`` autoreset and ``Dict`` observations.

    ``keys``: the observation keys to flatten, in order (default: all of them).
    """

    def __init__(self, venv: VectorEnv, keys: Sequence[str] | None = None) -> None:
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode != AutoresetMode.NEXT_STEP:
            raise ValueError(f"GymnasiumVecEnv needs autoreset_mode NEXT_STEP, the vector env has {mode}")
        space = venv.single_observation_space
        if not isinstance(space, spaces.Dict):
            raise TypeError(f"GymnasiumVecEnv needs a Dict observation space, got {type(space).__name__}")
        self.venv = venv
        self.keys = tuple(space.spaces) if keys is None else tuple(keys)
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, flat_space(space, self.keys), venv.single_action_space)

    def _flat(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return flatten_obs(obs, self.keys, self.num_envs)

    def reset(self) -> np.ndarray:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        # Gymnasium's vector envs take one seed per sub-env (a list), though VectorEnv.reset is typed int.
        obs, info = self.venv.reset(seed=seeds)  # type: ignore[arg-type]
        self.reset_infos = split_infos(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return self._flat(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None, "step_async before step_wait"
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        flat = self._flat(obs)
        dones = np.logical_or(terminated, truncated)
        infos = split_infos(info, self.num_envs)
        for i, item in enumerate(infos):
            item["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if dones.any():
            reset_obs, reset_info = self.venv.reset(options={"reset_mask": dones})
            fresh, fresh_infos = self._flat(reset_obs), split_infos(reset_info, self.num_envs)
            for j in np.flatnonzero(dones):
                infos[j]["terminal_observation"] = flat[j].copy()
                self.reset_infos[j] = fresh_infos[j]
            flat[dones] = fresh[dones]
        return flat, np.asarray(rewards, dtype=np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # --- attribute access, on the sub-envs (SB3 asks for ``render_mode`` while constructing) -----

    def _targets(self, indices: VecEnvIndices) -> list[Any]:
        subs = getattr(self.venv.unwrapped, "envs", None)
        if subs is None:
            raise AttributeError("the vector env does not expose its sub-envs (envs)")
        return [subs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        if attr_name == "render_mode":
            return [getattr(self.venv, "render_mode", None)] * len(list(self._get_indices(indices)))
        return [getattr(env, attr_name) for env in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        return [getattr(env, method_name)(*method_args, **method_kwargs) for env in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        # The native vector env holds the task classes themselves, never wrapped.
        return [isinstance(env, wrapper_class) for env in self._targets(indices)]
