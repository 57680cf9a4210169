"""Every registered ciberrato id, the way Gymnasium tests its own envs (tests/envs/test_envs.py):
Gymnasium's env checker (SB3's is in tests/baselines/test_sb3_check_env.py), a determinism rollout,
pickle and deepcopy round trips that step on exactly like the original, and the registrations
documented in their task's docstring."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import ciberrato_gym

ENV_IDS = [f"ciberrato_gym:{env_id}" for env_id in ciberrato_gym.ENV_SPECS]
STEPS = 150


def _actions(env: gym.Env, n: int, seed: int = 7) -> list[np.ndarray]:
    env.action_space.seed(seed)
    return [env.action_space.sample() for _ in range(n)]


def _trajectory(env: gym.Env, actions: list[np.ndarray]) -> list[tuple]:
    """(obs, reward, terminated, truncated, info) per step; resets with no seed at episode ends."""
    out = []
    for action in actions:
        step = env.step(action)
        out.append(step)
        if step[2] or step[3]:
            env.reset()
    return out


def test_every_id_of_the_readme_is_registered() -> None:
    for env_id in ("CiberRato-v0", "CiberRato-C1-v0", "CiberRato-C2-v0", "CiberRato-C3-v0", "CiberRato-C4-v0"):
        assert f"ciberrato_gym:{env_id}" in ENV_IDS


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id: str) -> None:
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_trajectory(env_id: str) -> None:
    a, b = gym.make(env_id), gym.make(env_id)
    assert data_equivalence(a.reset(seed=11), b.reset(seed=11))
    actions = _actions(a, STEPS)
    assert data_equivalence(_trajectory(a, actions), _trajectory(b, actions))


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copy_steps_on_exactly_like_the_original(env_id: str, how: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=5)
    actions = _actions(env, 2 * STEPS)
    _trajectory(env, actions[:STEPS])
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert twin.unwrapped.sim is not env.unwrapped.sim
    # The rest of the episode and the next one (reset without a seed draws from the env's RNG).
    assert data_equivalence(_trajectory(env, actions[STEPS:]), _trajectory(twin, actions[STEPS:]))
    assert data_equivalence(env.reset(), twin.reset())


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_fresh_env_pickles_and_resets_like_the_original(env_id: str) -> None:
    env = gym.make(env_id)
    twin = pickle.loads(pickle.dumps(env))
    assert data_equivalence(env.reset(seed=3), twin.reset(seed=3))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reward_is_the_weighted_sum_of_the_named_terms(env_id: str) -> None:
    env = gym.make(env_id)
    weights = env.unwrapped.config.get("reward_weights", {})
    env.reset(seed=2)
    for action in _actions(env, STEPS):
        _, reward, _, _, info = env.step(action)
        assert set(info["rewards"]) <= set(weights)
        assert reward == pytest.approx(sum(weights[k] * v for k, v in info["rewards"].items()))


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS if i != "ciberrato_gym:CiberRato-v0"])
def test_each_registration_is_listed_in_its_task_docstring(env_id: str) -> None:
    short = env_id.split(":", 1)[1]
    entry, kwargs = ciberrato_gym.ENV_SPECS[short]
    task_class = type(gym.make(env_id).unwrapped)
    assert entry.endswith(f":{task_class.__name__}")
    section = task_class.__doc__.split("## Registered configurations", 1)[1]
    line = next(row for row in section.splitlines() if f"``{short}``" in row)
    for key, value in kwargs.items():
        assert f"{key}={value!r}".replace("'", '"') in line


def test_gym_make_kwargs_override_the_registered_ones() -> None:
    env = gym.make("ciberrato_gym:CiberRato-C4-v0", year="rmi-2122")
    assert env.unwrapped.lab.name == "RMI-2122 C4 Lab" and env.unwrapped.config["year"] == "rmi-2122"


def test_robot_is_typed_and_there_after_reset() -> None:
    env = gym.make("ciberrato_gym:CiberRato-C4-v0").unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        _ = env.robot
    env.reset(seed=0)
    assert env.robot.id == 1 and (env.robot.x, env.robot.y) == env.start_xy
