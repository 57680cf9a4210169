"""The ``<Measures>`` a robot receives each cycle (spec §9.4) and its logged variant (§10).

:func:`format_measures` writes the official layout (tabs, newlines, C ``%g``); :func:`parse_measures`
and :func:`read_measures` read it back into the core's :class:`~ciberrato_gym.physics.robot.Measures`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..constants import MAX_BEACONS, NUM_IR_SENSORS
from ..formats.xmlio import fmt_g
from ..physics.robot import Measures, ScoreInfo, signed_score
from .fields import LED_FIELDS, cdata, count, number, on_off, whole, yes_no
from .framing import ProtocolError, decode

MAX_MEASURES_BYTES = 65_507  # the largest UDP payload (messages of other robots make it grow)
NOT_VISIBLE = "NotVisible"


def score_attrs(score: ScoreInfo, unsigned: bool = False) -> str:
    """The six score attributes shared by Measures ``<Score>``, log ``<Scores>`` and viewer states.

    The simulator keeps the score unsigned 32-bit: Measures print it signed (%d), the log and the
    viewer unsigned (%u), so −100 is ``-100`` in one and ``4294967196`` in the others (§8.1)."""
    value = score.unsigned if unsigned else signed_score(score.score)
    return (
        f'Score="{value}" ArrivalTime="{score.arrival_time}" ReturningTime="{score.returning_time}" '
        f'Collisions="{score.collisions}" Collision="{score.collision}" VisitedMask="{score.visited_mask}"'
    )


def read_score(el: ET.Element) -> ScoreInfo:
    """The score attributes of ``el`` (signed as Measures print them; :func:`signed_score` of %u)."""

    def attr(name: str) -> int:
        return count(el.get(name), name) or 0

    return ScoreInfo(
        score=signed_score(attr("Score")),
        arrival_time=attr("ArrivalTime"),
        returning_time=attr("ReturningTime"),
        collisions=attr("Collisions"),
        collision=el.get("Collision") == "True",
        visited_mask=el.get("VisitedMask", ""),
    )


def format_measures(m: Measures, log_compass: int | None = None) -> str:
    """A Measures block (§9.4). With ``log_compass`` it is the logged variant of §10: Compass
    always present and first, no Score."""
    logged = log_compass is not None
    attrs = [f'Compass="{log_compass}"'] if logged else []
    if m.collision is not None:
        attrs.append(f'Collision="{yes_no(m.collision)}"')
    if not logged and m.compass is not None:
        attrs.append(f'Compass="{m.compass}"')
    if m.ground is not None:
        attrs.append(f'Ground="{m.ground}"')
    lines = [f'<Measures Time="{m.time}">', "\t<Sensors" + "".join(" " + a for a in attrs) + ">"]
    lines += [f'\t\t<IRSensor Id="{k}" Value="{fmt_g(v)}"/>' for k, v in enumerate(m.ir) if v is not None]
    if m.beacons is not None:
        sent = m.beacon_sent or (True,) * len(m.beacons)
        lines += [
            f'\t\t<BeaconSensor Id="{b}" Value="{NOT_VISIBLE if v is None else v}"/>'
            for b, (v, ok) in enumerate(zip(m.beacons, sent))
            if ok
        ]
    if m.gps is not None:
        lines.append(f'\t\t<GPS X="{fmt_g(m.gps[0])}" Y="{fmt_g(m.gps[1])}" />')
    lines.append(f'\t\t<LineSensor Value="{m.line}" />')
    lines += [f'\t\t<Message From="{k}">{cdata(text)}</Message>' for k, text in m.messages]
    if m.score is not None and not logged:
        lines.append(f"\t\t<Score {score_attrs(m.score)} />")
    leds = " ".join(f'{attr}="{on_off(getattr(m, field))}"' for field, attr in LED_FIELDS)
    lines += [
        "\t</Sensors>",
        f"\t<Leds {leds}/>",
        f'\t<Buttons Start="{on_off(m.start)}" Stop="{on_off(m.stop)}"/>',
        "</Measures>",
    ]
    return "\n".join(lines) + "\n"


def parse_measures(data: bytes) -> Measures:
    """A ``<Measures>`` datagram as a client receives it."""
    root = decode(data, MAX_MEASURES_BYTES)
    if root.tag != "Measures":
        raise ProtocolError(f"<{root.tag}> is not <Measures>")
    return read_measures(root)


def _indexed(els: list[ET.Element], what: str, size: int) -> dict[int, str]:
    """``Id → Value`` of sensor elements, each Id checked against the sensor count."""
    values = {}
    for el in els:
        k = whole(el.get("Id"), f"{what} Id", -1)
        if not 0 <= k < size:
            raise ProtocolError(f"{what} Id={el.get('Id')!r} is not 0..{size - 1}")
        values[k] = el.get("Value", "")
    return values


def _beacons(sensors: ET.Element) -> tuple[tuple[int | None, ...] | None, tuple[bool, ...] | None]:
    raw = _indexed(sensors.findall("BeaconSensor"), "BeaconSensor", MAX_BEACONS)
    if not raw:
        return None, None
    n = max(raw) + 1
    values = [None if raw.get(b, NOT_VISIBLE) == NOT_VISIBLE else count(raw[b], "BeaconSensor Value") for b in range(n)]
    return tuple(values), tuple(b in raw for b in range(n))


def _gps(sensors: ET.Element) -> tuple[float, float] | None:
    el = sensors.find("GPS")
    if el is None:
        return None
    return number(el.get("X"), "GPS X") or 0.0, number(el.get("Y"), "GPS Y") or 0.0


def read_measures(root: ET.Element) -> Measures:
    """The fields of a parsed ``<Measures>`` element (sent or logged); a sensor absent is ``None``.

    IR and beacon readings are indexed by Id up to the highest Id present, so Ids not sent
    are ``None`` (the message cannot say how many sensors there are beyond it).
    """
    sensors = root.find("Sensors")
    s = sensors if sensors is not None else ET.Element("Sensors")
    ir = _indexed(s.findall("IRSensor"), "IRSensor", NUM_IR_SENSORS)
    beacons, beacon_sent = _beacons(s)
    line = s.find("LineSensor")
    score = s.find("Score")
    leds, buttons = root.find("Leds"), root.find("Buttons")
    led = {field: leds is not None and leds.get(attr) == "On" for field, attr in LED_FIELDS}
    collision = s.get("Collision")
    return Measures(
        time=count(root.get("Time"), "Measures Time") or 0,
        collision=None if collision is None else collision == "Yes",
        compass=count(s.get("Compass"), "Compass"),
        ground=count(s.get("Ground"), "Ground"),
        ir=tuple(number(ir.get(k), "IRSensor Value") for k in range(max(ir) + 1)) if ir else (),
        beacons=beacons,
        beacon_sent=beacon_sent,
        gps=_gps(s),
        line="" if line is None else line.get("Value", ""),
        start=buttons is not None and buttons.get("Start") == "On",
        stop=buttons is not None and buttons.get("Stop") == "On",
        messages=tuple((whole(el.get("From"), "Message From", 0), el.text or "") for el in s.findall("Message")),
        score=None if score is None else read_score(score),
        **led,
    )
