"""Odometry, heading Kalman filter and IR recalibration of the classical agent."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym  # noqa: F401
from baselines.classical.heading import HeadingFilter, wrap
from baselines.classical.odometry import Odometry
from baselines.classical.recalibration import OffsetWindow, Recalibrator, implied_offset


def _commands(n: int, rng: np.random.Generator) -> list[tuple[float, float]]:
    return [(float(a), float(b)) for a, b in rng.uniform(-0.15, 0.15, size=(n, 2))]


def test_wrap() -> None:
    assert wrap(math.pi) == pytest.approx(math.pi)
    assert wrap(-math.pi) == pytest.approx(math.pi)
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_odometry_matches_the_noise_free_simulator() -> None:
    """Spec §3: with no noise the movement model from the commands is the simulator's pose."""
    env = gym.make("ciberrato_gym:CiberRato-v0", lab="ciberrato_gym/mazes/seed-c4/C4_maze_4.xml", noise_free=True)
    _, info = env.reset(seed=0)
    x0, y0, _ = info["pose"]
    odo, theta = Odometry(), 0.0
    for left, right in [(0.1, 0.1)] * 15 + [(-0.05, 0.05)] * 6 + [(0.12, 0.08)] * 20:
        _, _, _, _, info = env.step(np.array([left / 0.15, right / 0.15]))
        odo.step(left, right, theta, collided=info["collision"])
        theta = wrap(theta + odo.motors.rotation)
        x, y, deg = info["pose"]
        assert (odo.x, odo.y) == pytest.approx((x - x0, y - y0), abs=1e-9)
        assert math.degrees(theta) == pytest.approx(deg, abs=1e-9)


def test_odometry_keeps_position_on_collision() -> None:
    odo = Odometry()
    odo.step(0.15, 0.15, 0.0, collided=True)
    assert (odo.x, odo.y) == (0.0, 0.0)
    assert odo.motors.linear == pytest.approx(0.075)


def test_kalman_beats_compass_and_pure_odometry_on_a_noisy_run() -> None:
    """A long random drive with C4 noise: the filter's heading error is below both sources'."""
    env = gym.make("ciberrato_gym:CiberRato-v0", lab="ciberrato_gym/mazes/seed-c4/C4_maze_4.xml")
    obs, info = env.reset(seed=3)
    kf, odo_theta = HeadingFilter(), 0.0
    kf.reset(math.radians(float(obs["compass"][0])))
    errors: dict[str, list[float]] = {"kf": [], "compass": [], "odometry": []}
    odo = Odometry()
    rng = np.random.default_rng(3)
    for left, right in [c for c in _commands(300, rng) for _ in range(5)]:  # hold each for 5 cycles
        obs, _, _, _, info = env.step(np.array([left / 0.15, right / 0.15]))
        kf.predict(left, right)
        kf.update(float(obs["compass"][0]))
        odo.step(left, right, odo_theta)
        odo_theta = wrap(odo_theta + odo.motors.rotation)
        truth = math.radians(info["pose"][2])
        errors["kf"].append(wrap(kf.theta - truth) ** 2)
        errors["compass"].append(wrap(math.radians(float(obs["compass"][0])) - truth) ** 2)
        errors["odometry"].append(wrap(odo_theta - truth) ** 2)
    rms = {k: math.sqrt(sum(v) / len(v)) for k, v in errors.items()}
    assert rms["kf"] < rms["compass"]
    assert rms["kf"] < rms["odometry"]


def test_kalman_wraps_the_innovation_near_west() -> None:
    kf = HeadingFilter()
    kf.reset(math.radians(179.0))
    for _ in range(20):
        kf.predict(0.0, 0.0)
        kf.update(-179.0)  # 2° away across the ±180° cut, not 358°
    assert abs(math.degrees(wrap(kf.theta - math.radians(-179.0)))) < 1.0


def test_implied_offset_is_the_slides_formula() -> None:
    # Reading 2.5 → distance 0.4 from the perimeter: the robot is on the cell centre.
    assert implied_offset(2.5, 0.0) == pytest.approx(0.0)
    # Distance 0.3 → 0.1 closer to the wall (centre + (0.4 − distance)).
    assert implied_offset(1 / 0.3, 0.0) == pytest.approx(0.1)
    assert implied_offset(1 / 0.4, 0.0, face=1.0) == pytest.approx(0.1)  # the border's face is at 1.0
    assert implied_offset(1.0, 0.0) is None  # too far to trust


def test_window_accepts_only_steady_readings() -> None:
    w = OffsetWindow(size=4, threshold=0.03)
    assert [w.push(v) for v in (0.1, 0.11, 0.09)] == [None, None, None]
    assert w.push(0.1) == pytest.approx(0.1)
    w.clear()
    assert [w.push(v) for v in (0.1, 0.3, 0.0, 0.2)][-1] is None


def test_recalibrator_corrects_along_and_cross_track() -> None:
    r = Recalibrator(n_sensors=4, size=3)
    # Front sensor: odometry says 0.1 before the centre, the wall reading says on the centre.
    out = [r.observe(0, 2.5, 0.0, along=-0.1, perpendicular=0.02, face=0.9) for _ in range(3)]
    assert out[:2] == [None, None] and out[2] == pytest.approx(0.1)
    # Side sensor (cross-track): odometry on the axis, the wall is 0.05 nearer than from the centre.
    out = [r.observe(1, 1 / 0.35, 0.0, along=0.0, perpendicular=0.1, face=0.9) for _ in range(3)]
    assert out[2] == pytest.approx(0.05)
    # No known wall, or too far across the wall: nothing.
    assert [r.observe(2, 2.5, 0.0, 0.0, 0.0, None) for _ in range(4)] == [None] * 4
    assert [r.observe(3, 2.5, 0.0, 0.0, 0.6, 0.9) for _ in range(4)] == [None] * 4


def test_recalibrator_picks_the_wall_kind_nearer_to_odometry() -> None:
    r = Recalibrator(n_sensors=1, size=2)
    # Kind unknown (face 0): reading 2.5 means 0.0 (inner wall) or 0.1 (border); odometry at 0.09.
    out = [r.observe(0, 2.5, 0.0, along=0.09, perpendicular=0.0, face=0.0) for _ in range(2)]
    assert out[1] == pytest.approx(0.01)


def test_beacon_locator_intersects_bearing_lines() -> None:
    from baselines.classical.beacons import MIN_RAYS, BeaconLocator

    loc = BeaconLocator(2)
    beacon = (10.0, -4.0)
    rng = np.random.default_rng(0)
    for k in range(MIN_RAYS):
        x, y = k * 0.2, 2.0 * math.sin(k / 5)  # a wavy drive past the beacon
        bearing = math.atan2(beacon[1] - y, beacon[0] - x) + math.radians(rng.normal(0, 2))
        loc.add(1, x, y, bearing)
    px, py = loc.position(1)
    assert math.hypot(px - beacon[0], py - beacon[1]) < 0.6
    assert loc.cell(1) == (5, -2)
    assert loc.position(0) is None  # no lines yet


def test_beacon_locator_needs_crossing_lines() -> None:
    from baselines.classical.beacons import MIN_RAYS, BeaconLocator

    loc = BeaconLocator(1)
    for _ in range(MIN_RAYS + 10):  # all from one spot: parallel lines pin nothing down
        loc.add(0, 0.0, 0.0, 0.3)
    assert loc.position(0) is None
