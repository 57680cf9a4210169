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
    """The observation dict of one Measures: float32/int8 arrays, ``ground`` and ``collision`` ints."""
    ir = [0.0] * layout.n_ir
    for k, v in enumerate(m.ir[: layout.n_ir]):
        if v is not None:
            ir[k] = v
    obs: dict[str, Any] = {
        "ir": np.array(ir, dtype=np.float32),
        "ground": (-1 if m.ground is None else m.ground) + 1,
        "collision": int(bool(m.collision)),
    }
    if layout.compass:
        obs["compass"] = np.array([0 if m.compass is None else m.compass], dtype=np.float32)
    if layout.n_beacons:
        obs["beacons"], obs["beacon_visible"] = _beacons(m, layout.n_beacons)
    if layout.gps:
        obs["gps"] = np.array(m.gps or (0.0, 0.0), dtype=np.float32)
    if layout.line:
        obs["line"] = np.array(
            [c == "1" for c in m.line.ljust(LINE_SENSOR_ELEMENTS, "0")[:LINE_SENSOR_ELEMENTS]], dtype=np.int8
        )
    return obs


def _beacons(m: Measures, n: int) -> tuple[np.ndarray, np.ndarray]:
    values: list[int | None] = [None] * n
    sent = [False] * n
    for b, v in enumerate((m.beacons or ())[:n]):
        values[b] = v
        sent[b] = m.beacon_sent is None or (b < len(m.beacon_sent) and m.beacon_sent[b])
    seen = [v is not None and ok for v, ok in zip(values, sent)]
    readings = [float(v) if ok else 0.0 for v, ok in zip(values, seen)]  # type: ignore[arg-type]
    return np.array(readings, dtype=np.float32), np.array(seen, dtype=np.int8)
