"""The Gymnasium face of the core: API checkers, episode ends, rendering and fidelity to the
reference traces (one ``step`` is one simulator cycle)."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from conftest import GLIBC_GPS_OFFSET, LABS_DIR, TRACES_DIR
from gymnasium.utils.env_checker import check_env

from ciberrato_gym.envs import CiberRatoEnv
from ciberrato_gym.formats import SimParams, parse_grid, parse_lab, parse_params
from ciberrato_gym.physics import Action, Simulator

ENV_ID = "ciberrato_gym:CiberRato-v0"


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"leds": ("end", "returning", "visiting"), "gps": True}, {"noise_free": True}],
    ids=["default", "leds-gps", "noise-free"],
)
def test_gymnasium_check_env_passes(kwargs):
    # Its render check opens every render mode, "human" too (pygame, the render extra):
    # tests/web/test_render_human.py runs it.
    check_env(gym.make(ENV_ID, **kwargs).unwrapped, skip_render_check=True)


def test_gym_make_rollout_stays_in_the_spaces():
    env = gym.make(ENV_ID)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["time"] == 0
    env.action_space.seed(0)
    for t in range(1, 101):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert isinstance(reward, float) and not terminated and not truncated
        assert info["time"] == t
    env.close()


def test_default_env_is_the_2024_25_c4_challenge():
    env = CiberRatoEnv()
    assert env.lab.name == "RMI-2425 C4 Lab"
    assert (env.params.compass_noise, env.params.gps, env.params.beacon_sensor) == (2.0, False, True)
    assert "gps" not in env.observation_space.spaces and "beacons" in env.observation_space.spaces


def test_episode_is_truncated_exactly_at_sim_time():
    env = CiberRatoEnv(params=SimParams(sim_time=20))
    env.reset(seed=1)
    flags = [env.step(np.zeros(2, np.float32))[2:4] for _ in range(20)]
    assert flags[:19] == [(False, False)] * 19
    assert flags[19] == (False, True)


def test_finish_through_the_end_led_terminates():
    env = CiberRatoEnv(leds=("end",), noise_free=True)
    env.reset(seed=2)
    for _ in range(5):
        assert env.step(np.array([1.0, 1.0, -1.0], np.float32))[2] is False
    _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0], np.float32))
    assert terminated is True and truncated is False
    x_at_finish = info["pose"][0]
    _, _, _, _, info = env.step(np.array([1.0, 1.0, 1.0], np.float32))
    assert info["pose"][0] == x_at_finish  # a finished robot never moves again (§2.4)


@pytest.mark.parametrize("bad", [[math.nan, 0.0], [0.0, math.inf], [-math.inf, math.nan]])
def test_non_finite_action_raises_value_error(bad):
    env = CiberRatoEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array(bad, np.float32))


def test_wrong_action_shape_raises_value_error():
    env = CiberRatoEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.zeros(3, np.float32))


def test_rgb_array_render_is_an_hxwx3_uint8_frame():
    env = CiberRatoEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.ones(2, np.float32))
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[1] > frame.shape[0]  # the 28 x 14 arena is twice as wide as high
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3  # walls, background, robot drawn
    env.close()


def test_same_seed_same_episode_different_seed_different_episode():
    def episode(seed):
        env = CiberRatoEnv()
        obs, _ = env.reset(seed=seed)
        rows = [obs["ir"].tolist()]
        for _ in range(15):
            obs, *_ = env.step(np.array([0.5, 0.6], np.float32))
            rows.append(obs["ir"].tolist() + obs["compass"].tolist())
        return rows

    assert episode(5) == episode(5)
    assert episode(5) != episode(6)


# --- noise-free env against a reference trace and against the Simulator ----------------------------


def trace_records(name):
    lines = (TRACES_DIR / name).read_text().splitlines()
    return json.loads(lines[0]), [json.loads(line) for line in lines[1:] if line.strip()]


@pytest.mark.parametrize("name", ["c4-2425_r1_nonoise.jsonl", "c4-2425_s1_nonoise.jsonl"])
def test_noise_free_env_reproduces_the_trace_and_agrees_with_the_simulator(name):
    header, records = trace_records(name)
    lab, grid = parse_lab(LABS_DIR / header["lab"]), parse_grid(LABS_DIR / header["grid"])
    params = parse_params(TRACES_DIR / header["param"])
    env = CiberRatoEnv(lab, grid, params, noise_free=True, gps_offset=GLIBC_GPS_OFFSET, leds=("end",))
    env.reset(seed=0)
    sim = Simulator(lab, grid, params, seed=0, gps_offset=GLIBC_GPS_OFFSET)
    sim.add_robot("twin", 1)
    sim.start()
    # The first record is Measures Time=1 at the start pose: one cycle passes before any command.
    info = env.step(np.zeros(3))[4]
    sim.step()
    for rec in records:
        assert env.unwrapped.sim.time == rec["time"]
        assert info["collisions"] == rec["collisions"], f"t={rec['time']}"  # the counter at `pose`
        if rec["cmd"] == "finish":
            action, twin = np.array([0.0, 0.0, 1.0]), Action(left=0.0, right=0.0, end_led=True)
        else:
            left, right = rec["cmd"]
            action, twin = np.array([left / 0.15, right / 0.15, -1.0]), Action(left=left, right=right)
        _, _, terminated, _, info = env.step(action)
        sim.queue_action(1, twin)
        sim.step()
        x, y, d = info["pose"]
        rx, ry, rd = rec["next_pose"]
        assert (x, y) == pytest.approx((rx, ry), abs=1e-3), f"t={rec['time']}"
        assert abs((d - rd + 180) % 360 - 180) <= 0.01, f"t={rec['time']}"
        robot = sim.robots[1]
        assert (x, y, math.radians(d)) == pytest.approx((robot.x, robot.y, robot.theta), abs=1e-9)
        assert terminated == (rec["cmd"] == "finish")
    assert terminated, "the scripted run ends with finish"


def test_reset_observation_carries_sensor_noise_like_every_measures():
    env = CiberRatoEnv()  # rmi-2425 C4: compass σ 2°, IR σ 0.1, at the start (3, 11, 0°)
    firsts = [env.reset(seed=s)[0] for s in range(30)]
    assert len({obs["compass"].item() for obs in firsts}) > 1  # P(30 draws all round to 0°) ≈ 0.2^30
    assert len({tuple(obs["ir"].tolist()) for obs in firsts}) > 1


def test_a_rendering_env_copies_without_its_renderer_and_renders_again() -> None:
    import copy
    import pickle

    env = CiberRatoEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert twin._renderer is None
        assert np.array_equal(twin.render(), frame)


def test_steps_after_the_end_repeat_it_with_no_reward() -> None:
    """Documented in CiberRatoEnv's "Episode end": once terminated, it stays terminated (the
    simulator moves a finished robot no more), reward 0, new objects each time."""
    import gymnasium as gym

    env = gym.make("ciberrato_gym:CiberRato-C4-v0")
    env.reset(seed=0)
    finish = np.array([0.0, 0.0, 1.0], dtype=np.float32)
    obs, _, terminated, truncated, info = env.step(finish)
    assert terminated and not truncated and "official" in info
    with pytest.warns(UserWarning, match="after the episode ended") as warned:  # as Gymnasium's envs warn
        for _ in range(3):
            again, reward, terminated, truncated, info2 = env.step(-finish)
            assert terminated and not truncated and reward == 0.0 and info2["rewards"] == {}
            assert again is not obs and all(np.array_equal(again[k], obs[k]) for k in obs)
            assert info2["official"] == info["official"] and info2["time"] == info["time"]
    assert len([w for w in warned if "after the episode ended" in str(w.message)]) == 1  # once per episode
    with pytest.raises(ValueError, match="shape"):  # the action is still checked after the end
        env.step(np.zeros((3, 1)))
