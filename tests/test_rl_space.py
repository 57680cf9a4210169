"""The search space: the hand vector is exactly today's agent, and every parameter reaches the agent.

Like ``test_rl_gains_reach.py`` for the gains: each structural parameter is moved through the
tuning path (a vector → ``vector_to_params`` → ``ClassicalAgent``) on a fixed noisy scenario and
the motor commands must change. A short ``sim_time`` makes the return-home time model decide
within the scenario (with 5000 cycles it only acts near the end of a run).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym  # noqa: F401 - registers the envs
from baselines.classical.agent import ClassicalAgent
from baselines.classical.config import RANGES, AgentConfig
from baselines.classical.control import Gains
from baselines.classical.run import default_params
from baselines.rl.space import CONFIG_NAMES, DIM, HAND_VECTOR, PARAM_NAMES, params_from_dict, vector_to_params
from ciberrato_gym.mazegen import grid_for, named_mazes

CYCLES, SIM_TIME, SEED = 600, 700, 3


def commands(vector: np.ndarray) -> np.ndarray:
    gains, config = vector_to_params(vector)
    lab = named_mazes()["rmi-2425-C4"]
    agent = ClassicalAgent(gains, sim_time=SIM_TIME, config=config)
    env = gym.make("ciberrato_gym:CiberRato-v0", lab=lab, grid=grid_for(lab), params=default_params(lab),
                   leds=("end",), ir_angles=agent.ir_angles)  # fmt: skip
    obs, _ = env.reset(seed=SEED)
    agent.reset(seed=SEED)
    sent = []
    for _ in range(CYCLES):
        action = agent.act(obs)
        sent.append(np.asarray(action, dtype=float))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return np.array(sent)


@pytest.fixture(scope="module")
def hand_commands() -> np.ndarray:
    return commands(HAND_VECTOR)


def test_the_hand_vector_is_the_hand_gains_and_the_original_structure() -> None:
    assert vector_to_params(HAND_VECTOR) == (Gains(), AgentConfig())
    assert np.all(HAND_VECTOR[len(PARAM_NAMES) - len(CONFIG_NAMES) :] == 0.0)


def test_every_component_stays_in_its_documented_range_and_is_monotonic() -> None:
    grid = np.linspace(-1.0, 1.0, 21)
    for k, r in enumerate(RANGES):
        values = []
        for u in grid:
            v = HAND_VECTOR.copy()
            v[len(PARAM_NAMES) - len(CONFIG_NAMES) + k] = u
            values.append(getattr(vector_to_params(v)[1], r.name))
        assert values[0] == pytest.approx(r.low) and values[-1] == pytest.approx(r.high), r.name
        assert all(a <= b for a, b in zip(values, values[1:])), r.name
        assert all(isinstance(x, int) for x in values) == r.integer, r.name


def test_unknown_parameter_names_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown parameter names"):
        params_from_dict({"kp": 1.0, "crusie_power": 0.5})
    with pytest.raises(ValueError, match=f"expected {DIM} components"):
        vector_to_params(np.zeros(3))


@pytest.mark.parametrize("name", CONFIG_NAMES)
def test_each_structural_parameter_changes_the_commands(name: str, hand_commands: np.ndarray) -> None:
    k = PARAM_NAMES.index(name)
    changed = []
    for u in (-1.0, 1.0):
        v = HAND_VECTOR.copy()
        v[k] = u
        if vector_to_params(v)[1] != AgentConfig():
            sent = commands(v)
            changed.append(sent.shape != hand_commands.shape or not np.array_equal(sent, hand_commands))
    assert any(changed), f"{name} never changed what the agent sends"
