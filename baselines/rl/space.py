"""The search space: a vector in [-1, 1]ⁿ ↔ the classical agent's gains *and* structural parameters.

Components ``0 … 7`` are the eight gains (``baselines.rl.gains``: log scales, 0 = the hand value);
the rest are the ``AgentConfig`` fields in field order (``PARAM_NAMES``), each mapped piecewise
over its documented range (``baselines.classical.config.RANGES``): u ∈ [−1, 0] runs from the low end
to the default, u ∈ [0, 1] from the default to the high end, linearly or on a log scale, rounded
for integer parameters. So u = 0 is *exactly* today's structure for every structural component,
and ``HAND_VECTOR`` (0 everywhere except KD and KDR at −1, their hand value 0) is the hand set,
for every optimiser alike.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any

import numpy as np

from baselines.classical.config import CONFIG_NAMES, RANGES, AgentConfig, ParamRange, parameter_set
from baselines.classical.control import Gains

from .gains import GAIN_NAMES, action_to_gains, gains_to_action

DEFAULT = AgentConfig()
PARAM_NAMES: tuple[str, ...] = GAIN_NAMES + CONFIG_NAMES
DIM = len(PARAM_NAMES)


def _scale(r: ParamRange, a: float, b: float, t: float) -> float:
    """The point a fraction t ∈ [0, 1] from a to b on the range's scale."""
    if r.log and a > 0 and b > 0:
        return a * (b / a) ** t
    return a + (b - a) * t


def _unscale(r: ParamRange, a: float, b: float, v: float) -> float:
    if a == b:
        return 0.0
    if r.log and a > 0 and b > 0:
        return math.log(v / a) / math.log(b / a)
    return (v - a) / (b - a)


def component_value(r: ParamRange, u: float) -> float | int:
    """The parameter value of one vector component (clipped to [−1, 1])."""
    u = min(1.0, max(-1.0, float(u)))
    default = getattr(DEFAULT, r.name)
    value = _scale(r, default, r.high, u) if u >= 0 else _scale(r, default, r.low, -u)
    return math.floor(value + 0.5) if r.integer else float(value)  # halves round up: u = ±0.5 moves 0/1 flags


def component_vector(r: ParamRange, value: float) -> float:
    """The component that maps to ``value`` (clipped to the range); inverse of ``component_value``."""
    default = getattr(DEFAULT, r.name)
    value = min(r.high, max(r.low, float(value)))
    u = _unscale(r, default, r.high, value) if value >= default else -_unscale(r, default, r.low, value)
    return float(min(1.0, max(-1.0, u)))


def vector_to_params(vector: Any) -> tuple[Gains, AgentConfig]:
    """The (gains, structure) of a vector of ``DIM`` components in ``PARAM_NAMES`` order."""
    v = np.asarray(vector, dtype=np.float64).reshape(-1)
    if v.shape != (DIM,):
        raise ValueError(f"expected {DIM} components ({', '.join(PARAM_NAMES)}), got shape {v.shape}")
    n = len(GAIN_NAMES)
    values: dict[str, Any] = {r.name: component_value(r, u) for r, u in zip(RANGES, v[n:])}
    config = AgentConfig(**values)
    return action_to_gains(v[:n]), config


def params_to_vector(gains: Gains, config: AgentConfig) -> np.ndarray:
    structure = [component_vector(r, getattr(config, r.name)) for r in RANGES]
    return np.concatenate([gains_to_action(gains), np.array(structure, dtype=np.float64)])


HAND_VECTOR = params_to_vector(Gains(), DEFAULT)


def params_to_dict(gains: Gains, config: AgentConfig) -> dict[str, float]:
    """One flat dict: gain names and structural names (they never clash)."""
    return {**asdict(gains), **asdict(config)}


# (gains, structure) from a flat dict with some or all names; missing ones keep the hand value.
params_from_dict = parameter_set
