"""Every message of the wire format reads back as what was written (spec §9, §10).

Values are drawn as the simulator prints them (numbers already at C ``%g`` precision), so
``parse(format(x)) == x`` exactly; names and texts include the characters that need escaping.
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET

from hypothesis import given, settings
from hypothesis import strategies as st

from ciberrato_gym import protocol as P
from ciberrato_gym.formats import SimParams, parse_grid, parse_lab
from ciberrato_gym.formats.xmlio import fmt_g
from ciberrato_gym.logread import read_robot
from ciberrato_gym.physics import Simulator
from ciberrato_gym.physics.robot import Action, Measures, RobotState, ScoreInfo
from ciberrato_gym.resources import preset
from ciberrato_gym.server.log import action_line, record_body, record_head

_XML_CHARS = st.characters(codec="utf-8", exclude_categories=("Cs", "Cc", "Cn"))
NAMES = st.text(_XML_CHARS | st.sampled_from('\t\n\r&<>"'), max_size=20)  # attribute values
TEXTS = st.text(_XML_CHARS | st.sampled_from("\t\n]]>&<"), max_size=60)  # CDATA (an XML parser turns \r into \n)
G = st.floats(-1e5, 1e5, allow_nan=False).map(lambda v: float(fmt_g(v)))  # a number as %g prints it
IDS = st.integers(0, 10**6)
SENSOR_NAMES = [
    "Compass",
    "Ground",
    "Collision",
    *(f"IRSensor{k}" for k in range(4)),
    *(f"Beacon{b}" for b in range(3)),
]
SCORES = st.builds(
    ScoreInfo, st.integers(-(2**31), 2**31 - 1), st.integers(0, 10**6), st.integers(0, 10**6),
    st.integers(0, 10**4), st.booleans(), st.text("01", max_size=8),
)  # fmt: skip


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(["robot", "beacon"]), NAMES, IDS, st.none() | st.tuples(G, G, G, G))
def test_robot_registration(kind: str, name: str, robot_id: int, angles: tuple[float, ...] | None) -> None:
    reg = P.Registration(kind, name, robot_id, angles)
    assert P.parse_registration(P.encode(P.format_registration(reg))) == reg


def test_viewer_and_panel_registration() -> None:
    for kind in ("view", "panel"):
        assert P.parse_registration(P.encode(P.format_registration(P.Registration(kind)))) == P.Registration(kind)
    assert P.format_registration(P.Registration("view")) == "<View/>"


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 10**5), st.integers(1, 1000), st.booleans(), st.booleans(), st.booleans(),
    st.floats(0, 10).map(lambda v: float(fmt_g(v))), st.integers(0, 100),
)  # fmt: skip
def test_reply(sim_time: int, cycle: int, gps: bool, beacon: bool, compass: bool, noise: float, n: int) -> None:
    params = SimParams(
        sim_time=sim_time, cycle_time=cycle, gps=gps, beacon_sensor=beacon, compass_sensor=compass, motors_noise=noise
    )
    text = P.format_reply(params, n)
    reply = P.parse_reply(P.encode(text))
    assert reply.ok and reply.n_beacons == n and reply.params is not None
    assert P.format_reply(reply.params, n) == text  # BeaconAperture is printed rounded (§6.1): compare the text
    assert P.parse_reply(P.encode(P.REPLY_REFUSED)) == P.Reply(False)


ACTIONS = st.builds(
    Action, st.none() | G, st.none() | G, st.none() | st.booleans(), st.none() | st.booleans(),
    st.none() | st.booleans(), st.lists(st.sampled_from(SENSOR_NAMES), unique=True, max_size=6).map(tuple),
    st.none() | TEXTS,
)  # fmt: skip


@settings(max_examples=300, deadline=None)
@given(ACTIONS)
def test_actions(action: Action) -> None:
    assert P.parse_actions(P.encode(P.format_actions(action))) == action


@settings(max_examples=100, deadline=None)
@given(ACTIONS)
def test_log_action_record(action: Action) -> None:
    action = dataclasses.replace(action, requests=(), say=None)  # the log records motors and LEDs
    assert P.read_actions(ET.fromstring(P.format_action_record(action))) == action


@st.composite
def measures(draw: st.DrawFn) -> Measures:
    n_b = draw(st.integers(0, 3))
    beacons = draw(st.none() | st.tuples(*[st.none() | st.integers(-180, 180)] * n_b))
    return Measures(
        time=draw(st.integers(0, 10**6)),
        collision=draw(st.none() | st.booleans()),
        compass=draw(st.none() | st.integers(-180, 180)),
        ground=draw(st.none() | st.integers(-1, 5)),
        ir=draw(st.tuples(*[st.none() | G] * 4)),
        beacons=beacons,
        beacon_sent=None if beacons is None else draw(st.none() | st.tuples(*[st.booleans()] * n_b)),
        gps=draw(st.none() | st.tuples(G, G)),
        line=draw(st.text("01", min_size=7, max_size=7)),
        end_led=draw(st.booleans()),
        returning_led=draw(st.booleans()),
        visiting_led=draw(st.booleans()),
        start=draw(st.booleans()),
        stop=draw(st.booleans()),
        messages=tuple(draw(st.lists(st.tuples(IDS, TEXTS), max_size=3))),
        score=draw(st.none() | SCORES),
    )


def _as_sent(m: Measures) -> Measures:
    """What a message can say: readings up to the highest Id sent (no count of sensors beyond)."""
    ir = list(m.ir)
    while ir and ir[-1] is None:
        ir.pop()
    beacons, sent = None, None
    if m.beacons is not None:
        flags = list(m.beacon_sent or (True,) * len(m.beacons))
        while flags and not flags[-1]:
            flags.pop()
        if flags:
            beacons = tuple(v if ok else None for v, ok in zip(m.beacons, flags))
            sent = tuple(flags)
    return dataclasses.replace(m, ir=tuple(ir), beacons=beacons, beacon_sent=sent)


@settings(max_examples=300, deadline=None)
@given(measures())
def test_measures(m: Measures) -> None:
    assert P.parse_measures(P.encode(P.format_measures(m))) == _as_sent(m)


@settings(max_examples=100, deadline=None)
@given(measures(), st.integers(-180, 180))
def test_logged_measures(m: Measures, compass: int) -> None:
    """The log's variant (§10): Compass always present and first, no Score."""
    text = P.format_measures(m, log_compass=compass)
    assert P.read_measures(ET.fromstring(text)) == dataclasses.replace(_as_sent(m), compass=compass, score=None)


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(["Start", "Stop", "LabReq", "GridReq", "Reset", "Remove"]), IDS)
def test_viewer_commands(kind: str, robot_id: int) -> None:
    cmd = P.ViewerCommand(kind, robot_id if kind == "Remove" else 0)
    assert P.parse_viewer_command(P.encode(P.format_viewer_command(cmd))) == cmd


