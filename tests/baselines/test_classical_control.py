"""Controllers of the classical agent: every gain reaches its controller, step responses settle."""

from __future__ import annotations

import dataclasses
import math

import pytest

from baselines.classical.control import (
    MAX_POWER,
    PD,
    Gains,
    RotationController,
    StraightController,
    wheels,
)
from baselines.classical.odometry import MotorModel

SLIDES = {"kp": 0.35, "kd": 0.0, "kpss": 0.1, "kdss": 0.01, "kps": 0.02, "kds": 3e-5, "kpr": 0.008, "kdr": 0.0}


def test_defaults_are_the_slides_hand_values() -> None:
    assert dataclasses.asdict(Gains()) == SLIDES
    with pytest.raises(dataclasses.FrozenInstanceError):
        Gains().kp = 1.0  # type: ignore[misc]


def _straight_outputs(g: Gains) -> list[tuple[float, float]]:
    """Two calls (so derivatives act) in the unsaturated range of every term."""
    c = StraightController(g)
    return [c(0.1, 0.05, 1.0), c(0.08, 0.07, 2.0)]


def _rotation_outputs(g: Gains) -> list[tuple[float, float]]:
    c = RotationController(g)
    return [c(3.0), c(2.0)]


@pytest.mark.parametrize("name", list(SLIDES))
def test_every_gain_changes_behaviour(name: str) -> None:
    base = Gains()
    changed = dataclasses.replace(base, **{name: getattr(base, name) * 2 + 0.01})
    outputs = _straight_outputs if name not in ("kps", "kds") else _rotation_outputs
    assert outputs(changed) != outputs(base)


def test_pd_derivative_starts_at_zero_and_resets() -> None:
    pd = PD(1.0, 10.0)
    assert pd(0.5) == 0.5
    assert pd(0.7) == pytest.approx(0.7 + 10 * 0.2)
    pd.reset()
    assert pd(0.7) == 0.7


def test_wheels_keep_the_turn_when_saturated() -> None:
    left, right = wheels(MAX_POWER, 0.02)
    assert right == MAX_POWER and right - left == pytest.approx(0.04)
    left, right = wheels(-MAX_POWER, 0.02)
    assert left == -MAX_POWER and right - left == pytest.approx(0.04)


def _simulate_rotation(gains: Gains, target_deg: float, cycles: int) -> list[float]:
    """Noise-free motor filter and rotation (spec §3) under the rotation PD; heading in degrees."""
    motors, ctrl, theta, trace = MotorModel(), RotationController(gains), 0.0, []
    for _ in range(cycles):
        left, right = ctrl(target_deg - theta)
        motors.step(left, right)
        theta += math.degrees(motors.rotation)
        trace.append(theta)
    return trace


def test_rotation_step_response_settles_on_target() -> None:
    trace = _simulate_rotation(Gains(), 90.0, 40)
    assert max(trace) < 90.0 + 25.0  # bounded overshoot
    assert abs(trace[-1] - 90.0) < 0.5
    assert next(k for k, th in enumerate(trace) if th > 80.0) < 10  # fast: about 0.3 rad/cycle


def test_straight_step_response_stops_at_the_stop_point() -> None:
    motors, ctrl, x = MotorModel(), StraightController(Gains()), 0.0
    positions = []
    for _ in range(60):
        left, right = ctrl(2.0 - x, 0.0, 0.0)
        motors.step(left, right)
        x += motors.linear
        positions.append(x)
    assert abs(positions[-1] - 2.0) < 0.01
    assert max(positions) < 2.0 + 0.1  # no crash into a wall 0.4 beyond the centre
    assert positions[12] > 1.5  # full power most of the way


def test_small_adjustments_bring_the_robot_back_to_the_axis() -> None:
    """Driving east 0.2 left of the axis: the cross-track error must shrink without a large swing."""
    motors, ctrl = MotorModel(), StraightController(Gains())
    x, y, theta = 0.0, 0.2, 0.0
    for _ in range(60):
        left, right = ctrl(10.0 - x, y, math.degrees(theta))
        motors.step(left, right)
        x += motors.linear * math.cos(theta)
        y += motors.linear * math.sin(theta)
        theta += motors.rotation
    assert abs(y) < 0.05
    assert abs(math.degrees(theta)) < 3.0


def test_reverse_drives_backwards_and_corrects_the_right_way() -> None:
    ctrl = StraightController(Gains())
    left, right = ctrl(1.0, 0.1, 0.0, reverse=True)
    assert left < 0 and right < 0
    assert right - left > 0  # left of the axis while reversing: turn left (rot > 0)
