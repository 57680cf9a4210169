"""What the page draws, as JSON-ready dicts: the lab, the start grid and one robot's state.

Log records and live viewer datagrams, both read by :func:`ciberrato_gym.logread.read_robot`,
become the same robot dict (``robot_json``), so the page has one drawing path. Units are the
spec's (robot diameters, y up, §1); headings are in degrees as the files carry them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..constants import DEFAULT_CYCLE_TIME_MS, DEFAULT_SIM_TIME, IR_DEFAULT_ANGLES_DEG
from ..formats.grid import Grid
from ..formats.lab import Lab
from ..logread import LogRobot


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


def robot_json(robot: LogRobot) -> dict[str, Any]:
    """One robot's drawable state; the score signed (logs print it unsigned: −100 reads
    4294967196, reference-logs/README.md), IR and LEDs when the record has Measures."""
    x, y, d = robot.pose
    return {
        "id": robot.id,
        "name": robot.name,
        "state": robot.state,
        "x": x,
        "y": y,
        "dir": d,
        "score": robot.signed_score,
        "arrival": robot.arrival_time,
        "returning": robot.returning_time,
        "collisions": robot.collisions,
        "collision": robot.collision,
        "visited": robot.visited_mask,
        "ir": None if robot.ir is None else list(robot.ir),
        "leds": None if robot.leds is None else list(robot.leds),
    }
