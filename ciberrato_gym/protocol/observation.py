"""The one observation builder: a robot's :class:`~ciberrato_gym.physics.robot.Measures` as
the Gymnasium env's observation dict.

The env (:class:`ciberrato_gym.envs.CiberRatoEnv`) and UDP agents (the classical client) both
call :func:`measures_to_obs`, so an agent sees the same arrays whether it is stepped in-process
or fed the server's datagrams (the env, where no sensor is requestable, by
:func:`readings_to_obs`: the same builder on the readings those Measures would copy). A sensor
the Measures leave out (not requested, §5.1) reads as the value of "nothing": IR 0, compass 0,
beacon not visible, ground 0 (no target), no collision. :func:`measures_to_obs_batch` stacks
many robots' observations (the vector env's batch); all call the same per-key rules (``_ir``,
``_beacons``, …), one row each.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import chain
from operator import attrgetter
from typing import Any

import numpy as np

from ..constants import LINE_SENSOR_ELEMENTS
from ..formats.params import SimParams
from ..physics.robot import Measures, Robot


@dataclass(frozen=True)
class ObsLayout:
    """Which keys an observation has and their lengths (what the env's observation space says)."""

    n_ir: int
    n_beacons: int = 0  # 0: no ``beacons``/``beacon_visible`` keys
    compass: bool = True
    gps: bool = False
    line: bool = False

    @classmethod
    def from_spaces(cls, spaces: Mapping[str, Any]) -> ObsLayout:
        """The layout of an observation space's sub-spaces (anything with ``.shape`` by key)."""
        return cls(
            n_ir=int(spaces["ir"].shape[0]),
            n_beacons=int(spaces["beacons"].shape[0]) if "beacons" in spaces else 0,
            compass="compass" in spaces,
            gps="gps" in spaces,
            line="line" in spaces,
        )

    @classmethod
    def from_params(cls, params: SimParams, n_ir: int, n_beacons: int, line: bool = False) -> ObsLayout:
        """The layout the env gives a run of these parameters (as a client learns them from the Reply)."""
        return cls(n_ir, n_beacons if params.beacon_sensor else 0, params.compass_sensor, params.gps, line)


def measures_to_obs(m: Measures, layout: ObsLayout) -> dict[str, Any]:
    """The observation dict of one Measures: float32/int8 arrays, ``ground`` and ``collision`` ints.

    Called once per env step: the common case (every sensor sent) takes no per-element loop but
    the beacons' one. Each key's value is the row rule :func:`measures_to_obs_batch` stacks, so
    both agree. Every array is new (an agent may keep an observation across steps).
    """
    return _obs(m.ir, m.ground, m.collision, m.compass, m.beacons, m.beacon_sent, m.gps, m.line, layout)


def readings_to_obs(robot: Robot, layout: ObsLayout) -> dict[str, Any]:
    """:func:`measures_to_obs` of the robot's Measures, read off the robot itself: only when
    ``physics.simulator.readings_are_measures`` (no sensor requestable), where
    ``Simulator.measures`` copies each reading as the robot holds it (the env's step saves
    building a Measures, ~2 µs), and with the layout of the env's observation space (its keys
    are the sensors the parameters switch on, the ones those Measures carry)."""
    r = robot  # the fields of _READINGS (the batch's map), read directly: one robot a step
    return _obs(r.ir, r.ground, r.collision_reading, r.compass, r.beacons, None, r.gps, r.line, layout)


def _obs(
    ir: Sequence[float | None],
    ground: int | None,
    collision: bool | None,
    compass: int | None,
    beacons: Sequence[int | None] | None,
    beacon_sent: Sequence[bool] | None,
    gps: tuple[float, float] | None,
    line: str,
    layout: ObsLayout,
) -> dict[str, Any]:
    """The observation of one robot's sent readings (Measures' fields, ``beacon_sent`` None: all)."""
    array = np.array  # positional dtypes and a local: ~0.1 µs an array, 4 to 6 arrays a step
    obs: dict[str, Any] = {
        "ir": array(_ir(ir, layout.n_ir), _F32),
        "ground": _ground(ground),
        "collision": _collision(collision),
    }
    if layout.compass:
        obs["compass"] = array(_compass(compass), _F32)
    if layout.n_beacons:
        readings, visible = _beacons(beacons, beacon_sent, layout.n_beacons)
        obs["beacons"], obs["beacon_visible"] = array(readings, _F32), array(visible, _I8)
    if layout.gps:
        obs["gps"] = array(_gps(gps), _F32)
    if layout.line:
        obs["line"] = array(_line(line), _I8)
    return obs


# dtype objects, not the scalar types: np.array converts a type to its dtype at each call (~0.05 µs).
_F32, _I8 = np.dtype(np.float32), np.dtype(np.int8)


def measures_to_obs_batch(ms: Sequence[Measures], layout: ObsLayout) -> dict[str, np.ndarray]:
    """The observations of many Measures as one fresh array per key, row ``i`` being
    ``measures_to_obs(ms[i], layout)`` (what Gymnasium's ``batch_space`` of the env's space
    holds: ``ground`` and ``collision`` as int64, the rest as in the scalar observation).

    One array per key over the rows' values, instead of one per row and key.
    """
    return _obs_batch(ms, layout, _MEASURES)


def readings_to_obs_batch(robots: Sequence[Robot], layout: ObsLayout) -> dict[str, np.ndarray]:
    """:func:`measures_to_obs_batch` of the robots' Measures, read off the robots themselves: only
    when ``physics.simulator.readings_are_measures`` (no sensor requestable), where
    ``Simulator.measures`` copies each reading as the robot holds it (the vector env saves
    building N Measures)."""
    return _obs_batch(robots, layout, _READINGS)


# Where each Measures field is read: a Measures itself, or the robot whose readings it copies.
_MEASURES = {name: name for name in ("ir", "ground", "collision", "compass", "beacons", "beacon_sent", "gps", "line")}
_READINGS = {**_MEASURES, "collision": "collision_reading", "beacon_sent": ""}  # "": all sent


def _obs_batch(items: Sequence[Any], layout: ObsLayout, fields: dict[str, str]) -> dict[str, np.ndarray]:
    def column(name: str) -> list[Any]:
        return list(map(attrgetter(fields[name]), items)) if fields[name] else [None] * len(items)

    n_ir = layout.n_ir
    obs: dict[str, np.ndarray] = {
        "ir": _stack([_ir(v, n_ir) for v in column("ir")], n_ir, np.float32),
        "ground": np.fromiter(map(_ground, column("ground")), dtype=np.int64, count=len(items)),
        "collision": np.fromiter(map(_collision, column("collision")), dtype=np.int64, count=len(items)),
    }
    if layout.compass:
        obs["compass"] = _stack(list(map(_compass, column("compass"))), 1, np.float32)
    if layout.n_beacons:
        n_b = layout.n_beacons
        pairs = [_beacons(v, sent, n_b) for v, sent in zip(column("beacons"), column("beacon_sent"))]
        obs["beacons"] = _stack([p[0] for p in pairs], n_b, np.float32)
        obs["beacon_visible"] = _stack([p[1] for p in pairs], n_b, np.int8)
    if layout.gps:
        obs["gps"] = _stack(list(map(_gps, column("gps"))), 2, np.float32)
    if layout.line:
        obs["line"] = _stack(list(map(_line, column("line"))), LINE_SENSOR_ELEMENTS, np.int8)
    return obs


def _stack(rows: list[Sequence[Any]], width: int, dtype: type[np.generic]) -> np.ndarray:
    """``np.array(rows, dtype)`` for rows of ``width`` values each (the rules below give that
    many), by one ``fromiter`` over their values: the same casts, about half the time."""
    values = chain.from_iterable(rows)
    return np.fromiter(values, dtype=dtype, count=len(rows) * width).reshape(len(rows), width)


# --- one sensor's reading as it is sent: the rules both builders share -------------------------


def _ir(ir: Sequence[float | None], n: int) -> Sequence[float]:
    """``n`` IR readings: those not sent (or missing) read 0, extra ones are dropped."""
    if len(ir) != n or None in ir:
        return tuple(0.0 if v is None else v for v in (*ir[:n], *(None,) * (n - len(ir))))
    return ir  # type: ignore[return-value]  # no None: checked just above


def _ground(ground: int | None) -> int:
    """0: no target (or not sent), k + 1: on target k."""
    return (-1 if ground is None else ground) + 1


def _collision(collision: bool | None) -> int:
    return 1 if collision else 0


def _compass(compass: int | None) -> tuple[float]:
    return (0 if compass is None else compass,)


def _gps(gps: tuple[float, float] | None) -> tuple[float, float]:
    return gps or (0.0, 0.0)


def _line(line: str) -> list[bool]:
    """The line sensor's elements, padded with ``0`` or cut to LINE_SENSOR_ELEMENTS."""
    if len(line) != LINE_SENSOR_ELEMENTS:
        line = line.ljust(LINE_SENSOR_ELEMENTS, "0")[:LINE_SENSOR_ELEMENTS]
    return [c == "1" for c in line]


def _beacons(
    values: Sequence[int | None] | None, sent: Sequence[bool] | None, n: int
) -> tuple[list[float], list[bool]]:
    """Readings (0 when not visible or not sent) and visibility flags of ``n`` beacons
    (``sent``: per beacon whether it was sent; ``None``: all)."""
    values = values or ()
    if len(values) != n or (sent is not None and False in sent):
        flags = sent or (True,) * len(values)
        padded = [v if k < len(flags) and flags[k] else None for k, v in enumerate(values[:n])]
        values = (*padded, *(None,) * (n - len(padded)))
    # One loop for both lists: two comprehensions cost ~0.5 µs more a step (4 beacons).
    readings: list[float] = []
    visible: list[bool] = []
    for v in values:
        readings.append(0.0 if v is None else v)
        visible.append(v is not None)
    return readings, visible
