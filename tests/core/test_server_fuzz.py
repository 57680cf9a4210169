"""Fuzzing the server's input handlers: any datagram is either a valid message or a
ProtocolError, and a live server never raises whatever it is sent (spec §9, brief item 4)."""

from __future__ import annotations

import contextlib
import socket
from pathlib import Path

from clients.harness import c4_config
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ciberrato_gym.physics.robot import Action
from ciberrato_gym.server import Server
from ciberrato_gym import protocol as P

TAGS = ["Robot", "View", "Actions", "Start", "Stop", "LabReq", "GridReq", "Reset", "IRSensor", "Say",
        "SensorRequests", "RobotBeacon", "Panel", "Foo"]  # fmt: skip
ATTRS = ["Name", "Id", "Angle", "LeftMotor", "RightMotor", "EndLed", "ReturningLed", "VisitingLed", "Removed",
         "Compass", "IRSensor0", "Beacon1"]  # fmt: skip
VALUES = st.one_of(
    st.sampled_from(["0", "1", "-1", "0.15", "On", "Off", "Yes", "nan", "inf", "1e400", "", "abc", "4", "99"]),
    st.text(max_size=12),
)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


@st.composite
def elements(draw: st.DrawFn, depth: int = 0) -> str:
    tag = draw(st.sampled_from(TAGS))
    attrs = draw(st.dictionaries(st.sampled_from(ATTRS), VALUES, max_size=4))
    head = tag + "".join(f' {k}="{_escape(v)}"' for k, v in attrs.items())
    children = draw(st.lists(elements(depth + 1), max_size=3)) if depth < 2 else []
    if draw(st.booleans()):
        children.append(f"<![CDATA[{draw(st.text(max_size=20)).replace(']]>', '')}]]>")
    return f"<{head}>{''.join(children)}</{tag}>" if children else f"<{head}/>"


PROLOGS = st.sampled_from(["", '<?xml version="1.0"?>', '<?xml version="1.0" encoding="{}"?>']).flatmap(
    lambda p: st.sampled_from(["utf-8", "latin-1", "utf-16", "ascii", "foo", ""]).map(p.format)
)
DATAGRAMS = st.one_of(
    st.binary(max_size=1200),
    st.tuples(PROLOGS, elements()).map(lambda p: (p[0] + p[1]).encode()),
    elements().map(str.encode),
    st.tuples(elements(), st.binary(max_size=8)).map(lambda p: p[0].encode() + p[1]),
)
PARSERS = [(P.parse_registration, P.Registration), (P.parse_actions, Action), (P.parse_viewer_command, P.ViewerCommand)]


@settings(max_examples=300, deadline=None)
@given(DATAGRAMS)
def test_parsers_return_a_message_or_raise_protocol_error(data: bytes) -> None:
    for parse, kind in PARSERS:
        with contextlib.suppress(P.ProtocolError):
            assert isinstance(parse(data), kind)


@settings(max_examples=200, deadline=None)
@given(st.builds(
    Action,
    left=st.none() | st.floats(-1, 1, allow_nan=False), right=st.none() | st.floats(-1, 1, allow_nan=False),
    end_led=st.none() | st.booleans(), returning_led=st.none() | st.booleans(), visiting_led=st.none() | st.booleans(),
    requests=st.lists(st.sampled_from(["Compass", "IRSensor0", "Ground", "Beacon0"]), unique=True).map(tuple),
    say=st.none() | st.text(st.characters(blacklist_categories=["Cs", "Cc"]), max_size=30),
))  # fmt: skip
def test_actions_format_parse_round_trip(action: Action) -> None:
    parsed = P.parse_actions(P.format_actions(action).encode())
    assert parsed.requests == action.requests and parsed.say == action.say
    for name in ("left", "right"):
        sent = getattr(action, name)
        assert (getattr(parsed, name) is None) == (sent is None)
        if sent is not None:  # %g keeps 6 significant digits
            assert abs(getattr(parsed, name) - sent) <= 1e-5 * max(1.0, abs(sent))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.sampled_from(["public", "robot", "viewer"]), DATAGRAMS), min_size=1, max_size=6))
def test_a_live_server_survives_any_datagrams(tmp_path: Path, traffic: list[tuple[str, bytes]]) -> None:
    server = Server(c4_config(tmp_path))
    try:
        server.cycle()
        robot_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        robot_sock.bind(("127.0.0.1", 0))
        robot_sock.sendto(b'<Robot Name="fuzz" Id="0"/>', ("127.0.0.1", server.port))
        viewer_sock, viewer_addr, _ = _viewer_after_cycle(server)
        robot_addr = ("127.0.0.1", server.robots[1].sock.getsockname()[1])
        targets = {"public": ("127.0.0.1", server.port), "robot": robot_addr, "viewer": viewer_addr}
        senders = {"public": robot_sock, "robot": robot_sock, "viewer": viewer_sock}
        for where, data in traffic:
            senders[where].sendto(data, targets[where])
            server.cycle()
        for _ in range(3):
            server.cycle()
        assert server.sim.time >= 0
        robot_sock.close()
        viewer_sock.close()
    finally:
        server.close()


def _viewer_after_cycle(server: Server) -> tuple[socket.socket, tuple[str, int], bytes]:
    """Register a viewer while cycling the (thread-less) server by hand."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    sock.sendto(b"<View/>", ("127.0.0.1", server.port))
    server.cycle()
    data, addr = sock.recvfrom(65536)
    assert data.startswith(b'<Reply Status="Ok">')
    return sock, addr, data
