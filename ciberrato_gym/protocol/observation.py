"""The one observation builder: a robot's :class:`~ciberrato_gym.physics.robot.Measures` as
the Gymnasium env's observation dict.

The env (:class:`ciberrato_gym.envs.CiberRatoEnv`) and UDP agents (the classical client) both
call :func:`measures_to_obs`, so an agent sees the same arrays whether it is stepped in-process
or fed the server's datagrams. A sensor the Measures leave out (not requested, §5.1) reads as
the value of "nothing": IR 0, compass 0, beacon not visible, ground 0 (no target), no collision.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..constants import LINE_SENSOR_ELEMENTS
from ..formats.params import SimParams
from ..physics.robot import Measures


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

    Called once per env step: the common case (every sensor sent) takes no per-element loop.
    """
    ir = m.ir
    if len(ir) != layout.n_ir or None in ir:
        ir = tuple(0.0 if v is None else v for v in (*ir[: layout.n_ir], *(None,) * (layout.n_ir - len(ir))))
    obs: dict[str, Any] = {
        "ir": np.array(ir, dtype=np.float32),
        "ground": (-1 if m.ground is None else m.ground) + 1,
        "collision": 1 if m.collision else 0,
    }
    if layout.compass:
        obs["compass"] = np.array([0 if m.compass is None else m.compass], dtype=np.float32)
    if layout.n_beacons:
        obs["beacons"], obs["beacon_visible"] = _beacons(m, layout.n_beacons)
    if layout.gps:
        obs["gps"] = np.array(m.gps or (0.0, 0.0), dtype=np.float32)
    if layout.line:
        line = (
            m.line
            if len(m.line) == LINE_SENSOR_ELEMENTS
            else m.line.ljust(LINE_SENSOR_ELEMENTS, "0")[:LINE_SENSOR_ELEMENTS]
        )
        obs["line"] = np.array([c == "1" for c in line], dtype=np.int8)
    return obs


def _beacons(m: Measures, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Readings (0 when not visible or not sent) and visibility flags of ``n`` beacons."""
    values = m.beacons or ()
    sent = m.beacon_sent
    if len(values) != n or (sent is not None and False in sent):
        flags = sent or (True,) * len(values)
        padded = [v if k < len(flags) and flags[k] else None for k, v in enumerate(values[:n])]
        values = (*padded, *(None,) * (n - len(padded)))
    readings = [0.0 if v is None else v for v in values]
    return np.array(readings, dtype=np.float32), np.array([v is not None for v in values], dtype=np.int8)
