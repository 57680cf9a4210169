"""The CiberRato wire format (spec §9, §10): one codec for every XML message, on the wire and in the log.

Parsers take raw datagram bytes (``parse_*``) or an already parsed element (``read_*``, for the
log reader and the viewer) and either return a small object or raise :class:`ProtocolError`;
they never raise anything else, whatever the input. Formatters (``format_*``) write the
official layouts (tabs, newlines, C ``%g``), escape every text value with
:func:`~ciberrato_gym.formats.xmlio.xml_attr`, and :func:`encode` adds the trailing NUL the
simulator always sends. :func:`measures_to_obs` turns a Measures into the env's observation.

Modules, one message family each: :mod:`.framing` (bytes ↔ XML), :mod:`.fields` (attribute
values), :mod:`.registration` (Robot/View/Panel and Reply), :mod:`.actions` (Actions and the
log's Action), :mod:`.measures` (Measures, sent and logged), :mod:`.viewer` (viewer commands,
Restart), :mod:`.records` (a robot's state record: viewer datagram and log entry) and
:mod:`.observation` (Measures → observation).
"""

from __future__ import annotations

from .actions import MAX_REQUESTS, format_action_record, format_actions, parse_actions, read_actions
from .fields import LED_ATTRS, LED_FIELDS, is_on, on_off
from .framing import ProtocolError, decode, encode, parse_xml
from .measures import format_measures, parse_measures, read_measures, read_score, score_attrs
from .observation import ObsLayout, measures_to_obs
from .records import (
    LogRobot,
    format_viewer_robot,
    parse_viewer_robot,
    pose_attrs,
    read_robot,
    read_viewer_robot,
    robot_head,
)
from .registration import (
    REPLY_REFUSED,
    Registration,
    Reply,
    format_registration,
    format_reply,
    parse_registration,
    parse_reply,
    read_reply,
)
from .viewer import RESTART, ViewerCommand, format_viewer_command, parse_viewer_command

__all__ = [
    "LED_ATTRS", "LED_FIELDS", "MAX_REQUESTS", "REPLY_REFUSED", "RESTART", "LogRobot", "ObsLayout",
    "ProtocolError", "Registration", "Reply", "ViewerCommand", "decode", "encode", "format_action_record",
    "format_actions", "format_measures", "format_registration", "format_reply", "format_viewer_command",
    "format_viewer_robot", "is_on", "measures_to_obs", "on_off", "parse_actions", "parse_measures",
    "parse_registration", "parse_reply", "parse_viewer_command", "parse_viewer_robot", "parse_xml",
    "pose_attrs", "read_actions", "read_measures", "read_reply", "read_robot", "read_score", "read_viewer_robot",
    "robot_head", "score_attrs",
]  # fmt: skip
