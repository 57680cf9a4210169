"""Sensor models of spec §5: ideal values, noise, quantization and latency (requested sensors
are honoured where the Measures are built, ``Simulator.measures``).

Pure functions of the committed pose and the world, so the same code serves the Gymnasium
env, the UDP server and the trace replay. Noise comes in as standard-normal / uniform draws
already taken by the caller (a fixed number per cycle, ``robot.noise_draws``, drawn in blocks by
``simulator._Noise``).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Generic, TypeVar

from ..constants import (
    GPS_QUANTUM,
    IR_APERTURE,
    IR_QUANTUM,
    IR_SATURATION_DISTANCE,
    IR_SATURATION_VALUE,
    LINE_SENSOR_AHEAD,
    LINE_SENSOR_ELEMENTS,
    LINE_SENSOR_HALF_SPAN,
    LINE_SENSOR_SPACING,
    ROBOT_RADIUS,
)
from .world import World

_TWO_PI = 2 * math.pi
_DEG = 180.0 / math.pi
T = TypeVar("T")


def wrap_once(angle: float) -> float:
    """The simulator's single ±2π correction into (−π, π] (not a full modulo)."""
    if angle > math.pi:
        return angle - _TWO_PI
    if angle < -math.pi:
        return angle + _TWO_PI
    return angle


def quantize(value: float, quantum: float) -> float:
    """round_q(v), the rounding of IR and GPS values: round_0.1(v) = ⌊10v + 0.5⌋/10 (§5.2, §5.4).

    Computed as ⌊s·v + 0.5⌋/s with s = 1/q (exactly 10.0 for q = 0.1), the spec's multiply then
    divide; ``·q`` in place of ``/s`` would differ from it in the last bit.
    """
    steps = 1.0 / quantum
    return math.floor(steps * value + 0.5) / steps


def round_degrees(angle: float) -> int:
    """An angle in radians to whole degrees, C ``round`` (halves away from zero)."""
    deg = angle * _DEG
    return math.floor(deg + 0.5) if deg >= 0 else -math.floor(-deg + 0.5)  # floor of a float is an int


# --- obstacle (IR) sensors, §5.2 ---------------------------------------------------------------


def ir_distances(
    world: World,
    x: float,
    y: float,
    theta: float,
    angles: Sequence[float],
    others: Sequence[tuple[float, float]] = (),
) -> list[float]:
    """The cone distance d of each IR sensor: min of 3 rays, cone vertices and other robots.

    Polygon vertices count when their bearing from the sensor lies inside the ±30° cone (no
    occlusion test, as in the original): cos(bearing − φ) ≥ cos 30° ⇔ dot ≥ |v|·cos 30°. The
    rays go first, so the vertex index only has to look within the distance they found.
    """
    dists = [0.0] * len(angles)
    cone_rays = world.cone_ray_distance
    nearest_vertex = world.vertex_index.nearest_in_cone
    for k, alpha in enumerate(angles):
        phi = theta + alpha
        c, s = math.cos(phi), math.sin(phi)
        px, py = x + ROBOT_RADIUS * c, y + ROBOT_RADIUS * s
        d = nearest_vertex(px, py, c, s, cone_rays(px, py, phi, IR_APERTURE))
        if others:
            d = min([d] + [_robot_in_cone(px, py, c, s, ox, oy) for ox, oy in others])
        dists[k] = d
    return dists


def _robot_in_cone(px: float, py: float, c: float, s: float, ox: float, oy: float) -> float:
    """Distance from a sensor to another robot's disc as seen by the cone (§5.2 item 4)."""
    dx, dy = ox - px, oy - py
    dist = math.hypot(dx, dy)
    if dist <= ROBOT_RADIUS:
        return 0.0
    psi = abs(math.atan2(c * dy - s * dx, c * dx + s * dy))
    if psi <= IR_APERTURE:
        return dist - ROBOT_RADIUS
    excess = psi - IR_APERTURE
    if excess >= math.asin(ROBOT_RADIUS / dist):
        return math.inf
    lateral = dist * math.sin(excess)
    return dist * math.cos(excess) - math.sqrt(ROBOT_RADIUS**2 - lateral * lateral)


def ir_ideal(distance: float) -> float:
    """The noise-free, unquantized IR value at obstacle distance ``d``: 1/d, 100 at saturation (§5.2)."""
    return 1.0 / distance if distance > IR_SATURATION_DISTANCE else IR_SATURATION_VALUE


def ir_value(distance: float, noise: float) -> float:
    """Reported IR value: round_0.1(1/d + noise), 100 at saturation; no clamping (§5.2)."""
    return ir_values((distance,), (noise,), 1.0)[0]  # σ·z = 1.0·noise is noise, bit for bit


