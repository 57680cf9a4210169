"""The wheel motor of spec §3.2: clipped input, first-order filter, multiplicative noise."""

from __future__ import annotations

from ..constants import MAX_POWER


def clip_power(value: float) -> float:
    """Motor inputs are clipped to ±MAX_POWER (0.15)."""
    return MAX_POWER if value > MAX_POWER else -MAX_POWER if value < -MAX_POWER else value


class Motor:
    """out_t = (0.5·in_t + 0.5·out_{t−1})·ν_t with ν_t ~ N(1, (MotorsNoise/100)²)."""

    __slots__ = ("input", "output", "sigma")

    def __init__(self, motors_noise: float) -> None:
        self.sigma = motors_noise / 100.0
        self.input = 0.0
        self.output = 0.0

    def set_input(self, value: float) -> None:
        self.input = clip_power(float(value))

    def update(self, z: float) -> float:
        """One cycle with standard-normal draw ``z``; returns the new (stored) output."""
        self.output = (0.5 * self.input + 0.5 * self.output) * (1.0 + self.sigma * z)
        return self.output
