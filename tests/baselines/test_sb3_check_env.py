"""Stable-Baselines3's env checker (the ``rl`` extra) on every registered id and on the bare env.

Gymnasium's own checker runs in the core's tests (tests/core/test_registry.py, tests/core/test_env.py);
this one needs SB3, so it is here, with the baselines that train on the envs.
"""

from __future__ import annotations

import gymnasium as gym
import pytest
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import ciberrato_gym
from ciberrato_gym.envs import CiberRatoEnv

ENV_IDS = [f"ciberrato_gym:{env_id}" for env_id in ciberrato_gym.ENV_SPECS]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id: str) -> None:
    sb3_check_env(gym.make(env_id).unwrapped, warn=False)


def test_sb3_check_env_passes() -> None:
    sb3_check_env(CiberRatoEnv(leds=("end",)), warn=True)