_SIM = Simulator(parse_lab(preset()[0]), parse_grid(preset()[1]), SimParams())
ROBOT = _SIM.add_robot("r", 1)
POSES = st.tuples(G, G, st.floats(-math.pi, math.pi))


@settings(max_examples=200, deadline=None)
@given(NAMES, st.integers(1, 10**6), POSES, SCORES, st.sampled_from(list(RobotState)), st.integers(0, 10**6))
def test_viewer_robot_state(name: str, robot_id: int, pose, score: ScoreInfo, state: RobotState, time: int) -> None:  # noqa: ANN001
    ROBOT.name, ROBOT.id, (ROBOT.x, ROBOT.y, ROBOT.theta), ROBOT.score, ROBOT.state = name, robot_id, pose, score, state
    got_time, rec = P.parse_viewer_robot(P.encode(P.format_viewer_robot(ROBOT, time)))
    assert got_time == time
    assert (rec.name, rec.id, rec.state) == (name, robot_id, state.value)
    assert rec.pos == (fmt_g(ROBOT.x), fmt_g(ROBOT.y), fmt_g(math.degrees(ROBOT.theta)))
    fields = (rec.signed_score, rec.arrival_time, rec.returning_time, rec.collisions, rec.collision, rec.visited_mask)
    assert fields == dataclasses.astuple(score)


@settings(max_examples=100, deadline=None)
@given(NAMES, POSES, SCORES, measures(), st.integers(-180, 180), st.sets(st.sampled_from(P.LED_ATTRS)))
def test_log_record(name: str, pose, score: ScoreInfo, m: Measures, compass: int, leds: set[str]) -> None:  # noqa: ANN001
    """A ``<LogInfo>`` robot record as the server's log writes it reads back through the log reader."""
    ROBOT.name, ROBOT.id, (ROBOT.x, ROBOT.y, ROBOT.theta), ROBOT.score = name, 1, pose, score
    text = record_head(ROBOT) + action_line(ROBOT, leds) + record_body(m, compass, ROBOT)
    el = ET.fromstring(text)
    rec = read_robot(el, el.find("Pos"), el.find("Scores"))
    assert rec.name == name and rec.score == score.unsigned
    assert rec.action == Action(
        ROBOT.left.input, ROBOT.right.input, **{f: getattr(ROBOT, f) for f, a in P.LED_FIELDS if a in leds}
    )
    assert rec.ir == (_as_sent(m).ir or None) and rec.line == m.line
    assert rec.leds == tuple(getattr(ROBOT, f) for f, _ in P.LED_FIELDS)
