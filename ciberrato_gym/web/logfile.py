"""Read a simulator log (spec §10) into a :class:`~.scene.Run`: the official simulator's and
``ciberrato-gym serve --log``'s, which share the layout.

The file is parsed incrementally, so a truncated or damaged log still yields every cycle
before the fault, with ``Run.error`` saying where it broke. A file without a readable header
(Parameters, Lab, Grid) raises :class:`FormatError`. Kept free of the web stack so that a
common log reader can replace it later.
"""

from __future__ import annotations

import contextlib
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from ..formats import FormatError, parse_grid, parse_lab, parse_params
from ..formats.grid import Grid
from ..formats.lab import Lab
from ..formats.params import SimParams
from .scene import Run, measures_extras, robot_state

CHUNK_BYTES = 1 << 16


class _Reader:
    """Collects the header elements and the frames as the pull parser finishes them."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.params: SimParams | None = None
        self.lab: Lab | None = None
        self.grid: Grid | None = None
        self.frames: list[dict[str, Any]] = []
        self.depth = 0
        self.root: ET.Element | None = None
        self.open_info: ET.Element | None = None  # the <LogInfo> being read

    def event(self, kind: str, el: ET.Element) -> None:
        if kind == "start":
            if self.root is None:
                if el.tag != "Log":
                    raise FormatError(self.label, f"root element is <{el.tag}>, expected <Log> (not a log file)")
                self.root = el
            elif self.depth == 1 and el.tag == "LogInfo":
                self.open_info = el
            self.depth += 1
            return
        self.depth -= 1
        if self.depth == 1:  # a direct child of <Log> is complete
            self.child(el)
            assert self.root is not None
            self.root.remove(el)  # keep memory flat on long logs

    def child(self, el: ET.Element) -> None:
        text = ET.tostring(el)
        if el.tag == "Parameters":
            self.params = parse_params(text, f"{self.label}: <Parameters>")
        elif el.tag == "Lab":
            self.lab = parse_lab(text, f"{self.label}: <Lab>")
        elif el.tag == "Grid":
            self.grid = parse_grid(text, f"{self.label}: <Grid>")
        elif el.tag == "LogInfo":
            self.open_info = None
            self.frames.append(self.frame(el))

    def salvage(self) -> None:
        """Keep a cut-off last entry whose robots all got as far as their pose and scores."""
        info, self.open_info = self.open_info, None
        robots = [] if info is None else info.findall("Robot")
        if robots and all(r.find("Pos") is not None and r.find("Scores") is not None for r in robots):
            with contextlib.suppress(FormatError):  # a half-written record: drop it
                self.frames.append(self.frame(info))  # type: ignore[arg-type]

    def frame(self, info: ET.Element) -> dict[str, Any]:
        try:
            time = int(info.get("Time", ""))
        except ValueError:
            raise FormatError(
                self.label, f"Time={info.get('Time')!r} is not a cycle number", "LogInfo", "Time"
            ) from None
        robots = []
        for robot in info.findall("Robot"):
            scores = robot.find("Scores")
            state = robot_state(robot, robot.find("Pos"), scores if scores is not None else ET.Element("Scores"))
            measures_extras(state, robot.find("Measures"))
            robots.append(state)
        return {"t": time, "robots": robots}


def read_log(path: str | Path) -> Run:
    """A log file as a Run. Raises OSError if it cannot be read, FormatError if it has no scene."""
    path = Path(path)
    label = path.name
    reader = _Reader(label)
    parser = ET.XMLPullParser(events=("start", "end"))  # type: ignore[var-annotated]
    error = None
    try:
        with open(path, "rb") as fh:
            while chunk := fh.read(CHUNK_BYTES):
                parser.feed(chunk)
                for kind, el in parser.read_events():  # type: ignore[misc]
                    reader.event(kind, el)  # type: ignore[arg-type]
        parser.close()
    except ET.ParseError as err:
        if reader.root is None:
            raise FormatError(label, f"not a CiberRato log: not well-formed XML ({err})") from None
        reader.salvage()
        error = _describe(err, reader)
    except FormatError as err:
        if reader.lab is None:
            raise
        error = f"{err}{_upto(reader)}"
    if reader.lab is None:
        raise FormatError(label, "no <Lab> in the log header" + (f"; {error}" if error else ""))
    params = reader.params or SimParams()
    return Run(
        source=label,
        kind="log",
        lab=reader.lab,
        grid=reader.grid,
        sim_time=params.sim_time,
        cycle_time_ms=params.cycle_time,
        frames=reader.frames,
        error=error,
    )


def _upto(reader: _Reader) -> str:
    return f"; showing cycles up to {reader.frames[-1]['t']}" if reader.frames else ""


def _describe(err: ET.ParseError, reader: _Reader) -> str:
    line, upto = err.position[0], _upto(reader)
    if "no element found" in str(err) or "unclosed token" in str(err):
        return f"{reader.label} ends without its closing </Log> (truncated: the writer stopped){upto}"
    return f"{reader.label}: not well-formed XML at line {line} ({err}){upto}"
