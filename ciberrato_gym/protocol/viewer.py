"""What a viewer sends the simulator (spec §9.5): Start, Stop, LabReq, GridReq, Reset, and
``<Robot Id Removed="Yes"/>``; and the ``<Restart/>`` the simulator sends every viewer."""

from __future__ import annotations

from dataclasses import dataclass

from ..constants import MAX_VIEWER_COMMAND_BYTES
from .fields import whole
from .framing import ProtocolError, decode

RESTART = "<Restart/>"
_TAGS = ("Start", "Stop", "LabReq", "GridReq", "Reset")


@dataclass(frozen=True)
class ViewerCommand:
    """``Start``, ``Stop``, ``LabReq``, ``GridReq``, ``Reset`` or ``Remove`` (robot ``robot_id``)."""

    kind: str
    robot_id: int = 0


def parse_viewer_command(data: bytes) -> ViewerCommand:
    """A viewer datagram (§9.5); ``<Robot Id="n" Removed="Yes"/>`` becomes ``Remove``."""
    root = decode(data, MAX_VIEWER_COMMAND_BYTES)
    if root.tag in _TAGS:
        return ViewerCommand(root.tag)
    if root.tag == "Robot" and root.get("Removed") == "Yes":
        return ViewerCommand("Remove", whole(root.get("Id"), "Id", 0))
    raise ProtocolError(f"<{root.tag}> is not a viewer command")


def format_viewer_command(cmd: ViewerCommand) -> str:
    """A viewer command as a viewer sends it (``<Start/>``, ``<Robot Id="2" Removed="Yes"/>``)."""
    if cmd.kind == "Remove":
        return f'<Robot Id="{cmd.robot_id}" Removed="Yes"/>'
    if cmd.kind not in _TAGS:
        raise ValueError(f"unknown viewer command {cmd.kind!r}; choose from {_TAGS + ('Remove',)}")
    return f"<{cmd.kind}/>"
