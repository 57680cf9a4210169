"""A robot's ``<Actions>`` (spec §9.3), sent to its private port, and the log's ``<Action>``
record of the inputs a cycle read (§10): the same fields, one reader."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..constants import MAX_ACTION_BYTES
from ..formats.xmlio import fmt_g
from ..physics.robot import Action
from .fields import LED_FIELDS, cdata, is_on, number, on_off
from .framing import ProtocolError, decode

MAX_REQUESTS = 64  # sensor-request attributes read from one datagram


def parse_actions(data: bytes) -> Action:
    """An ``<Actions>`` datagram (§9.3); absent attributes stay ``None`` (unchanged)."""
    root = decode(data, MAX_ACTION_BYTES)
    if root.tag != "Actions":
        raise ProtocolError(f"<{root.tag}> is not <Actions>")
    return read_actions(root)


def read_actions(root: ET.Element) -> Action:
    """The fields of a parsed ``<Actions>`` or log ``<Action>`` element."""
    requests: list[str] = []
    say = None
    for child in root:
        if child.tag == "SensorRequests":
            requests += [name for name, value in child.attrib.items() if value == "Yes"][:MAX_REQUESTS]
        elif child.tag == "Say":
            say = child.text or ""
    leds = {field: is_on(root.get(attr)) for field, attr in LED_FIELDS}
    return Action(
        left=number(root.get("LeftMotor"), "LeftMotor"),
        right=number(root.get("RightMotor"), "RightMotor"),
        requests=tuple(requests[:MAX_REQUESTS]),
        say=say,
        **leds,
    )


def _attrs(action: Action) -> list[str]:
    motors = (("LeftMotor", action.left), ("RightMotor", action.right))
    attrs = [f'{k}="{fmt_g(v)}"' for k, v in motors if v is not None]
    leds = ((attr, getattr(action, field)) for field, attr in LED_FIELDS)
    return attrs + [f'{k}="{on_off(v)}"' for k, v in leds if v is not None]


def format_actions(action: Action) -> str:
    """An ``<Actions>`` datagram as the client libraries write it (for clients and tests)."""
    body = ""
    if action.requests:
        body += "<SensorRequests " + " ".join(f'{r}="Yes"' for r in action.requests) + "/>"
    if action.say is not None:
        body += f"<Say>{cdata(action.say)}</Say>"
    head = "<Actions" + "".join(" " + a for a in _attrs(action))
    return f"{head}>{body}</Actions>" if body else head + "/>"


def format_action_record(action: Action) -> str:
    """The log's ``<Action LeftMotor RightMotor [LEDs] />`` (§10): motors and the LEDs set."""
    return "<Action" + "".join(" " + a for a in _attrs(action)) + " />"
