"""Read a ``ciberrato-trace/1`` file (reference-traces/README.md) into a :class:`~.scene.Run`.

A trace names its lab, grid and parameters relative to ``../labs/`` and its own folder; they
are looked up there first and then among the labs shipped with the package. A trace has no
robot state or LEDs: the robot is Running until its ``"finish"`` command, then Finished
with the EndLed on. Its score is the record's ``next_score`` where the trace has one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..constants import IR_DEFAULT_ANGLES_DEG
from ..formats import FormatError, parse_grid, parse_lab, parse_params
from ..formats.params import SimParams
from ..resources import labs_dir
from ..trace import contained_name, read_trace
from .scene import Run


def _find(folder: Path, head: dict[str, Any], what: str, label: str, bases: tuple[Path, ...] = ()) -> Path:
    """The trace's lab/grid file: ``../labs/NAME`` next to the trace, else a shipped lab.

    NAME (``head[what]``) must be relative without ``..``, so only files under these folders are
    ever read (a link placed there by the user is followed, as the user's choice).
    """
    name = contained_name(head, what, label)
    for base in bases or (folder.parent / "labs", labs_dir(), folder):
        candidate = base / name
        if candidate.is_file():
            return candidate
    where = "next to the trace" if bases else "in ../labs or the shipped labs"
    raise FormatError(label, f"{what} {name!r} not found {where}", attribute=what)


def read_trace_run(path: str | Path) -> Run:
    """A trace file as a Run. Raises OSError if unreadable, FormatError if it is not a trace."""
    path = Path(path)
    path.stat()  # OSError (not found, no permission) before anything else
    label = path.name
    trace = read_trace(path, label)
    head = trace.header
    lab = parse_lab(_find(path.parent, head, "lab", label), f"{label}: lab {head['lab']}")
    grid = parse_grid(_find(path.parent, head, "grid", label), f"{label}: grid {head['grid']}")
    params = SimParams()
    if head.get("param") and (path.parent / contained_name(head, "param", label)).is_file():
        found = _find(path.parent, head, "param", label, (path.parent,))
        params = parse_params(found, f"{label}: param {head['param']}")
    try:
        angles = tuple(float(a) for a in head.get("ir_angles_deg", IR_DEFAULT_ANGLES_DEG))
    except (TypeError, ValueError):
        raise FormatError(label, "must be a list of numbers", attribute="ir_angles_deg") from None
    frames = _frames(trace.records, path.stem, label)
    return Run(label, "trace", lab, grid, params.sim_time, params.cycle_time, angles, frames)


def _frames(records: list[dict[str, Any]], name: str, label: str) -> list[dict[str, Any]]:
    frames = []
    finished, score = False, 0.0
    for n, rec in enumerate(records, 2):
        try:
            x, y, d = (float(v) for v in rec["pose"])
            measures = rec.get("measures") or {}
            frames.append(_robot_frame(rec["time"], name, finished, x, y, d, score, rec, measures))
            finished = finished or rec["cmd"] == "finish"
            score = float(rec.get("next_score", score))
        except (TypeError, ValueError) as err:
            raise FormatError(f"{label}:{n}", f"bad record ({err})") from None
    if records and "next_pose" in records[-1]:  # the pose after the last command
        last = records[-1]
        x, y, d = (float(v) for v in last["next_pose"])
        frames.append(_robot_frame(last["time"] + 1, name, finished, x, y, d, score, last, {}))
    return frames


def _robot_frame(
    time: int, name: str, finished: bool, x: float, y: float, d: float, score: float, rec: dict, measures: dict
) -> dict[str, Any]:
    ir = measures.get("ir")
    robot = {
        "id": 1,
        "name": name,
        "state": "Finished" if finished else "Running",
        "x": x,
        "y": y,
        "dir": d,
        "score": score,
        "arrival": 0,
        "returning": 0,
        "collisions": int(rec.get("collisions", 0)),
        "collision": bool(measures.get("collision", False)),
        "visited": "",
        "ir": [float(v) for v in ir] if ir else None,
        "leds": [finished, False, False],
    }
    return {"t": int(time), "robots": [robot]}
