"""Motor controllers: a PD for rotations in place, a P for straight runs, and the small-adjustments
controller that holds the run's cross-track axis (plus a heading hold), all tuned by one ``Gains``.

Every controller outputs motor *power* in simulator units (±``MAX_POWER`` = ±0.15), i.e. what the
student agent sent with ``driveMotors``; the agent divides by ``MAX_POWER`` to get the env action.
Errors are in the units named per gain (robot diameters, degrees) and derivatives are per cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from ciberrato_gym.constants import MAX_POWER  # the simulator clips motor inputs to ±MAX_POWER (spec §3.1)


@dataclass(frozen=True)
class Gains:
    """Controller gains; the defaults are the student agent's hand-tuned values (seed slides).

    * ``kp``, ``kd`` — straight run (P/PD): forward power per unit of distance left to the stop
      point, and per unit/cycle of its change. With ``kp`` 0.35 the robot runs at full power until
      0.43 units before the stop point, then slows down proportionally.
    * ``kpss``, ``kdss`` — small adjustments: differential power (right minus left, halved) per
      unit of cross-track error from the run's axis, and per unit/cycle of its change; keeps the
      robot on the line through the cell centres so odometry errors do not accumulate sideways.
    * ``kps``, ``kds`` — rotation in place (PD): wheel power per degree of heading error and per
      degree/cycle of its change.
    * ``kpr``, ``kdr`` — heading hold while driving (the "recalibration" controller): differential
      power per degree of heading error from the run's axis, and per degree/cycle of its change.
    """

    kp: float = 0.35
    kd: float = 0.0
    kpss: float = 0.1
    kdss: float = 0.01
    kps: float = 0.02
    kds: float = 3e-5
    kpr: float = 0.008
    kdr: float = 0.0


GAIN_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Gains))


def clip(value: float, limit: float = MAX_POWER) -> float:
    return -limit if value < -limit else limit if value > limit else value


class PD:
    """u = kp·e + kd·(e − e_prev); the derivative is 0 on the first call after ``reset``."""

    __slots__ = ("kp", "kd", "_prev")

    def __init__(self, kp: float, kd: float) -> None:
        self.kp, self.kd = kp, kd
        self._prev: float | None = None

    def reset(self) -> None:
        self._prev = None

    def __call__(self, error: float) -> float:
        derivative = 0.0 if self._prev is None else error - self._prev
        self._prev = error
        return self.kp * error + self.kd * derivative


def wheels(forward: float, turn: float, keep_turn: bool = True) -> tuple[float, float]:
    """(left, right) powers for a forward and a differential part; the turn part wins on saturation.

    Shifting both wheels by the excess keeps the requested rotation, which is what stops the
    robot drifting into a wall when the straight controller asks for full power. With
    ``keep_turn=False`` each wheel is clipped on its own, so the robot arcs instead.
    """
    turn = clip(turn)
    left, right = forward - turn, forward + turn
    excess = max(abs(left), abs(right)) - MAX_POWER
    if excess > 0 and keep_turn:
        shift = excess if forward > 0 else -excess
        left, right = left - shift, right - shift
    return clip(left), clip(right)


class RotationController:
    """PD on the heading error = target − heading (degrees): turn in place, left = −u, right = +u."""

    def __init__(self, gains: Gains) -> None:
        self.pd = PD(gains.kps, gains.kds)

    def reset(self) -> None:
        self.pd.reset()

    def __call__(self, heading_error_deg: float, forward: float = 0.0) -> tuple[float, float]:
        """Wheel powers; ``forward`` rolls the robot on while it turns (an arc: the outer wheel saturates)."""
        return wheels(forward, clip(self.pd(heading_error_deg)), keep_turn=False)


class StraightController:
    """P(D) on the distance to the stop point, plus small adjustments and a heading hold.

    ``distance`` is signed along the run's axis; ``cross_track`` is the offset to the left of the
    axis (in the robot's heading frame); ``heading_error_deg`` is the heading minus the run's axis.
    ``reverse`` drives backwards (heading opposite to the run), which flips the sign of the
    forward power and of the cross-track correction.
    """

    def __init__(self, gains: Gains) -> None:
        self.run = PD(gains.kp, gains.kd)
        self.adjust = PD(gains.kpss, gains.kdss)
        self.hold = PD(gains.kpr, gains.kdr)

    def reset(self) -> None:
        self.run.reset()
        self.adjust.reset()
        self.hold.reset()

    def __call__(
        self,
        distance: float,
        cross_track: float,
        heading_error_deg: float,
        reverse: bool = False,
        limit: float = 1.0,
        turn_offset: float = 0.0,
    ) -> tuple[float, float]:
        """``limit`` caps the forward power (fraction of MAX_POWER); ``turn_offset`` is a feed-forward
        differential power, e.g. the constant turn of an arc whose path the errors refer to."""
        sign = -1.0 if reverse else 1.0
        forward = sign * clip(self.run(distance), MAX_POWER * limit)
        # Moving forwards a robot left of the axis must turn right; backwards it must turn left.
        turn = turn_offset - sign * self.adjust(cross_track) - self.hold(heading_error_deg)
        return wheels(forward, turn)
