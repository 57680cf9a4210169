"""Read a ``ciberrato-trace/1`` file (reference-traces/README.md) into a :class:`~.scene.Run`.

A trace's lab, grid and parameters are found by the one rule of the trace module
(:func:`~ciberrato_gym.trace.trace_files`: ``../labs/`` beside the trace, the shipped labs, the
trace's folder; the parameters beside the trace); a file the header names that is not there is
an error naming it. A trace has no robot state or LEDs: the robot is Running until its
``"finish"`` command, then Finished with the EndLed on. Its score is the record's ``next_score``
where the trace has one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..formats import FormatError, parse_grid, parse_lab, parse_params
from ..formats.params import SimParams
from ..trace import ir_angles, read_trace, trace_files
from .scene import Run


def read_trace_run(path: str | Path) -> Run:
    """A trace file as a Run. Raises OSError if unreadable, FormatError if it is not a trace
    or a file its header names is missing or bad."""
    path = Path(path)
    path.stat()  # OSError (not found, no permission) before anything else
    label = path.name
    trace = read_trace(path, label)
    head = trace.header
    files = trace_files(head, path, label)
    lab = parse_lab(files.lab, f"{label}: lab {head['lab']}")
    grid = parse_grid(files.grid, f"{label}: grid {head['grid']}")
    params = SimParams() if files.param is None else parse_params(files.param, f"{label}: param {head['param']}")
    frames = _frames(trace.records, path.stem, label)
    return Run(label, "trace", lab, grid, params.sim_time, params.cycle_time, ir_angles(head, label), frames)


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
