"""The env's observation is what the server would send the same robot at the same cycle.

For every registered id, random actions are stepped and, at each step, the observation must
equal :func:`measures_to_obs` of the simulator's Measures for the robot (what ``serve`` sends),
also after the Measures went through the wire format (formatted, NUL-framed, parsed).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym
from ciberrato_gym import protocol as P

STEPS = 60


def _assert_same(obs: dict, expected: dict, where: str) -> None:
    assert set(obs) == set(expected), where
    for key, value in expected.items():
        got = np.asarray(obs[key])
        assert got.dtype == np.asarray(value).dtype and type(obs[key]) is type(value), f"{where}: {key}"
        np.testing.assert_array_equal(got, np.asarray(value), err_msg=f"{where}: {key}")


@pytest.mark.parametrize("env_id", sorted(ciberrato_gym.ENV_SPECS))
def test_observation_is_the_measures_the_server_sends(env_id: str) -> None:
    env = gym.make(f"ciberrato_gym:{env_id}")
    core = env.unwrapped
    layout = P.ObsLayout.from_spaces(core.observation_space.spaces)
    obs, _ = env.reset(seed=11)
    env.action_space.seed(11)
    for t in range(STEPS):
        measures = core.sim.measures(core.robot.id)
        _assert_same(obs, P.measures_to_obs(measures, layout), f"{env_id} cycle {t}")
        wire = P.parse_measures(P.encode(P.format_measures(measures)))
        _assert_same(obs, P.measures_to_obs(wire, layout), f"{env_id} cycle {t} via the wire")
        assert obs in core.observation_space
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    env.close()


def test_sensors_not_sent_read_as_nothing() -> None:
    """A requestable sensor not requested is absent from the Measures (§5.1): the observation
    holds the value of "nothing" there (IR 0, beacon not visible, no target, no collision)."""
    from ciberrato_gym.physics.robot import Measures

    m = Measures(
        time=3, collision=None, compass=None, ground=None, ir=(None, 1.5), beacons=(40, 12, None),
        beacon_sent=(True, False, True), gps=None, line="0100000", end_led=False, returning_led=False,
        visiting_led=False, start=True, stop=False,
    )  # fmt: skip
    layout = P.ObsLayout(n_ir=4, n_beacons=4, compass=True, gps=True, line=True)
    obs = P.measures_to_obs(m, layout)
    np.testing.assert_array_equal(obs["ir"], np.array([0.0, 1.5, 0.0, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(obs["beacons"], np.array([40.0, 0.0, 0.0, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(obs["beacon_visible"], np.array([1, 0, 0, 0], dtype=np.int8))
    assert obs["ground"] == 0 and obs["collision"] == 0 and obs["compass"][0] == 0.0
    np.testing.assert_array_equal(obs["line"], np.array([0, 1, 0, 0, 0, 0, 0], dtype=np.int8))
    np.testing.assert_array_equal(obs["gps"], np.zeros(2, dtype=np.float32))
