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
    """Kalman filter on (θ, outL, outR); call ``predict`` with the inputs sent, ``update`` with the compass.

    ``theta`` is the estimate as a float, kept beside filterpy's state (the agent reads it several
    times a cycle). The prediction leaves θ unwrapped (filterpy's ``predict`` makes a new state
    array); the compass update wraps the innovation and the result.
    """

    def __init__(self, compass_sigma_deg: float = COMPASS_SIGMA_DEG, motor_noise: float = MOTOR_NOISE) -> None:
        self.motor_noise = motor_noise
        kf = KalmanFilter(dim_x=3, dim_z=1, dim_u=2)
        kf.F = np.array([[1.0, -0.5, 0.5], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]])
        kf.B = np.array([[-0.5, 0.5], [0.5, 0.0], [0.0, 0.5]])
        kf.H = np.array([[1.0, 0.0, 0.0]])
        kf.R = np.array([[math.radians(compass_sigma_deg) ** 2]])
        self.kf = kf
        self._r = float(kf.R[0, 0])
        self._u = np.zeros((2, 1))  # reused buffers: no per-step allocation for inputs and Q
        self.theta = 0.0
        self.reset(0.0)

    def reset(self, theta: float) -> None:
        self.kf.x = np.array([[theta], [0.0], [0.0]])
        self.kf.P = np.diag([self.kf.R[0, 0], 1e-12, 1e-12])
        self.kf.Q = np.zeros((3, 3))
        self.theta = float(self.kf.x[0, 0])

    def predict(self, in_left: float, in_right: float) -> None:
        in_left, in_right = clip(in_left), clip(in_right)
        _, out_left, out_right = self.kf.x.ravel().tolist()
        sl = (self.motor_noise * (in_left + out_left) / 2) ** 2
        sr = (self.motor_noise * (in_right + out_right) / 2) ** 2
        q = self.kf.Q  # noise w = [wR − wL, wL, wR] on the new outputs
        q[0, 0], q[0, 1], q[0, 2] = sl + sr, -sl, sr
        q[1, 0], q[1, 1], q[1, 2] = -sl, sl, 0.0
        q[2, 0], q[2, 1], q[2, 2] = sr, 0.0, sr
        self._u[0, 0], self._u[1, 0] = in_left, in_right
        self.kf.predict(u=self._u)
        self.theta = float(self.kf.x[0, 0])

    def update(self, compass_deg: float) -> None:
        """The Kalman update for the scalar compass measurement, with the innovation wrapped.

        These are filterpy's update equations with H = [1, 0, 0] written out: S = P₀₀ + R,
        K = P[:, 0]/S, x += K·y, P −= K·P[0, :]. filterpy's generic ``update`` (matrix inverse,
        deep copies) costs more than the whole rest of the agent's cycle; on floats, each element
        is the one multiplication, division or subtraction numpy's elementwise form makes, so the
        result is the same to the bit.
        """
        kf = self.kf
        x0, x1, x2 = kf.x.ravel().tolist()
        (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = kf.P.tolist()
        y = wrap(math.radians(compass_deg) - x0)
        s = p00 + self._r
        k0, k1, k2 = p00 / s, p10 / s, p20 / s
        self.theta = wrap(x0 + k0 * y)
        x, p = kf.x, kf.P  # written in place: filterpy keeps its priors as copies
        x[0, 0], x[1, 0], x[2, 0] = self.theta, x1 + k1 * y, x2 + k2 * y
        p[0, 0], p[0, 1], p[0, 2] = p00 - k0 * p00, p01 - k0 * p01, p02 - k0 * p02
        p[1, 0], p[1, 1], p[1, 2] = p10 - k1 * p00, p11 - k1 * p01, p12 - k1 * p02
        p[2, 0], p[2, 1], p[2, 2] = p20 - k2 * p00, p21 - k2 * p01, p22 - k2 * p02
