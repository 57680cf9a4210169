"""The wire format (spec §9, §10): parsing client datagrams, the exact layouts sent back."""

from __future__ import annotations

import io

import pytest

from ciberrato_gym import protocol as P
from ciberrato_gym.formats import SimParams, params_to_xml
from ciberrato_gym.physics.robot import Action, Measures, ScoreInfo
from ciberrato_gym.server.transport import Complaints


def _measures(**changes: object) -> Measures:
    base = dict(
        time=7, collision=False, compass=-12, ground=-1, ir=(0.4, 2.1, 2.2, 0.6), beacons=(-92, None),
        beacon_sent=(True, True), gps=None, line="0010000", end_led=False, returning_led=True,
        visiting_led=False, start=True, stop=False,
    )  # fmt: skip
    base.update(changes)
    return Measures(**base)  # type: ignore[arg-type]


def test_reply_layout_is_ok_newline_tab_parameters() -> None:
    params = SimParams(sim_time=5000)
    text = P.format_reply(params, 4)
    assert text == '<Reply Status="Ok">\n\t' + params_to_xml(params, 4) + "</Reply>\n"
    assert 'NBeacons="4"' in text and 'SimTime="5000"' in text
    assert P.REPLY_REFUSED == '<Reply Status="Refused"></Reply>'


def test_encode_appends_one_nul() -> None:
    assert P.encode("<Restart/>") == b"<Restart/>\0"


def test_sent_measures_layout_matches_spec_9_4() -> None:
    text = P.format_measures(_measures(messages=((2, "hi"),), score=ScoreInfo(30, 7, 0, 1, True, "0100")))
    assert text == (
        '<Measures Time="7">\n'
        '\t<Sensors Collision="No" Compass="-12" Ground="-1">\n'
        '\t\t<IRSensor Id="0" Value="0.4"/>\n'
        '\t\t<IRSensor Id="1" Value="2.1"/>\n'
        '\t\t<IRSensor Id="2" Value="2.2"/>\n'
        '\t\t<IRSensor Id="3" Value="0.6"/>\n'
        '\t\t<BeaconSensor Id="0" Value="-92"/>\n'
        '\t\t<BeaconSensor Id="1" Value="NotVisible"/>\n'
        '\t\t<LineSensor Value="0010000" />\n'
        '\t\t<Message From="2"><![CDATA[hi]]></Message>\n'
        '\t\t<Score Score="30" ArrivalTime="7" ReturningTime="0" Collisions="1" Collision="True" '
        'VisitedMask="0100" />\n'
        "\t</Sensors>\n"
        '\t<Leds EndLed="Off" ReturningLed="On" VisitingLed="Off"/>\n'
        '\t<Buttons Start="On" Stop="Off"/>\n'
        "</Measures>\n"
    )


def test_logged_measures_put_compass_first_and_drop_score() -> None:
    text = P.format_measures(_measures(compass=None, score=ScoreInfo()), log_compass=5)
    assert '\t<Sensors Compass="5" Collision="No" Ground="-1">\n' in text
    assert "<Score " not in text


def test_unsent_sensors_are_left_out_and_gps_is_written() -> None:
    m = _measures(collision=None, compass=None, ir=(None, 1.5, None, None), beacons=None, gps=(843.2, 405.4))
    text = P.format_measures(m)
    assert "<Sensors Ground=" in text and "Collision" not in text and "Compass" not in text
    assert text.count("<IRSensor") == 1 and "BeaconSensor" not in text
    assert '\t\t<GPS X="843.2" Y="405.4" />\n' in text


def test_registration_with_ir_angles_and_nul() -> None:
    data = b'<Robot Name="r" Id="2"><IRSensor Id="0" Angle="0"/><IRSensor Id="1" Angle="90"/>' + (
        b'<IRSensor Id="2" Angle="-90"/><IRSensor Id="3" Angle="180"/></Robot>\0'
    )
    reg = P.parse_registration(data)
    assert (reg.kind, reg.name, reg.robot_id, reg.ir_angles_deg) == ("robot", "r", 2, (0.0, 90.0, -90.0, 180.0))
    assert P.parse_registration(b'<Robot Name="x" Id="0"/>').ir_angles_deg is None
    assert P.parse_registration(b"<View/>").kind == "view"
    partial = P.parse_registration(b'<Robot Name="p"><IRSensor Id="3" Angle="170"/></Robot>')
    assert partial.robot_id == 0 and partial.ir_angles_deg == (0.0, 60.0, -60.0, 170.0)


