"""The CiberRato UDP message formats (spec §9): parse what clients send, format what they receive.

Parsers take raw datagram bytes and either return a small object or raise :class:`ProtocolError`;
they never raise anything else, whatever the input. Formatters write the official layouts
(tabs, newlines, C ``%g``) and :func:`encode` adds the trailing NUL the simulator always sends.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from ..constants import (
    IR_DEFAULT_ANGLES_DEG,
    MAX_ACTION_BYTES,
    MAX_REGISTRATION_BYTES,
    MAX_VIEWER_COMMAND_BYTES,
    NUM_IR_SENSORS,
)
from ..formats.params import SimParams, params_to_xml
from ..formats.xmlio import fmt_g
from ..physics.robot import Action, Measures, Robot, RobotState, ScoreInfo, signed_score

MAX_REQUESTS = 64  # sensor-request attributes read from one datagram
REPLY_REFUSED = '<Reply Status="Refused"></Reply>'
RESTART = "<Restart/>"
_FORBIDDEN = (b"<!DOCTYPE", b"<!ENTITY")  # no DTDs: a 1 KB datagram must not expand
_DEG = 180.0 / math.pi
LED_FIELDS = (("end_led", "EndLed"), ("returning_led", "ReturningLed"), ("visiting_led", "VisitingLed"))


class ProtocolError(ValueError):
    """A datagram that is not a valid message of the expected kind (it is ignored)."""


# --- bytes <-> XML ------------------------------------------------------------------------


def encode(text: str) -> bytes:
    """A message as sent on the wire: UTF-8 with one trailing NUL (§9.1)."""
    return text.encode() + b"\0"


def parse_xml(data: bytes, limit: int) -> ET.Element:
    """The root element of a datagram: size-checked, NULs stripped, strict UTF-8, no DTD."""
    if len(data) > limit:
        raise ProtocolError(f"datagram of {len(data)} bytes exceeds the {limit}-byte limit")
    data = data.rstrip(b"\0")
    if not data.strip():
        raise ProtocolError("empty datagram")
    upper = data.upper()
    if any(word in upper for word in _FORBIDDEN):
        raise ProtocolError("DTDs and entity declarations are not accepted")
    try:
        data.decode("utf-8")
        return ET.fromstring(data)
    except UnicodeDecodeError:
        raise ProtocolError("datagram is not valid UTF-8") from None
    except (ET.ParseError, ValueError, LookupError) as err:  # LookupError: unknown declared encoding
        raise ProtocolError(f"not well-formed XML ({err})") from None


def _number(raw: str | None, what: str) -> float | None:
    """A finite float attribute, ``None`` when absent."""
    if raw is None:
        return None
    try:
        if "_" in raw:  # Python accepts 1_0, C's atof does not
            raise ValueError(raw)
        value = float(raw)
    except ValueError:
        raise ProtocolError(f"{what}={raw!r} is not a number") from None
    if not math.isfinite(value):
        raise ProtocolError(f"{what}={raw!r} is not finite")
    return value


def _whole(raw: str | None, what: str, default: int) -> int:
    value = _number(raw, what)
    if value is None:
        return default
    if value != int(value) or abs(value) > 1e6:
        raise ProtocolError(f"{what}={raw!r} is not a small whole number")
    return int(value)


def on_off(flag: bool) -> str:
    """CiberRato booleans as written: On or Off."""
    return "On" if flag else "Off"


def xml_attr(text: str) -> str:
    """Text as the value of a double-quoted XML attribute: ``&``, ``<``, ``>`` and ``"`` escaped.
    The one escaping function for everything the server writes (Reply, viewer states, log)."""
    from xml.sax.saxutils import escape  # here: it imports urllib and http.client (0.1-0.3 s of start-up)

    return escape(text, {'"': "&quot;"})


# --- registrations (to the public port) ---------------------------------------------------


@dataclass(frozen=True)
class Registration:
    """A ``<Robot>``, ``<View/>``, ``<RobotBeacon>`` or ``<Panel>`` registration (§9.2, §9.5)."""

    kind: str  # "robot", "view", "beacon" or "panel"
    name: str = ""
    robot_id: int = 0
    ir_angles_deg: tuple[float, ...] | None = None


_REGISTRATION_KINDS = {"Robot": "robot", "View": "view", "RobotBeacon": "beacon", "Panel": "panel"}


def parse_registration(data: bytes) -> Registration:
    """A registration datagram; IRSensor children set mounting angles by Id (others default)."""
    root = parse_xml(data, MAX_REGISTRATION_BYTES)
    kind = _REGISTRATION_KINDS.get(root.tag)
    if kind is None:
        raise ProtocolError(f"<{root.tag}> is not a registration")
    if kind in ("view", "panel"):
        return Registration(kind)
    robot_id = _whole(root.get("Id"), "Id", 0)
    if robot_id < 0:
        raise ProtocolError(f"Id={robot_id} is negative")
    return Registration(kind, root.get("Name", ""), robot_id, _ir_angles(root))


def _ir_angles(root: ET.Element) -> tuple[float, ...] | None:
    children = [el for el in root if el.tag == "IRSensor"]
    if not children:
        return None
    angles = list(IR_DEFAULT_ANGLES_DEG[:NUM_IR_SENSORS])
    for el in children:
        k = _whole(el.get("Id"), "IRSensor Id", -1)
        if not 0 <= k < NUM_IR_SENSORS:
            raise ProtocolError(f"IRSensor Id={el.get('Id')!r} is not 0..{NUM_IR_SENSORS - 1}")
        angle = _number(el.get("Angle"), "IRSensor Angle")
        if angle is None:
            raise ProtocolError("IRSensor without Angle")
        angles[k] = angle
    return tuple(angles)


def format_reply(params: SimParams, n_beacons: int) -> str:
    """The accepting Reply: ``<Reply Status="Ok">``, newline, tab, Parameters, ``</Reply>`` (§9.2)."""
    return f'<Reply Status="Ok">\n\t{params_to_xml(params, n_beacons)}</Reply>\n'


# --- robot actions (to the private port) --------------------------------------------------


def parse_actions(data: bytes) -> Action:
    """An ``<Actions>`` datagram (§9.3); absent attributes stay ``None`` (unchanged)."""
    root = parse_xml(data, MAX_ACTION_BYTES)
    if root.tag != "Actions":
        raise ProtocolError(f"<{root.tag}> is not <Actions>")
    requests: list[str] = []
    say = None
    for child in root:
        if child.tag == "SensorRequests":
            requests += [name for name, value in child.attrib.items() if value == "Yes"][:MAX_REQUESTS]
        elif child.tag == "Say":
            say = child.text or ""
    leds = {field: None if root.get(attr) is None else root.get(attr) == "On" for field, attr in LED_FIELDS}
    return Action(
        left=_number(root.get("LeftMotor"), "LeftMotor"),
        right=_number(root.get("RightMotor"), "RightMotor"),
        requests=tuple(requests[:MAX_REQUESTS]),
        say=say,
        **leds,
    )


def format_actions(action: Action) -> str:
    """An ``<Actions>`` datagram as the client libraries write it (for clients and tests)."""
    motors = (("LeftMotor", action.left), ("RightMotor", action.right))
    attrs = [f'{k}="{fmt_g(v)}"' for k, v in motors if v is not None]
    leds = ((attr, getattr(action, field)) for field, attr in LED_FIELDS)
    attrs += [f'{k}="{on_off(v)}"' for k, v in leds if v is not None]
    body = ""
    if action.requests:
        body += "<SensorRequests " + " ".join(f'{r}="Yes"' for r in action.requests) + "/>"
    if action.say is not None:
        body += f"<Say><![CDATA[{_cdata(action.say)}]]></Say>"
    head = "<Actions" + "".join(" " + a for a in attrs)
    return f"{head}>{body}</Actions>" if body else head + "/>"


def _cdata(text: str) -> str:
    return text.replace("]]>", "]]]]><![CDATA[>")


# --- viewer commands (to the private port) ------------------------------------------------


@dataclass(frozen=True)
class ViewerCommand:
    """``Start``, ``Stop``, ``LabReq``, ``GridReq``, ``Reset`` or ``Remove`` (robot ``robot_id``)."""

    kind: str
    robot_id: int = 0


_VIEWER_TAGS = {"Start": "Start", "Stop": "Stop", "LabReq": "LabReq", "GridReq": "GridReq", "Reset": "Reset"}


def parse_viewer_command(data: bytes) -> ViewerCommand:
    """A viewer datagram (§9.5); ``<Robot Id="n" Removed="Yes"/>`` becomes ``Remove``."""
    root = parse_xml(data, MAX_VIEWER_COMMAND_BYTES)
    if root.tag in _VIEWER_TAGS:
        return ViewerCommand(_VIEWER_TAGS[root.tag])
    if root.tag == "Robot" and root.get("Removed") == "Yes":
        return ViewerCommand("Remove", _whole(root.get("Id"), "Id", 0))
    raise ProtocolError(f"<{root.tag}> is not a viewer command")


# --- what clients receive -----------------------------------------------------------------


def score_attrs(score: ScoreInfo, unsigned: bool = False) -> str:
    """The six score attributes shared by Measures ``<Score>``, log ``<Scores>`` and viewer states.

    The simulator keeps the score unsigned 32-bit: Measures print it signed (%d), the log and the
    viewer unsigned (%u), so −100 is ``-100`` in one and ``4294967196`` in the others (§8.1)."""
    value = score.unsigned if unsigned else signed_score(score.score)
    return (
        f'Score="{value}" ArrivalTime="{score.arrival_time}" ReturningTime="{score.returning_time}" '
        f'Collisions="{score.collisions}" Collision="{score.collision}" VisitedMask="{score.visited_mask}"'
    )


def format_measures(m: Measures, log_compass: int | None = None) -> str:
    """A Measures block (§9.4). With ``log_compass`` it is the logged variant of §10: Compass
    always present and first, no Score."""
    logged = log_compass is not None
    attrs = [f'Compass="{log_compass}"'] if logged else []
    if m.collision is not None:
        attrs.append(f'Collision="{"Yes" if m.collision else "No"}"')
    if not logged and m.compass is not None:
        attrs.append(f'Compass="{m.compass}"')
    if m.ground is not None:
        attrs.append(f'Ground="{m.ground}"')
    lines = [f'<Measures Time="{m.time}">', "\t<Sensors" + "".join(" " + a for a in attrs) + ">"]
    lines += [f'\t\t<IRSensor Id="{k}" Value="{fmt_g(v)}"/>' for k, v in enumerate(m.ir) if v is not None]
    if m.beacons is not None:
        sent = m.beacon_sent or (True,) * len(m.beacons)
        lines += [
            f'\t\t<BeaconSensor Id="{b}" Value="{"NotVisible" if v is None else v}"/>'
            for b, (v, ok) in enumerate(zip(m.beacons, sent))
            if ok
        ]
    if m.gps is not None:
        lines.append(f'\t\t<GPS X="{fmt_g(m.gps[0])}" Y="{fmt_g(m.gps[1])}" />')
    lines.append(f'\t\t<LineSensor Value="{m.line}" />')
    lines += [f'\t\t<Message From="{k}"><![CDATA[{_cdata(text)}]]></Message>' for k, text in m.messages]
    if m.score is not None and not logged:
        lines.append(f"\t\t<Score {score_attrs(m.score)} />")
    lines += [
        "\t</Sensors>",
        f'\t<Leds EndLed="{on_off(m.end_led)}" ReturningLed="{on_off(m.returning_led)}" '
        f'VisitingLed="{on_off(m.visiting_led)}"/>',
        f'\t<Buttons Start="{on_off(m.start)}" Stop="{on_off(m.stop)}"/>',
        "</Measures>",
    ]
    return "\n".join(lines) + "\n"


def pose_attrs(robot: Robot) -> str:
    """``X Y Dir`` of a robot's true pose, Dir in degrees (viewer Position, log Pos)."""
    return f'X="{fmt_g(robot.x)}" Y="{fmt_g(robot.y)}" Dir="{fmt_g(robot.theta * _DEG)}"'


def format_viewer_robot(robot: Robot, time: int) -> str:
    """The per-cycle robot state a viewer receives (§9.5)."""
    return (
        f'<Robot Name="{xml_attr(robot.name)}" Id="{robot.id}" Time="{time}" {score_attrs(robot.score, unsigned=True)} '
        f'State="{robot.state.value}">\n\t<Position {pose_attrs(robot)}/>\n</Robot>\n'
    )


def robot_head(robot: Robot, state: RobotState | None = None) -> str:
    """``<Robot Name Id State>`` as the log writes it (``state`` overrides the robot's)."""
    return f'<Robot Name="{xml_attr(robot.name)}" Id="{robot.id}" State="{(state or robot.state).value}">'
