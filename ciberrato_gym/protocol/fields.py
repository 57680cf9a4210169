"""Attribute values of the messages: numbers, whole numbers, On/Off, Yes/No, CDATA text.

Numbers follow the one number rule of every CiberRato input
(:func:`ciberrato_gym.formats.xmlio.parse_number`); text values written into attributes are
escaped by :func:`ciberrato_gym.formats.xmlio.xml_attr`, the one escaping function.
"""

from __future__ import annotations

import math

from ..constants import MAX_WHOLE_NUMBER
from ..formats.xmlio import parse_number
from .framing import ProtocolError

MAX_ID = 10**6  # a robot or sensor Id beyond this is a malformed datagram, not a real Id
# The robot's LED fields and their attribute names, in the order Measures write them.
LED_FIELDS = (("end_led", "EndLed"), ("returning_led", "ReturningLed"), ("visiting_led", "VisitingLed"))
LED_ATTRS = tuple(attr for _, attr in LED_FIELDS)
_NUMBERS: dict[str, float] = {}  # finite numbers already read: a robot's readings repeat cycle after cycle
_NUMBERS_CAP = 4096  # emptied when full, so that a flood of distinct values costs no memory


def number(raw: str | None, what: str) -> float | None:
    """A finite number attribute, ``None`` when absent."""
    if raw is None:
        return None
    known = _NUMBERS.get(raw)
    if known is not None:
        return known
    try:
        value = parse_number(raw)
    except ValueError:
        raise ProtocolError(f"{what}={raw!r} is not a number") from None
    if not math.isfinite(value):
        raise ProtocolError(f"{what}={raw!r} is not finite")
    if len(_NUMBERS) >= _NUMBERS_CAP:
        _NUMBERS.clear()
    _NUMBERS[raw] = value
    return value


def whole(raw: str | None, what: str, default: int, limit: int = MAX_ID) -> int:
    """A whole number attribute of at most ``limit`` in size (C ``atoi``-like: ``"5.0"`` is 5)."""
    value = number(raw, what)
    if value is None:
        return default
    if value != int(value) or abs(value) > limit:
        raise ProtocolError(f"{what}={raw!r} is not a whole number within ±{limit}")
    return int(value)


def count(raw: str | None, what: str) -> int | None:
    """An optional whole number of up to 32 bits (times, scores, readings); ``None`` when absent."""
    return None if raw is None else whole(raw, what, 0, MAX_WHOLE_NUMBER)


def on_off(flag: bool) -> str:
    """CiberRato booleans as written: On or Off."""
    return "On" if flag else "Off"


def is_on(raw: str | None) -> bool | None:
    """An On/Off attribute as read: ``None`` when absent, true only for exactly ``On`` (§6.1)."""
    return None if raw is None else raw == "On"


def yes_no(flag: bool) -> str:
    """The Yes/No booleans of Measures (Collision) and requests."""
    return "Yes" if flag else "No"


def cdata(text: str) -> str:
    """``text`` inside ``<![CDATA[…]]>``: a ``]]>`` in it is split across two sections."""
    return "<![CDATA[" + text.replace("]]>", "]]]]><![CDATA[>") + "]]>"
