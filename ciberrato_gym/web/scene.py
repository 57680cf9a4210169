"""What the page draws, as JSON-ready dicts: the lab, the start grid and one robot's state.

Both recorded runs and live viewer datagrams produce the same robot dict (``robot_state``),
so the page has one drawing path. Units are the spec's (robot diameters, y up, §1); headings
are in degrees as the files carry them.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

from ..constants import DEFAULT_CYCLE_TIME_MS, DEFAULT_SIM_TIME, IR_DEFAULT_ANGLES_DEG
from ..formats.errors import FormatError
from ..formats.grid import Grid
from ..formats.lab import Lab

UINT32 = 2**32
LED_ATTRS = ("EndLed", "ReturningLed", "VisitingLed")


@dataclass
class Run:
    """A recorded run: the scene, one frame per logged cycle, and what went wrong reading it.

    ``error`` is set when the file was only partly readable (truncated, a bad record): the
    frames read before the fault are kept, and the page shows the message.
    """

    source: str  # the file name shown on the page (never a path the page can ask for)
    kind: str  # "log" or "trace"
    lab: Lab
    grid: Grid | None = None
    sim_time: int = DEFAULT_SIM_TIME
    cycle_time_ms: int = DEFAULT_CYCLE_TIME_MS
    ir_angles_deg: tuple[float, ...] = IR_DEFAULT_ANGLES_DEG
    frames: list[dict[str, Any]] = field(default_factory=list)
    error: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "mode": "replay",
            "source": self.source,
            "kind": self.kind,
            "scene": scene_json(self.lab, self.grid, self.sim_time, self.cycle_time_ms, self.ir_angles_deg),
            "frames": self.frames,
            "error": self.error,
        }


def lab_json(lab: Lab) -> dict[str, Any]:
    """Name, size, walls (corners and height; height <= 0 is a painted line, §7.2), beacons, targets."""
    return {
        "name": lab.name,
        "width": lab.width,
        "height": lab.height,
        "walls": [{"corners": [list(c) for c in w.corners], "height": w.height} for w in lab.walls],
        "beacons": [{"x": b.x, "y": b.y, "height": b.height} for b in lab.beacons],
        "targets": [{"x": t.x, "y": t.y, "radius": t.radius} for t in lab.targets],
    }


def grid_json(grid: Grid | None) -> list[dict[str, float]]:
    return [] if grid is None else [{"x": p.x, "y": p.y, "dir": p.dir_deg} for p in grid.positions]


def scene_json(
    lab: Lab, grid: Grid | None, sim_time: int, cycle_time_ms: int, ir_angles_deg: tuple[float, ...]
) -> dict[str, Any]:
    return {
        "lab": lab_json(lab),
        "grid": grid_json(grid),
        "simTime": sim_time,
        "cycleTime": cycle_time_ms,
        "irAngles": list(ir_angles_deg),
    }


def signed_score(raw: str | None) -> float:
    """A Score attribute as a signed number: logs and viewer datagrams print the simulator's
    unsigned 32-bit score, so −100 reads 4294967196 (reference-logs/README.md)."""
    value = _float(raw, "Score")
    return value - UINT32 if value >= UINT32 / 2 else value


def _float(raw: str | None, what: str, default: float = 0.0) -> float:
    if raw is None:
        return default
    try:
        return float(raw)
    except ValueError:
        raise FormatError("record", f"{raw!r} is not a number", attribute=what) from None


def robot_state(robot: ET.Element, pose: ET.Element | None, scores: ET.Element) -> dict[str, Any]:
    """One robot's drawable state from a log record (``<Robot>``, ``<Pos>``, ``<Scores>``) or a
    viewer datagram (``<Robot …score attributes…>`` with ``<Position>``, §9.5)."""
    if pose is None:
        raise FormatError("record", "robot without a position", element="Robot")
    return {
        "id": int(_float(robot.get("Id"), "Id")),
        "name": robot.get("Name", ""),
        "state": robot.get("State", ""),
        "x": _float(pose.get("X"), "X"),
        "y": _float(pose.get("Y"), "Y"),
        "dir": _float(pose.get("Dir"), "Dir"),
        "score": signed_score(scores.get("Score")),
        "arrival": int(_float(scores.get("ArrivalTime"), "ArrivalTime")),
        "returning": int(_float(scores.get("ReturningTime"), "ReturningTime")),
        "collisions": int(_float(scores.get("Collisions"), "Collisions")),
        "collision": scores.get("Collision") == "True",
        "visited": scores.get("VisitedMask", ""),
        "ir": None,
        "leds": None,
    }


def measures_extras(state: dict[str, Any], measures: ET.Element | None) -> None:
    """Add the IR values (by sensor Id) and the LEDs of a logged Measures block (§9.4, §10)."""
    if measures is None:
        return
    ir: dict[int, float] = {}
    for el in measures.iter("IRSensor"):
        ir[int(_float(el.get("Id"), "IRSensor Id"))] = _float(el.get("Value"), "IRSensor Value")
    if ir:
        state["ir"] = [ir.get(k) for k in range(max(ir) + 1)]
    leds = measures.find("Leds")
    if leds is not None:
        state["leds"] = [leds.get(a) == "On" for a in LED_ATTRS]
