"""The env's ``render_mode="human"`` window (pygame, the ``render`` extra), headless here
(SDL_VIDEODRIVER=dummy, conftest): Gymnasium's render check over every render mode, and a frame
drawn. The browser viewer's tests are beside it; the ``rgb_array`` frames are the core's
(tests/core/test_env.py).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

from ciberrato_gym.envs import CiberRatoEnv


def test_gymnasium_check_env_passes_with_every_render_mode():
    check_env(gym.make("ciberrato_gym:CiberRato-v0").unwrapped)


def test_human_render_runs_headless():
    env = CiberRatoEnv(render_mode="human")
    env.reset(seed=0)
    env.step(np.ones(2, np.float32))
    assert env.render() is None
    env.close()
