"""Dead reckoning with the simulator's own movement model, driven by the agent's own commands.

Spec §3: each wheel's output is out = (in + out_prev)/2 with in clipped to ±0.15; the centre
moves by lin = (outL + outR)/2 along the *old* heading; a collision keeps x, y (only rotation).
"""

from __future__ import annotations

import math

from .control import clip


class MotorModel:
    """The noise-free motor filter of one robot: expected wheel outputs from the inputs sent."""

    __slots__ = ("out_left", "out_right")

    def __init__(self) -> None:
        self.out_left = self.out_right = 0.0

    def step(self, in_left: float, in_right: float) -> tuple[float, float]:
        self.out_left = (clip(in_left) + self.out_left) / 2
        self.out_right = (clip(in_right) + self.out_right) / 2
        return self.out_left, self.out_right

    @property
    def linear(self) -> float:
        return (self.out_left + self.out_right) / 2

    @property
    def rotation(self) -> float:
        """Rotation of the last cycle in radians (the wheel base is 1)."""
        return self.out_right - self.out_left


class Odometry:
    """Position relative to the start (units, y up) integrated from the commands."""

    __slots__ = ("x", "y", "motors")

    def __init__(self) -> None:
        self.x = self.y = 0.0
        self.motors = MotorModel()

    def reset(self) -> None:
        self.x = self.y = 0.0
        self.motors = MotorModel()

    def step(self, in_left: float, in_right: float, theta_old: float, collided: bool = False) -> None:
        """Advance one cycle; ``theta_old`` is the heading before this move (translate first)."""
        self.motors.step(in_left, in_right)
        if collided:  # the simulator commits only the rotation of a colliding move
            return
        lin = self.motors.linear
        self.x += lin * math.cos(theta_old)
        self.y += lin * math.sin(theta_old)
