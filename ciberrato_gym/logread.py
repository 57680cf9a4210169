"""Read the official simulator's ``--log`` file (spec §10): header and ``<LogInfo>`` entries.

The writer is :mod:`ciberrato_gym.server.log`; this reader serves the log replay
(:func:`ciberrato_gym.replay.replay_log`) and any viewer that plays a log back. Values are kept
as the log prints them (strings for the pose, the unsigned score as an int) so that a
comparison can be exact.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from .formats.errors import FormatError
from .physics.robot import Action


@dataclass(frozen=True)
class LogRobot:
    """One robot's record in one ``<LogInfo>``."""

    name: str
    id: int
    state: str
    pos: tuple[str, str, str]  # X, Y, Dir as printed (%g)
    score: int  # unsigned, as printed
    arrival_time: int
    returning_time: int
    collisions: int
    collision: bool
    visited_mask: str
    action: Action | None  # the inputs read at the start of the next step, merged (§10)
    line: str | None = None  # the logged Measures' LineSensor value


@dataclass
class SimLog:
    """A parsed log: the header elements as XML text and the entries in order."""

    parameters: str
    lab: str
    grid: str
    entries: list[tuple[int, list[LogRobot]]] = field(default_factory=list)


_ON_OFF = {"On": True, "Off": False}


def _float(el: ET.Element, name: str) -> float | None:
    value = el.get(name)
    return None if value is None else float(value)


def _led(el: ET.Element, name: str) -> bool | None:
    value = el.get(name)
    return None if value is None else _ON_OFF[value]


def _action(el: ET.Element | None) -> Action | None:
    if el is None:
        return None
    return Action(
        left=_float(el, "LeftMotor"),
        right=_float(el, "RightMotor"),
        end_led=_led(el, "EndLed"),
        returning_led=_led(el, "ReturningLed"),
        visiting_led=_led(el, "VisitingLed"),
    )


def _robot(el: ET.Element, where: str) -> LogRobot:
    pos, scores = el.find("Pos"), el.find("Scores")
    if pos is None or scores is None:
        raise FormatError(where, "a <Robot> record needs <Pos> and <Scores>")
    line = el.find("Measures/Sensors/LineSensor")
    return LogRobot(
        name=el.get("Name", ""),
        id=int(el.get("Id", "0")),
        state=el.get("State", ""),
        pos=(pos.get("X", ""), pos.get("Y", ""), pos.get("Dir", "")),
        score=int(scores.get("Score", "0")),
        arrival_time=int(scores.get("ArrivalTime", "0")),
        returning_time=int(scores.get("ReturningTime", "0")),
        collisions=int(scores.get("Collisions", "0")),
        collision=scores.get("Collision") == "True",
        visited_mask=scores.get("VisitedMask", ""),
        action=_action(el.find("Action")),
        line=None if line is None else line.get("Value"),
    )


def read_log(path: str | Path) -> SimLog:
    """Parse a log file; errors name the file."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as err:
        raise FormatError(str(path), f"cannot be read ({err.strerror})") from None
    except ET.ParseError as err:
        raise FormatError(str(path), f"not a well-formed log ({err})") from None
    if root.tag != "Log":
        raise FormatError(str(path), f"the root element is <{root.tag}>, expected <Log>")
    parts = {tag: root.find(tag) for tag in ("Parameters", "Lab", "Grid")}
    text = {tag: "" if el is None else ET.tostring(el, encoding="unicode") for tag, el in parts.items()}
    log = SimLog(text["Parameters"], text["Lab"], text["Grid"])
    for info in root.iter("LogInfo"):
        t = int(info.get("Time", "-1"))
        log.entries.append((t, [_robot(r, f"{path}: LogInfo Time={t}") for r in info.findall("Robot")]))
    return log
