"""The env's observation is the Measures' (``measures_to_obs(sim.measures(id))``), whichever way it
is built: read off the robot when no sensor is requestable (``readings_are_measures``), else from
the Measures, which leave unrequested sensors out (§5.1). Every registered id, with sensor latency
(§5.1: the FIFO's values are the readings), GPS (§5.4), requestable sensors and the compiled
kernels; at every reset and step, each array new.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym import protocol as P
from ciberrato_gym.physics import fast_ir
from ciberrato_gym.physics.simulator import readings_are_measures
from ciberrato_gym.protocol.observation import readings_to_obs

IDS = sorted(i for i in gym.registry if i.startswith("CiberRato"))
LATENCY = {
    "obstacle_latency": 2,
    "beacon_latency": 1,
    "compass_latency": 3,
    "ground_latency": 1,
    "collision_latency": 2,
}
REQUESTABLE = {
    "obstacle_requestable": True,
    "beacon_requestable": True,
    "compass_requestable": True,
    "ground_requestable": True,
    "collision_requestable": True,
}
CONFIGS: dict[str, dict[str, Any]] = {
    "default": {},
    "latency": LATENCY,
    "gps": {"gps": True},
    "requestable": REQUESTABLE,
    "one requestable": {"ground_requestable": True},
}
STEPS = 80


def _make(env_id: str, config: dict[str, Any], fast: bool = False) -> Any:
    params = gym.make(env_id).unwrapped.params.replace(**config)  # type: ignore[attr-defined]
    return gym.make(env_id, params=params, fast=fast, disable_env_checker=True).unwrapped


def _measured(env: Any) -> dict[str, Any]:
    """The observation of this cycle's Measures, as a UDP client builds it."""
    layout = P.ObsLayout.from_spaces(env.observation_space.spaces)
    return P.measures_to_obs(env.sim.measures(env.robot.id), layout)


def _assert_same(got: dict[str, Any], want: dict[str, Any], where: str) -> None:
    assert list(got) == list(want), where
    for key, value in want.items():
        assert type(got[key]) is type(value), (where, key)
        if isinstance(value, np.ndarray):
            assert got[key].dtype == value.dtype and got[key].shape == value.shape, (where, key)
            assert got[key].tobytes() == value.tobytes(), (where, key)  # bit for bit, -0.0 included
        else:
            assert got[key] == value, (where, key)


def _run(env: Any, seed: int, steps: int = STEPS, end_below: float = 0.9) -> int:
    """Seeded random steps, each observation checked; how many steps collided. The first LED
    channel (the end, in the tasks) is on when its sample is above ``end_below``."""
    obs, _ = env.reset(seed=seed)
    _assert_same(obs, _measured(env), "reset")
    env.action_space.seed(seed)
    before, collided = obs, 0
    for t in range(steps):
        action = env.action_space.sample()
        action[:2] = 0.6 + 0.4 * action[:2]  # mostly ahead: the bumper fires (latency: its FIFO too)
        action[2:3] -= end_below  # episodes of ~20 steps by default
        obs, _, terminated, truncated, _ = env.step(action)
        collided += env.robot.collided
        _assert_same(obs, _measured(env), f"step {t}")
        for key, value in obs.items():  # new arrays: an agent may keep the last observation
            if isinstance(value, np.ndarray):
                assert not np.shares_memory(value, before[key]), (t, key)
        before = obs
        if terminated or truncated:
            obs, _ = env.reset()
            _assert_same(obs, _measured(env), f"reset after {t}")
            before = obs
    return collided


@pytest.mark.parametrize("name", list(CONFIGS))
@pytest.mark.parametrize("env_id", IDS)
def test_observation_is_the_measures_one(env_id: str, name: str) -> None:
    env = _make(env_id, CONFIGS[name])
    _run(env, seed=sum(map(ord, env_id + name)))
    # Built off the robot exactly where nothing is requestable (every registered id's parameters).
    assert env._obs_verbatim is readings_are_measures(env.params) is ("requestable" not in name)


@pytest.mark.parametrize("env_id", ["CiberRato-C4-v0", "CiberRato-C2-v0", "CiberRato-C3-v0"])
def test_delayed_collision_reading_is_the_measures_one(env_id: str) -> None:
    """The bumper's FIFO (collision latency) differs from this cycle's collision: runs that collide."""
    assert _run(_make(env_id, LATENCY), seed=11, steps=300, end_below=1.0) > 0


@pytest.mark.skipif(not fast_ir.available(), reason="needs the fast extra (numba)")
@pytest.mark.parametrize("name", ["default", "latency", "requestable"])
@pytest.mark.parametrize("env_id", ["CiberRato-C4-v0", "CiberRato-C2-v0", "CiberRato-C1-v0"])
def test_fast_observation_is_the_measures_one(env_id: str, name: str) -> None:
    _run(_make(env_id, CONFIGS[name], fast=True), seed=7)


def test_requested_sensors_read_nothing_where_the_readings_have_values() -> None:
    """With requestable sensors the env requests none, so they read as "nothing" (§5.1): the
    readings would say otherwise, and the env does not take them."""
    env = _make("CiberRato-C4-v0", REQUESTABLE)
    obs, _ = env.reset(seed=3)
    layout = P.ObsLayout.from_spaces(env.observation_space.spaces)
    readings = readings_to_obs(env.robot, layout)
    assert not np.any(obs["ir"]) and not np.any(obs["beacon_visible"]) and obs["compass"][0] == 0
    assert np.any(readings["ir"]) and np.any(readings["beacon_visible"])
