"""Checks of the env's keyword arguments: one function per argument, each raising ``ValueError`` naming it.

``CiberRatoEnv.__init__`` calls these before it builds anything, so a bad argument fails at
``gym.make`` with a message that names the argument and the accepted values, rather than deep in
the simulator (``cannot convert float NaN to integer``) or never (a negative noise σ).
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..constants import GPS_OFFSET_RANGE, NUM_IR_SENSORS
from ..formats.params import NOISE_FIELDS, param_problem

# The parameters ``noise=`` may override: the noise terms of §6.1 (``noise_free=True`` sets them
# to their noise-free values), from the parameters' one list.
NOISE_KEYS = NOISE_FIELDS


def _finite_number(value: Any, what: str) -> float:
    """``value`` as a float; a bool, a non-number, NaN or ±inf is refused naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{what} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return number


def check_noise(noise: Mapping[str, Any] | None) -> dict[str, float]:
    """``noise=``: a mapping of known noise names to finite σ ≥ 0 (probabilities in [0, 1])."""
    if noise is None:
        return {}
    if not isinstance(noise, Mapping):
        raise ValueError(f"noise must be a dict such as {{'motors_noise': 0.0}}, got {noise!r}")
    unknown = sorted(str(k) for k in noise if k not in NOISE_KEYS)
    if unknown:
        raise ValueError(f"noise: unknown key(s) {unknown}; choose from {list(NOISE_KEYS)}")
    checked: dict[str, float] = {}
    for key, value in noise.items():
        number = _finite_number(value, f"noise[{key!r}]")
        problem = param_problem(key, number)  # the parameters' own range rule (docs/limits.md)
        if problem is not None:
            raise ValueError(f"noise[{key!r}]={value!r} {problem}")
        checked[key] = number
    return checked


def check_gps_offset(gps_offset: Sequence[Any] | None) -> tuple[float, float] | None:
    """``gps_offset=``: ``None`` (drawn per episode, §5.4) or two finite numbers in [0, 1000)."""
    if gps_offset is None:
        return None
    if isinstance(gps_offset, (str, bytes)) or not isinstance(gps_offset, Sequence) or len(gps_offset) != 2:
        raise ValueError(f"gps_offset must be None or a pair (x, y) of numbers, got {gps_offset!r}")
    pair = tuple(_finite_number(v, f"gps_offset[{k}]") for k, v in enumerate(gps_offset))
    for k, value in enumerate(pair):
        if not 0.0 <= value < GPS_OFFSET_RANGE:
            limit = f"[0, {GPS_OFFSET_RANGE:g})"
            raise ValueError(f"gps_offset[{k}] must lie in {limit}, as the simulator's offsets do, got {value!r}")
    return pair  # type: ignore[return-value]


def check_ir_angles(ir_angles: Sequence[Any]) -> tuple[float, ...]:
    """``ir_angles=``: 1 to 4 finite mounting angles in degrees (the robot has 4 IR sensors, §5.2)."""
    if isinstance(ir_angles, (str, bytes)) or not isinstance(ir_angles, Sequence):
        raise ValueError(f"ir_angles must be a sequence of angles in degrees, got {ir_angles!r}")
    if not 1 <= len(ir_angles) <= NUM_IR_SENSORS:
        raise ValueError(f"ir_angles must hold 1 to {NUM_IR_SENSORS} angles (one per IR sensor), got {len(ir_angles)}")
    return tuple(_finite_number(a, f"ir_angles[{k}]") for k, a in enumerate(ir_angles))


def check_flag(name: str, value: Any, optional: bool = False) -> bool | None:
    """A boolean argument (``noise_free=``, ``gps=``); ``optional`` also allows ``None``."""
    if value is None and optional:
        return None
    if isinstance(value, bool) or type(value).__name__ == "bool_":  # numpy's bool too
        return bool(value)
    allowed = "True, False or None" if optional else "True or False"
    raise ValueError(f"{name} must be {allowed}, got {value!r}")


def check_file_argument(name: str, value: Any, parsed: type) -> Any:
    """``lab=``/``grid=``/``params=``: ``None``, a path, XML text or an already parsed ``parsed`` object."""
    if value is None or isinstance(value, (str, bytes, os.PathLike, parsed)):
        return value
    raise ValueError(f"{name} must be a file path, XML text or a {parsed.__name__}, got {type(value).__name__}")


def check_weights(weights: Mapping[str, Any], known: Mapping[str, float], task: str) -> dict[str, float]:
    """``reward_weights=``: known term names (``known``) to finite numbers (a NaN weight makes every reward NaN)."""
    if not isinstance(weights, Mapping):
        raise ValueError(f"reward_weights must be a dict such as {{'explore': 1.0}}, got {weights!r}")
    unknown = sorted(str(k) for k in weights if k not in known)
    if unknown:
        raise ValueError(f"unknown reward term(s) {unknown}; {task} has {sorted(known)}")
    return {key: _finite_number(value, f"reward_weights[{key!r}]") for key, value in weights.items()}


def check_scoring(scoring: Any, modes: Sequence[int]) -> int | None:
    """``scoring=``: ``None`` (the challenge's own mode) or one of the live scoring ``modes`` (§8)."""
    if scoring is None:
        return None
    if isinstance(scoring, bool) or not isinstance(scoring, numbers.Integral) or int(scoring) not in modes:
        raise ValueError(
            f"scoring must be None or one of the scoring modes {min(modes)}-{max(modes)} (§8), got {scoring!r}"
        )
    return int(scoring)


_FLOAT32 = np.dtype(np.float32)  # a Box action's dtype (numpy's builtin dtypes are singletons)


def check_action(action: Any, n: int) -> list[float]:
    """A ``step`` action: ``n`` finite real numbers, shape ``(n,)`` (a list, tuple or array).

    Refused with a ``ValueError`` naming what is wrong: another shape (``(3, 1)``), text,
    complex numbers (numpy would drop their imaginary part), NaN or infinity.
    """
    if type(action) is np.ndarray:  # the common case (a Box sample): nothing to convert
        array = action
        if array.dtype is _FLOAT32 and array.shape == (n,):
            # A Box sample, in one test (~0.4 µs less a step). A sum of float32 values cannot
            # overflow a double: it is finite iff they all are (NaN and ±inf carry through).
            values = array.tolist()
            if not math.isfinite(sum(values)):
                raise ValueError(f"action contains NaN or infinity: {values}")
            return values
    elif isinstance(action, (str, bytes)):
        raise ValueError(f"action must be {n} numbers (shape ({n},)), got text {action!r}")
    else:
        try:
            array = np.asarray(action)
        except ValueError:  # ragged nesting
            raise ValueError(f"action must be {n} numbers (shape ({n},)), got {action!r}") from None
    dtype = array.dtype
    if dtype.kind not in "iuf":
        raise ValueError(f"action must hold real numbers, got dtype {dtype} ({action!r})")
    if array.shape != (n,):
        raise ValueError(f"action must have shape ({n},), got shape {array.shape}")
    # float16/32/64 widen to Python floats exactly as astype(float64) would: tolist() alone
    # is a fifth of the cost (~1 us a step); integers still become floats.
    values = array.tolist() if dtype.char in "efd" else array.astype(np.float64).tolist()
    if not all(map(math.isfinite, values)):
        raise ValueError(f"action contains NaN or infinity: {values}")
    return values
