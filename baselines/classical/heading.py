"""Heading estimation: a 3-state Kalman filter (θ, outL, outR) fusing the motor model with the compass.

The state follows the simulator's motor filter and pose update exactly (spec §3), which the
student slides decompose into

    θ'    = θ + (outR − outL)/2 + (inR − inL)/2
    outL' = outL/2 + inL/2,   outR' = outR/2 + inR/2

i.e. F = [[1, −½, ½], [0, ½, 0], [0, 0, ½]], B = [[−½, ½], [½, 0], [0, ½]], H = [1, 0, 0].
The motor noise is multiplicative (σ = 1.5 % of each new output) and enters θ through the same
outputs, so Q is built from it each cycle. R is the compass variance, (2° in radians)².
The innovation is wrapped to (−π, π] so headings near ±180° do not jump. filterpy's
``KalmanFilter`` holds the model and predicts; the scalar compass update is written out.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import KalmanFilter

from .control import clip

COMPASS_SIGMA_DEG = 2.0  # C4 CompassNoise
MOTOR_NOISE = 0.015  # C4 MotorsNoise 1.5 %


def wrap(angle: float) -> float:
    """Angle in (−π, π]."""
    angle = math.fmod(angle + math.pi, 2 * math.pi)
    if angle <= 0:
        angle += 2 * math.pi
    return angle - math.pi


class HeadingFilter:
    """Kalman filter on (θ, outL, outR); call ``predict`` with the inputs sent, ``update`` with the compass."""

    def __init__(self, compass_sigma_deg: float = COMPASS_SIGMA_DEG, motor_noise: float = MOTOR_NOISE) -> None:
        self.motor_noise = motor_noise
        kf = KalmanFilter(dim_x=3, dim_z=1, dim_u=2)
        kf.F = np.array([[1.0, -0.5, 0.5], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]])
        kf.B = np.array([[-0.5, 0.5], [0.5, 0.0], [0.0, 0.5]])
        kf.H = np.array([[1.0, 0.0, 0.0]])
        kf.R = np.array([[math.radians(compass_sigma_deg) ** 2]])
        self.kf = kf
        self._u = np.zeros((2, 1))  # reused buffers: no per-step allocation for inputs and Q
        self.reset(0.0)

    def reset(self, theta: float) -> None:
        self.kf.x = np.array([[theta], [0.0], [0.0]])
        self.kf.P = np.diag([self.kf.R[0, 0], 1e-12, 1e-12])
        self.kf.Q = np.zeros((3, 3))

    @property
    def theta(self) -> float:
        return float(self.kf.x[0, 0])

    def predict(self, in_left: float, in_right: float) -> None:
        in_left, in_right = clip(in_left), clip(in_right)
        x = self.kf.x
        sl = (self.motor_noise * (in_left + x[1, 0]) / 2) ** 2
        sr = (self.motor_noise * (in_right + x[2, 0]) / 2) ** 2
        q = self.kf.Q  # noise w = [wR − wL, wL, wR] on the new outputs
        q[0, 0], q[0, 1], q[0, 2] = sl + sr, -sl, sr
        q[1, 0], q[1, 1], q[1, 2] = -sl, sl, 0.0
        q[2, 0], q[2, 1], q[2, 2] = sr, 0.0, sr
        self._u[0, 0], self._u[1, 0] = in_left, in_right
        self.kf.predict(u=self._u)
        x[0, 0] = wrap(x[0, 0])

    def update(self, compass_deg: float) -> None:
        """The Kalman update for the scalar compass measurement, with the innovation wrapped.

        These are filterpy's update equations with H = [1, 0, 0] written out: S = P₀₀ + R,
        K = P[:, 0]/S, x += K·y, P −= K·P[0, :]. filterpy's generic ``update`` (matrix inverse,
        deep copies) costs more than the whole rest of the agent's cycle.
        """
        kf = self.kf
        x, p = kf.x, kf.P
        y = wrap(math.radians(compass_deg) - x[0, 0])
        gain = p[:, 0] / (p[0, 0] + kf.R[0, 0])
        x[:, 0] += gain * y
        kf.P = p - np.outer(gain, p[0, :])
        x[0, 0] = wrap(x[0, 0])