@pytest.mark.parametrize(
    "data",
    [
        b"",
        b"\0",
        b"<Robot",
        b"<Actions/>",
        b'<Robot Id="-1"/>',
        b'<Robot Id="x"/>',
        b'<Robot><IRSensor Id="4" Angle="0"/></Robot>',
        b"<Robot>" + b" " * 1100 + b"</Robot>",
        b'<Robot Name="\xff"/>',
        b'<!DOCTYPE r [<!ENTITY a "aaaa">]><Robot Name="&a;"/>',
    ],
)
def test_bad_registrations_raise_protocol_error(data: bytes) -> None:
    with pytest.raises(P.ProtocolError):
        P.parse_registration(data)


def test_actions_fields_absent_stay_none() -> None:
    a = P.parse_actions(b'<Actions LeftMotor="0.1" EndLed="On"/>\0')
    assert a == Action(left=0.1, end_led=True)
    full = P.parse_actions(
        b'<Actions LeftMotor="-0.2" RightMotor="0.15" ReturningLed="Off" VisitingLed="On">'
        b'<SensorRequests Compass="Yes" IRSensor0="Yes" Ground="No"/><Say><![CDATA[hello <world>]]></Say></Actions>'
    )
    assert full == Action(-0.2, 0.15, None, False, True, ("Compass", "IRSensor0"), "hello <world>")


@pytest.mark.parametrize(
    "bad",
    [
        b'<Actions LeftMotor="nan"/>',
        b'<Actions RightMotor="inf"/>',
        b'<Actions LeftMotor="1_0"/>',
        b"<Start/>",
        b'<?xml version="1.0" encoding="foo"?><Actions/>',
        b'<?xml version="1.0" encoding="utf-16"?><Actions/>',
    ],
)
def test_bad_actions_are_refused(bad: bytes) -> None:
    with pytest.raises(P.ProtocolError):
        P.parse_actions(bad)


def test_actions_round_trip() -> None:
    action = Action(0.05, -0.1, True, None, False, ("Compass",), "a]]>b")
    assert P.parse_actions(P.format_actions(action).encode()) == action


def test_viewer_commands() -> None:
    kinds = [P.parse_viewer_command(t).kind for t in (b"<Start/>", b"<Stop/>\0", b"<LabReq/>", b"<GridReq/>")]
    assert kinds == ["Start", "Stop", "LabReq", "GridReq"]
    assert P.parse_viewer_command(b'<Robot Id="2" Removed="Yes"/>') == P.ViewerCommand("Remove", 2)
    assert P.parse_viewer_command(b"<Reset/>").kind == "Reset"
    with pytest.raises(P.ProtocolError):
        P.parse_viewer_command(b"<Start>" + b"x" * 60 + b"</Start>")  # viewer limit: 63 bytes
    with pytest.raises(P.ProtocolError):
        P.parse_viewer_command(b'<Robot Id="2"/>')


def test_the_score_prints_signed_in_measures_and_unsigned_for_viewers_and_the_log() -> None:
    """The simulator keeps the score unsigned 32-bit; Measures print it %d, the log and the
    viewer %u (§8.1): −100 is ``-100`` in Measures and ``4294967196`` elsewhere."""
    assert P.score_attrs(ScoreInfo(1234567, 3, 0, 2, False, "01")).startswith('Score="1234567" ArrivalTime="3"')
    assert P.score_attrs(ScoreInfo(-100)).startswith('Score="-100"')
    assert P.score_attrs(ScoreInfo(-100), unsigned=True).startswith('Score="4294967196"')


def test_warnings_are_rate_limited() -> None:
    out = io.StringIO()
    complain = Complaints(out, burst=3, interval=60.0)
    for k in range(10):
        complain(f"bad datagram {k}")
    assert complain.total == 10 and out.getvalue().count("bad datagram") == 3
