"""The classical agent's actions on a fixed noisy scenario: how the reach tests see whether a tuned
parameter changes what the agent does (tests/baselines/test_rl_gains_reach.py, tests/baselines/test_rl_space.py)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import ciberrato_gym  # noqa: F401 - registers the envs
from baselines.classical.agent import ClassicalAgent
from ciberrato_gym.mazesets import default_params
from ciberrato_gym.mazegen import grid_for


def agent_commands(agent: ClassicalAgent, lab: Path, cycles: int, seed: int) -> np.ndarray:
    """The agent's actions over the first ``cycles`` cycles (fewer if the episode ends) of a
    seeded noisy episode on ``lab`` in the bare env with the Finish channel."""
    env = gym.make("ciberrato_gym:CiberRato-v0", lab=lab, grid=grid_for(lab), params=default_params(lab),
                   leds=("end",), ir_angles=agent.ir_angles)  # fmt: skip
    obs, _ = env.reset(seed=seed)
    agent.reset(seed=seed)
    sent = []
    for _ in range(cycles):
        action = agent.act(obs)
        sent.append(np.asarray(action, dtype=float))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return np.array(sent)
