"""Read the simulator's ``--log`` file (spec §10): the header and the ``<LogInfo>`` entries.

The one reader of the file's layout the official simulator and ``ciberrato-gym serve --log``
(:mod:`ciberrato_gym.server.log`) write. It serves the log replay
(:func:`ciberrato_gym.replay.logs.replay_log`) and the browser viewer (:mod:`ciberrato_gym.web.logfile`).
Each robot record is read by the one codec of the wire format (:mod:`ciberrato_gym.protocol`,
which keeps pose and score as printed so that a comparison can be exact).

The file is parsed incrementally: a truncated or damaged log still yields every entry before
the fault, and :attr:`SimLog.error` says where it broke. A file without a readable header
(its ``<Log>`` root and ``<Lab>``) raises :class:`FormatError` naming the file.
"""

from __future__ import annotations

import contextlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

from . import protocol
from .formats import FormatError, parse_grid, parse_lab, parse_params
from .formats.grid import Grid
from .formats.lab import Lab
from .formats.params import SimParams
from .formats.xmlio import get_int
from .protocol import LogRobot

CHUNK_BYTES = 1 << 16


@dataclass
class SimLog:
    """A read log: the header, the entries in order, and what cut the reading short."""

    source: str  # the name errors use
    lab: Lab
    grid: Grid | None = None
    params: SimParams = field(default_factory=SimParams)  # the defaults when the log has no <Parameters>
    entries: list[tuple[int, list[LogRobot]]] = field(default_factory=list)
    error: str | None = None  # set when only the entries before a truncated/damaged tail were read


def read_robot(robot: ET.Element, pos: ET.Element | None, scores: ET.Element, label: str = "record") -> LogRobot:
    """One robot from a log record or a viewer datagram (:func:`ciberrato_gym.protocol.read_robot`);
    a fault raises :class:`FormatError` naming ``label``."""
    try:
        return protocol.read_robot(robot, pos, scores)
    except protocol.ProtocolError as err:
        raise FormatError(label, str(err), "Robot") from None


def _entry(info: ET.Element, label: str) -> tuple[int, list[LogRobot]]:
    time = get_int(info, "Time", None, label)
    where = f"{label}: LogInfo Time={time}"
    robots = []
    for el in info.findall("Robot"):
        pos, scores = el.find("Pos"), el.find("Scores")
        if pos is None or scores is None:
            raise FormatError(where, "a <Robot> record needs <Pos> and <Scores>")
        robots.append(read_robot(el, pos, scores, where))
    return time, robots


class _Reader:
    """Collects the header and the entries as the pull parser completes them."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.params: SimParams | None = None
        self.lab: Lab | None = None
        self.grid: Grid | None = None
        self.entries: list[tuple[int, list[LogRobot]]] = []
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
        if el.tag == "Parameters":
            self.params = parse_params(ET.tostring(el), f"{self.label}: <Parameters>")
        elif el.tag == "Lab":
            self.lab = parse_lab(ET.tostring(el), f"{self.label}: <Lab>")
        elif el.tag == "Grid":
            self.grid = parse_grid(ET.tostring(el), f"{self.label}: <Grid>")
        elif el.tag == "LogInfo":
            self.open_info = None
            self.entries.append(_entry(el, self.label))

    def salvage(self) -> None:
        """Keep a cut-off last entry whose robots all got as far as their pose and scores."""
        info, self.open_info = self.open_info, None
        if info is not None and info.find("Robot") is not None:
            with contextlib.suppress(FormatError):  # a robot without its pose or scores: drop the entry
                self.entries.append(_entry(info, self.label))

    def upto(self) -> str:
        return f"; showing cycles up to {self.entries[-1][0]}" if self.entries else ""

    def describe(self, err: ET.ParseError) -> str:
        if "no element found" in str(err) or "unclosed token" in str(err):
            return f"{self.label} ends without its closing </Log> (truncated: the writer stopped){self.upto()}"
        return f"{self.label}: not well-formed XML at line {err.position[0]} ({err}){self.upto()}"


def _feed(path: Path, reader: _Reader) -> str | None:
    """Run the pull parser over the file; the description of a fault after the header, if any."""
    parser: ET.XMLPullParser[ET.Element] = ET.XMLPullParser(events=("start", "end"))
    try:
        with open(path, "rb") as fh:
            while chunk := fh.read(CHUNK_BYTES):
                parser.feed(chunk)
                for event in parser.read_events():  # only start/end events: (kind, Element)
                    reader.event(*cast(tuple[str, ET.Element], event))
        parser.close()
    except OSError as err:
        raise FormatError(reader.label, f"cannot be read ({err.strerror})") from None
    except LookupError as err:  # a declared encoding expat and Python do not know
        raise FormatError(reader.label, f"not a CiberRato log: {err}") from None
    except ET.ParseError as err:
        if reader.root is None:
            raise FormatError(reader.label, f"not a CiberRato log: not well-formed XML ({err})") from None
        reader.salvage()
        return reader.describe(err)
    except FormatError as err:
        if reader.lab is None:
            raise
        return f"{err}{reader.upto()}"
    return None


def read_log(path: str | Path, label: str | None = None) -> SimLog:
    """Read a log file; ``label`` (default: the path) names it in errors.

    Raises :class:`FormatError` when the file cannot be read or has no readable header;
    a fault after the header ends the entries and is described in :attr:`SimLog.error`.
    """
    path = Path(path)
    reader = _Reader(label or str(path))
    error = _feed(path, reader)
    if reader.lab is None:
        raise FormatError(reader.label, "no <Lab> in the log header" + (f"; {error}" if error else ""))
    return SimLog(reader.label, reader.lab, reader.grid, reader.params or SimParams(), reader.entries, error)
