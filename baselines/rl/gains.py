"""The gain mapping: an action in [-1, 1]⁸ ↔ a ``Gains`` of the classical agent, on log scales.

Action component order is ``GAIN_NAMES`` = the ``Gains`` field order (KP, KD, KPSS, KDSS, KPS, KDS,
KPR, KDR). A gain with a non-zero hand value *h* maps as ``g = h · 10^(a · DECADES)``: a = 0 is the
hand value exactly, a = ±1 is one decade above / below it. KD and KDR have hand value 0, which no
log scale around them reaches, so they map through ``t = (a + 1) / 2`` as
``g = top · (10^(ZERO_DECADES · t) − 1) / (10^ZERO_DECADES − 1)``: a = −1 is exactly 0 (the hand
value), a = +1 is ``top`` = 10 × the hand value of the paired P gain (KP, KPR), and the spacing is
logarithmic over ``ZERO_DECADES`` decades above ~``top``/1000. Every mapping is strictly increasing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from baselines.classical.control import GAIN_NAMES, Gains

HAND = Gains()
DECADES = 1.0  # non-zero hand gains range over hand/10 … hand×10
ZERO_DECADES = 3.0  # zero hand gains range over 0, then ~top/1000 … top
# The derivative gains whose hand value is 0 get a top value 10× their P partner's hand value.
ZERO_TOPS = {"kd": 10 * HAND.kp, "kdr": 10 * HAND.kpr}


@dataclass(frozen=True)
class GainRange:
    """How one action component maps to one gain (see the module docstring)."""

    name: str
    hand: float
    top: float | None = None  # set for gains whose hand value is 0

    def value(self, a: float) -> float:
        a = min(1.0, max(-1.0, float(a)))
        if self.top is None:
            return self.hand * 10.0 ** (a * DECADES)
        t = (a + 1.0) / 2.0
        return self.top * (10.0 ** (ZERO_DECADES * t) - 1.0) / (10.0**ZERO_DECADES - 1.0)

    def action(self, g: float) -> float:
        if self.top is None:
            a = np.log10(g / self.hand) / DECADES if g > 0 else -1.0
        else:
            a = 2.0 * np.log10(1.0 + max(g, 0.0) * (10.0**ZERO_DECADES - 1.0) / self.top) / ZERO_DECADES - 1.0
        return float(min(1.0, max(-1.0, a)))

    @property
    def bounds(self) -> tuple[float, float]:
        return self.value(-1.0), self.value(1.0)


RANGES: tuple[GainRange, ...] = tuple(GainRange(n, getattr(HAND, n), ZERO_TOPS.get(n)) for n in GAIN_NAMES)


def action_to_gains(action: np.ndarray | list[float]) -> Gains:
    """The ``Gains`` for an action (components clipped to [-1, 1])."""
    action = np.asarray(action, dtype=np.float64).reshape(-1)
    if action.shape != (len(RANGES),):
        raise ValueError(f"expected {len(RANGES)} action components, got shape {action.shape}")
    return Gains(**{r.name: r.value(a) for r, a in zip(RANGES, action)})


def gains_to_action(gains: Gains) -> np.ndarray:
    """The action that maps to ``gains`` (clipped to the ranges); the inverse of ``action_to_gains``."""
    return np.array([r.action(getattr(gains, r.name)) for r in RANGES], dtype=np.float64)


HAND_ACTION = gains_to_action(HAND)  # 0 for the six non-zero gains, −1 for KD and KDR


def gains_to_dict(gains: Gains) -> dict[str, float]:
    return asdict(gains)


def gains_from_dict(values: dict[str, float]) -> Gains:
    """``Gains`` from a dict with some or all field names (missing ones keep the hand value)."""
    unknown = set(values) - set(GAIN_NAMES)
    if unknown:
        raise ValueError(f"unknown gain names {sorted(unknown)}; expected {', '.join(GAIN_NAMES)}")
    return Gains(**{k: float(v) for k, v in values.items()})
