"""The per-robot forms of the sensor rules (``sensors.ir_values``, ``sensors.beacon_values``)
against the rules as spec §5.2 and §5.5 state them, sensor by sensor."""

from __future__ import annotations

import math

import pymunk

from ciberrato_gym.physics import sensors as S


def test_ir_values_are_the_rounded_inverse_distance_plus_noise() -> None:
    """§5.2: round_0.1(1/d + σ·z) = ⌊10v + 0.5⌋/10, 100 at saturation (d ≤ 0.01), no clamping."""
    dists = [0.3, 2.0, 0.01, 0.005, 4.0]
    normals = [0.0, 1.0, 0.0, -2.0, -5.0]
    sigma = 0.1
    want = [math.floor(10 * ((1 / d if d > 0.01 else 100.0) + sigma * z) + 0.5) / 10 for d, z in zip(dists, normals)]
    assert S.ir_values(dists, normals, sigma) == want
    assert want == [3.3, 0.6, 100.0, 99.8, -0.2]  # saturated, then the noise; 0.25 − 0.5: no clamping
    assert [S.ir_value(d, sigma * z) for d, z in zip(dists, normals)] == want


def test_beacon_values_follow_the_bearing_wrap_and_aperture_rules() -> None:
    """§5.5: bearing − θ wrapped, plus the noise, wrapped, in whole degrees; NotVisible (None)
    outside ±aperture or when the beacon's walls hide it; equal x reads ±90°."""
    wall = pymunk.ShapeFilter(mask=1)
    sights = [
        (3.0, 5.0, None),  # equal x, above: +90° however the sight says
        (3.0, 1.0, None),  # equal x, below (and coinciding would be too): −90°
        (5.0, 4.0, wall),  # hidden by its walls
        (5.0, 3.0, None),  # no wall that high: the hidden flag does not count
        (1.0, 3.0 + 1e-12, None),  # straight behind: 180° − 30°, with noise
    ]
    hidden = [True, False, True, True, False]
    theta = math.radians(30.0)
    scale = math.radians(2.0)
    normals = [0.0, 0.5, 0.0, -1.0, 0.0]
    got = S.beacon_values(3.0, 3.0, theta, sights, hidden, normals, scale, math.pi)
    assert got == [60, -120 + 1, None, -30 - 2, 150]
    narrow = S.beacon_values(3.0, 3.0, theta, sights, hidden, normals, scale, math.radians(90.0))
    assert narrow == [60, None, None, -32, None]  # beyond ±90°: NotVisible


def test_beacon_values_wrap_once_past_half_a_turn() -> None:
    """The relative bearing and the noisy value are each wrapped once into (−π, π]."""
    theta = math.radians(-170.0)
    got = S.beacon_values(0.0, 0.0, theta, [(-1.0, 1.0, None)], [False], [0.0], 0.0, math.pi)
    assert got == [-55]  # 135° − (−170°) = 305°, wrapped once: −55°
