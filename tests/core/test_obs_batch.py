"""The batched observation builder (what the vector env returns) is the scalar one, row by row.

``measures_to_obs_batch(ms, layout)`` row i must equal ``measures_to_obs(ms[i], layout)`` for
Measures with every sensor sent, with sensors not sent (§5.1: they read as "nothing") and with
too few or too many readings, and its arrays must have the dtypes and shapes Gymnasium's
``batch_space`` gives the env's observation space.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector.utils import batch_space

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym import protocol as P
from ciberrato_gym.physics.robot import Measures
from ciberrato_gym.physics.simulator import readings_are_measures
from ciberrato_gym.protocol.observation import measures_to_obs_batch, readings_to_obs_batch

BASE = Measures(
    time=3, collision=True, compass=-17, ground=1, ir=(0.5, 1.5, 2.25, 3.0), beacons=(40, -12, 7, 90),
    beacon_sent=(True, True, True, True), gps=(12.5, 3.25), line="0110000", end_led=False,
    returning_led=False, visiting_led=False, start=True, stop=False,
)  # fmt: skip
VARIANTS: list[dict[str, Any]] = [
    {},
    {"collision": None, "compass": None, "ground": None, "gps": None},
    {"ir": (None, 1.5, None, 4.0), "beacons": (40, None, 7, None)},
    {"beacon_sent": (True, False, True, False)},
    {"ir": (1.0,), "beacons": (3,), "beacon_sent": (True,), "line": "01"},
    {"ir": (1.0, 2.0, 3.0, 4.0, 5.0), "line": "0101010101"},
    {"beacons": None, "beacon_sent": None, "ground": -1, "collision": False},
]
LAYOUTS = [
    P.ObsLayout(n_ir=4),
    P.ObsLayout(n_ir=4, n_beacons=4, compass=True, gps=True, line=True),
    P.ObsLayout(n_ir=2, n_beacons=1, compass=False),
    P.ObsLayout(n_ir=0, n_beacons=0, compass=True, line=True),
]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_rows_are_the_scalar_observations(layout: P.ObsLayout) -> None:
    ms = [dataclasses.replace(BASE, **changes) for changes in VARIANTS]
    batch = measures_to_obs_batch(ms, layout)
    for i, m in enumerate(ms):
        single = P.measures_to_obs(m, layout)
        assert set(batch) == set(single)
        for key, value in single.items():
            want = np.asarray(value)
            assert batch[key].shape == (len(ms), *want.shape), key
            np.testing.assert_array_equal(batch[key][i], want, err_msg=f"row {i}: {key}")


@pytest.mark.parametrize("env_id", ["CiberRato-v0", "CiberRato-C1-2324-v0", "CiberRato-C4-v0"])
def test_dtypes_and_shapes_are_the_batched_space(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    obs, _ = env.reset(seed=1)
    layout = P.ObsLayout.from_spaces(env.observation_space.spaces)  # type: ignore[attr-defined]
    for n in (0, 1, 3):
        space = batch_space(env.observation_space, n)
        batch = measures_to_obs_batch([env.sim.measures(env.robot.id)] * n, layout)  # type: ignore[attr-defined]
        assert set(batch) == set(space.spaces)  # type: ignore[attr-defined]
        for key, sub in space.spaces.items():  # type: ignore[attr-defined]
            assert batch[key].dtype == sub.dtype and batch[key].shape == sub.shape, key
        if n:
            assert batch in space
            for key, value in obs.items():
                np.testing.assert_array_equal(batch[key][-1], value)


@pytest.mark.parametrize("env_id", ["CiberRato-C1-2324-v0", "CiberRato-C4-v0", "CiberRato-C2-v0"])
def test_readings_are_the_measures_when_nothing_is_requestable(env_id: str) -> None:
    """No sensor requestable (the registered ids): the robots' readings give the Measures' batch."""
    env = gym.make(env_id).unwrapped
    assert readings_are_measures(env.params)  # type: ignore[attr-defined]
    layout = P.ObsLayout.from_spaces(env.observation_space.spaces)  # type: ignore[attr-defined]
    env.reset(seed=5)
    env.action_space.seed(5)
    for _ in range(30):
        robot = env.robot  # type: ignore[attr-defined]
        want = measures_to_obs_batch([env.sim.measures(robot.id)], layout)  # type: ignore[attr-defined]
        got = readings_to_obs_batch([robot], layout)
        assert list(got) == list(want)
        for key, value in want.items():
            assert got[key].dtype == value.dtype and np.array_equal(got[key], value), key
        action = env.action_space.sample()
        action[2:] = -1.0
        env.step(action)
    requestable = env.params.replace(beacon_requestable=True)  # type: ignore[attr-defined]
    assert not readings_are_measures(requestable)
