"""``gym.make(id, fast=True)`` (the compiled IR and beacon-sight kernels, the ``fast`` extra) is
the same env as ``gym.make(id)``: for every registered id, the same seeds and actions give the
same observation, reward, flags and info at every step, across resets, with the official noise
and with several robots' worth of start poses; and the flag round-trips through ``config``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym.physics import fast_ir

pytestmark = pytest.mark.skipif(not fast_ir.available(), reason="needs the fast extra (numba)")

ENV_IDS = [i for i in gym.registry if i.startswith("CiberRato")]
STEPS = 400
SIM_TIME = 150  # several truncations as well as Finish terminations


def _actions(n_actions: int, seed: int) -> np.ndarray:
    """Motor powers uniform in [-1, 1], forward-biased so robots reach walls; LEDs rarely on."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-0.6, 1.0, (STEPS, n_actions)).astype(np.float32)
    actions[:, 2:] = np.where(rng.random((STEPS, n_actions - 2)) < 0.01, 1.0, -1.0)
    return actions


def _run(env: gym.Env, actions: np.ndarray, seed: int) -> list[Any]:
    out: list[Any] = [env.reset(seed=seed)]
    for t, action in enumerate(actions):
        step = env.step(action)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset(seed=seed + t))
    return out


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_fast_env_is_the_env(env_id: str) -> None:
    params = gym.make(env_id).unwrapped.params.replace(sim_time=SIM_TIME)  # type: ignore[attr-defined]
    plain, fast = gym.make(env_id, params=params), gym.make(env_id, params=params, fast=True)
    actions = _actions(int(plain.action_space.shape[0]), 7)  # type: ignore[index]
    for seed in (3, 4):
        assert data_equivalence(_run(fast, actions, seed), _run(plain, actions, seed), exact=True), env_id


def test_fast_flag_round_trips_and_is_checked() -> None:
    env = gym.make("ciberrato_gym:CiberRato-C4-v0", fast=True)
    config = env.unwrapped.config  # type: ignore[attr-defined]
    assert config["fast"] is True
    assert gym.make("ciberrato_gym:CiberRato-C4-v0", **config).unwrapped.config["fast"] is True  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="fast must be True or False"):
        gym.make("ciberrato_gym:CiberRato-C4-v0", fast="yes")
