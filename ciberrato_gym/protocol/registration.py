"""Registration and its answer (spec §9.2, §9.5): ``<Robot>``, ``<RobotBeacon>``, ``<View/>``,
``<Panel/>`` to the public port, and the ``<Reply>`` that comes back from the private one."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from ..constants import IR_DEFAULT_ANGLES_DEG, MAX_REGISTRATION_BYTES, NUM_IR_SENSORS
from ..formats import FormatError
from ..formats.params import SimParams, params_to_xml, parse_params
from ..formats.xmlio import fmt_g, xml_attr
from .fields import number, whole
from .framing import ProtocolError, decode

MAX_REPLY_BYTES = 65_507  # the largest UDP payload: a Reply carries the Parameters (and a lab path)
REPLY_REFUSED = '<Reply Status="Refused"></Reply>'
_KINDS = {"Robot": "robot", "View": "view", "RobotBeacon": "beacon", "Panel": "panel"}
_TAGS = {kind: tag for tag, kind in _KINDS.items()}


@dataclass(frozen=True)
class Registration:
    """A ``<Robot>``, ``<View/>``, ``<RobotBeacon>`` or ``<Panel>`` registration (§9.2, §9.5)."""

    kind: str  # "robot", "view", "beacon" or "panel"
    name: str = ""
    robot_id: int = 0
    ir_angles_deg: tuple[float, ...] | None = None


def parse_registration(data: bytes) -> Registration:
    """A registration datagram; IRSensor children set mounting angles by Id (others default)."""
    root = decode(data, MAX_REGISTRATION_BYTES)
    kind = _KINDS.get(root.tag)
    if kind is None:
        raise ProtocolError(f"<{root.tag}> is not a registration")
    if kind in ("view", "panel"):
        return Registration(kind)
    robot_id = whole(root.get("Id"), "Id", 0)
    if robot_id < 0:
        raise ProtocolError(f"Id={robot_id} is negative")
    return Registration(kind, root.get("Name", ""), robot_id, _ir_angles(root))


def _ir_angles(root: ET.Element) -> tuple[float, ...] | None:
    children = [el for el in root if el.tag == "IRSensor"]
    if not children:
        return None
    angles = list(IR_DEFAULT_ANGLES_DEG[:NUM_IR_SENSORS])
    for el in children:
        k = whole(el.get("Id"), "IRSensor Id", -1)
        if not 0 <= k < NUM_IR_SENSORS:
            raise ProtocolError(f"IRSensor Id={el.get('Id')!r} is not 0..{NUM_IR_SENSORS - 1}")
        angle = number(el.get("Angle"), "IRSensor Angle")
        if angle is None:
            raise ProtocolError("IRSensor without Angle")
        angles[k] = angle
    return tuple(angles)


def format_registration(reg: Registration) -> str:
    """A registration as the client libraries send it (``<View/>``, ``<Robot Name Id>…``)."""
    tag = _TAGS[reg.kind]
    if reg.kind in ("view", "panel"):
        return f"<{tag}/>"
    head = f'<{tag} Name="{xml_attr(reg.name)}" Id="{reg.robot_id}"'
    if reg.ir_angles_deg is None:
        return head + "/>"
    sensors = "".join(f'<IRSensor Id="{k}" Angle="{fmt_g(a)}"/>' for k, a in enumerate(reg.ir_angles_deg))
    return f"{head}>{sensors}</{tag}>"


@dataclass(frozen=True)
class Reply:
    """The answer to a registration: accepted with the run's parameters, or refused."""

    ok: bool
    params: SimParams | None = None
    n_beacons: int = 0


def format_reply(params: SimParams, n_beacons: int) -> str:
    """The accepting Reply: ``<Reply Status="Ok">``, newline, tab, Parameters, ``</Reply>`` (§9.2)."""
    return f'<Reply Status="Ok">\n\t{params_to_xml(params, n_beacons)}</Reply>\n'


def parse_reply(data: bytes) -> Reply:
    """A ``<Reply>`` datagram (what a client receives after registering)."""
    return read_reply(decode(data, MAX_REPLY_BYTES))


def read_reply(root: ET.Element) -> Reply:
    """A parsed ``<Reply>``; the Parameters read as a parameter file is (§6.1)."""
    if root.tag != "Reply":
        raise ProtocolError(f"<{root.tag}> is not <Reply>")
    if root.get("Status") != "Ok":
        return Reply(False)
    el = root.find("Parameters")
    if el is None:
        return Reply(True, SimParams())
    try:
        with warnings.catch_warnings():  # a Reply's unknown attributes are not the user's file
            warnings.simplefilter("ignore")
            params = parse_params(ET.tostring(el), "the Reply's <Parameters>")
    except FormatError as err:
        raise ProtocolError(str(err)) from None
    return Reply(True, params, whole(el.get("NBeacons"), "NBeacons", 0))
