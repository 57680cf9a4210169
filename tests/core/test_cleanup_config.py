"""``env.unwrapped.config`` round-trips (issue 20): ``gym.make(id, **config)`` makes the same env.

For every registered id, the copy made from the original's config gives the same observations,
rewards and ends as the original for the same seed and actions.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym

STEPS = 25
SEED = 7


def _run(env: gym.Env, actions: list[np.ndarray]) -> list[Any]:
    obs, _ = env.reset(seed=SEED)
    out: list[Any] = [obs]
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        out.append((obs, reward, terminated, truncated))
        if terminated or truncated:
            break
    return out


def _assert_same_runs(env_id: str, original: gym.Env, copy: gym.Env) -> None:
    original.action_space.seed(SEED)
    actions = [original.action_space.sample() for _ in range(STEPS)]
    for action in actions:
        action[2:] = -1.0  # LED channels off: an EndLed would end the episode at its first cycle
    a, b = _run(original, actions), _run(copy, actions)
    for cycle, (x, y) in enumerate(zip(a, b)):
        x_obs, y_obs = (x, y) if cycle == 0 else (x[0], y[0])
        assert set(x_obs) == set(y_obs), f"{env_id} cycle {cycle}"
        for key in x_obs:
            np.testing.assert_array_equal(x_obs[key], y_obs[key], err_msg=f"{env_id} cycle {cycle}: {key}")
        if cycle:
            assert x[1:] == y[1:], f"{env_id} cycle {cycle}: reward / terminated / truncated"


@pytest.mark.parametrize("env_id", sorted(ciberrato_gym.ENV_SPECS))
def test_gym_make_of_the_config_makes_the_same_env(env_id: str) -> None:
    name = f"ciberrato_gym:{env_id}"
    original = gym.make(name)
    config = original.unwrapped.config
    copy = gym.make(name, **config)
    assert copy.unwrapped.config.keys() == config.keys()
    assert copy.unwrapped.lab.name == original.unwrapped.lab.name
    _assert_same_runs(env_id, original, copy)
    original.close()
    copy.close()


def test_the_base_env_config_keeps_the_noise_gps_and_offset_settings() -> None:
    name = "ciberrato_gym:CiberRato-v0"
    original = gym.make(name, noise_free=True, gps=True, gps_offset=(12.5, 400.0), ir_angles=(0, 90, -90, 180))
    copy = gym.make(name, **original.unwrapped.config)
    assert copy.unwrapped.params == original.unwrapped.params
    assert copy.unwrapped.params.gps and copy.unwrapped.params.motors_noise == 0.0
    assert "gps" in copy.observation_space.spaces
    _assert_same_runs("CiberRato-v0", original, copy)