_IR_STEPS = 1.0 / IR_QUANTUM  # quantize's s for the IR quantum (the same float it computes)


def ir_values(distances: Sequence[float], normals: Sequence[float], sigma: float) -> list[float]:
    """The reported values of a robot's IR sensors, :func:`ir_value` of each distance with the
    noise σ·z of its standard normal: the rule's one implementation (§5.2).

    One loop over the sensors with ``ir_ideal`` and ``quantize`` written out: their two calls per
    sensor cost more than the arithmetic (about 1.5 µs a cycle of 4 sensors here).
    """
    steps, floor = _IR_STEPS, math.floor
    values = []
    for d, zk in zip(distances, normals):
        reading = (1.0 / d if d > IR_SATURATION_DISTANCE else IR_SATURATION_VALUE) + sigma * zk  # ir_ideal + noise
        values.append(floor(steps * reading + 0.5) / steps)  # quantize(reading, IR_QUANTUM)
    return values


# --- compass, GPS, beacons, ground, line --------------------------------------------------------


def compass_value(theta: float, noise_rad: float) -> int:
    """Compass in whole degrees, counter-clockwise from +x (§5.3)."""
    return round_degrees(wrap_once(theta + noise_rad))


def gps_value(coord: float, noise: float, offset: float) -> float:
    """One GPS coordinate: round_0.1(true + noise + offset) (§5.4)."""
    return quantize(coord + noise + offset, GPS_QUANTUM)


_HALF_PI = math.pi / 2


def beacon_values(
    x: float,
    y: float,
    theta: float,
    sights: Sequence[tuple[float, float, object]],
    hidden: Sequence[bool],
    normals: Sequence[float],
    scale: float,
    aperture: float,
) -> list[int | None]:
    """A robot's beacon readings (§5.5), in whole degrees in the robot frame, ``None`` for
    NotVisible: per beacon ``(bx, by, filter)`` of ``World.beacon_sights``, hidden when walls high
    enough stand between (``hidden``, counted only where the beacon has a filter), else the
    bearing (the original's ±90° for equal x) relative to θ, wrapped, plus the noise ``scale``·z,
    wrapped again, visible within ±``aperture``.

    The rule's one implementation: one loop per robot, the bearing inline (a call per beacon
    saved; with 4 beacons about 1 µs a cycle).
    """
    wrap, degrees, atan2 = wrap_once, round_degrees, math.atan2
    readings: list[int | None] = []
    for (bx, by, flt), blocked, zb in zip(sights, hidden, normals):
        if flt is not None and blocked:
            readings.append(None)
            continue
        bearing = (_HALF_PI if by > y else -_HALF_PI) if bx == x else atan2(by - y, bx - x)
        v = wrap(wrap(bearing - theta) + scale * zb)
        readings.append(degrees(v) if abs(v) <= aperture else None)
    return readings


def ground_value(x: float, y: float, targets: Sequence[tuple[float, float, float]]) -> int:
    """Index of the last target whose disc contains the robot with margin R (§5.6), else −1."""
    found = -1
    hypot = math.hypot  # a local: this loop runs for every target every cycle
    for i, (tx, ty, radius) in enumerate(targets):
        if hypot(x - tx, y - ty) <= radius - ROBOT_RADIUS:
            found = i
    return found


LINE_OFFSETS = tuple(
    (LINE_SENSOR_AHEAD, LINE_SENSOR_HALF_SPAN - LINE_SENSOR_SPACING * i) for i in range(LINE_SENSOR_ELEMENTS)
)
LINE_REACH = max(math.hypot(a, b) for a, b in LINE_OFFSETS)  # farthest element from the centre


def line_elements(world: World, x: float, y: float, theta: float) -> list[bool]:
    """True state of the 7 line-sensor elements: inside any polygon but the border (§5.7)."""
    c, s = math.cos(theta), math.sin(theta)
    return [world.inside_any_polygon(x + ax * c - ay * s, y + ax * s + ay * c) for ax, ay in LINE_OFFSETS]


def line_string(truth: Sequence[bool], uniforms: Sequence[float], true_prob: float) -> str:
    """Each element reports the truth with probability ``true_prob`` (§5.7)."""
    return "".join("1" if (t if u < true_prob else not t) else "0" for t, u in zip(truth, uniforms))


# --- latency ---------------------------------------------------------------------------------


class Delay(Generic[T]):
    """The latency FIFO of §5.1: a value reported L updates after it was measured."""

    def __init__(self, latency: int, default: T) -> None:
        self.queue: deque[T] = deque([default] * (latency + 1), maxlen=latency + 1)

    def push(self, value: T) -> T:
        """Push this cycle's measure and return the one to report now."""
        self.queue.append(value)
        return self.queue[0]
