"""One robot's state record, as a viewer receives it each cycle (spec §9.5) and as the log
writes it in each ``<LogInfo>`` (§10): name, Id, state, pose, the score fields, and in the
log the cycle's ``<Action>`` and the last ``<Measures>``.

Pose and score are kept as printed (the pose as ``%g`` strings, the unsigned score as an int,
§8.1) so that comparisons with the official simulator's logs can be exact.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from ..constants import MAX_WHOLE_NUMBER
from ..formats.xmlio import fmt_g, xml_attr
from ..physics.robot import Action, Robot, RobotState, signed_score
from .actions import read_actions
from .fields import LED_FIELDS, count, number, whole
from .framing import ProtocolError, decode
from .measures import MAX_MEASURES_BYTES, read_measures, score_attrs

_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class LogRobot:
    """One robot's record in one ``<LogInfo>`` (or one viewer datagram, §9.5)."""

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
    action: Action | None = None  # the inputs read at the start of the next step, merged (§10)
    line: str | None = None  # the logged Measures' LineSensor value
    ir: tuple[float | None, ...] | None = None  # the logged Measures' IR values by sensor Id
    leds: tuple[bool, bool, bool] | None = None  # the logged Measures' LEDs, in LED_ATTRS order

    @property
    def pose(self) -> tuple[float, float, float]:
        """X, Y (robot diameters) and Dir (degrees) as numbers."""
        x, y, d = self.pos
        return float(x), float(y), float(d)

    @property
    def signed_score(self) -> int:
        """The score as Measures print it: the log's 4294967196 is −100 (§8.1)."""
        return signed_score(self.score)


def pose_attrs(robot: Robot) -> str:
    """``X Y Dir`` of a robot's true pose, Dir in degrees (viewer Position, log Pos)."""
    return f'X="{fmt_g(robot.x)}" Y="{fmt_g(robot.y)}" Dir="{fmt_g(robot.theta * _DEG)}"'


def robot_head(robot: Robot, state: RobotState | None = None) -> str:
    """``<Robot Name Id State>`` as the log writes it (``state`` overrides the robot's)."""
    return f'<Robot Name="{xml_attr(robot.name)}" Id="{robot.id}" State="{(state or robot.state).value}">'


def format_viewer_robot(robot: Robot, time: int) -> str:
    """The per-cycle robot state a viewer receives (§9.5)."""
    return (
        f'<Robot Name="{xml_attr(robot.name)}" Id="{robot.id}" Time="{time}" {score_attrs(robot.score, unsigned=True)} '
        f'State="{robot.state.value}">\n\t<Position {pose_attrs(robot)}/>\n</Robot>\n'
    )


def parse_viewer_robot(data: bytes) -> tuple[int, LogRobot]:
    """A viewer's per-cycle ``<Robot … Time …><Position/></Robot>`` datagram: (Time, record)."""
    return read_viewer_robot(decode(data, MAX_MEASURES_BYTES))


def read_viewer_robot(root: ET.Element) -> tuple[int, LogRobot]:
    """(Time, record) of a parsed viewer robot state."""
    if root.tag != "Robot":
        raise ProtocolError(f"<{root.tag}> is not <Robot>")
    return count(root.get("Time"), "Time") or 0, read_robot(root, root.find("Position"), root)


def _numeral(el: ET.Element, name: str) -> str:
    """A required number attribute, checked but kept as printed."""
    if number(el.get(name), name) is None:
        raise ProtocolError(f"<{el.tag}> without {name}")
    return el.attrib[name]


def read_robot(robot: ET.Element, pos: ET.Element | None, scores: ET.Element) -> LogRobot:
    """One robot from a log record (``<Robot>`` with ``<Pos>``, ``<Scores>``, ``<Action>``,
    ``<Measures>``) or a viewer datagram (``<Robot …score attributes…>`` with ``<Position>``)."""
    if pos is None:
        raise ProtocolError("a robot record without a position")
    el = robot.find("Measures")
    measures = None if el is None else read_measures(el)
    action = robot.find("Action")

    def attr(name: str) -> int:
        return whole(scores.get(name), name, 0, MAX_WHOLE_NUMBER)

    return LogRobot(
        name=robot.get("Name", ""),
        id=whole(robot.get("Id"), "Id", 0),
        state=robot.get("State", ""),
        pos=(_numeral(pos, "X"), _numeral(pos, "Y"), _numeral(pos, "Dir")),
        score=attr("Score"),
        arrival_time=attr("ArrivalTime"),
        returning_time=attr("ReturningTime"),
        collisions=attr("Collisions"),
        collision=scores.get("Collision") == "True",
        visited_mask=scores.get("VisitedMask", ""),
        action=None if action is None else read_actions(action),
        line=None if measures is None or el.find("Sensors/LineSensor") is None else measures.line,  # type: ignore[union-attr]
        ir=None if measures is None else (measures.ir or None),
        leds=None if measures is None or el.find("Leds") is None else _leds(measures),  # type: ignore[union-attr]
    )


def _leds(m: object) -> tuple[bool, bool, bool]:
    end, returning, visiting = (bool(getattr(m, field)) for field, _ in LED_FIELDS)
    return end, returning, visiting
