"""Datagram framing (spec §9.1): the trailing NUL, the size limits, strict UTF-8 and no DTDs.

Every message on the wire goes through :func:`encode` on the way out and :func:`decode` on the
way in; nothing else in the package touches bytes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

_FORBIDDEN = (b"<!DOCTYPE", b"<!ENTITY")  # no DTDs: a 1 KB datagram must not expand


class ProtocolError(ValueError):
    """A datagram that is not a valid message of the expected kind (it is ignored)."""


def encode(text: str) -> bytes:
    """A message as sent on the wire: UTF-8 with one trailing NUL (§9.1)."""
    return text.encode() + b"\0"


def decode(data: bytes, limit: int) -> ET.Element:
    """The root element of a datagram: size-checked, NULs stripped, strict UTF-8, no DTD.

    Raises :class:`ProtocolError` and nothing else, whatever the bytes.
    """
    if len(data) > limit:
        raise ProtocolError(f"datagram of {len(data)} bytes exceeds the {limit}-byte limit")
    data = data.rstrip(b"\0")
    if not data.strip():
        raise ProtocolError("empty datagram")
    # every forbidden word begins with "<!", which upper() leaves alone: most datagrams skip the scan
    if b"<!" in data and any(word in data.upper() for word in _FORBIDDEN):
        raise ProtocolError("DTDs and entity declarations are not accepted")
    try:
        data.decode("utf-8")
        return ET.fromstring(data)
    except UnicodeDecodeError:
        raise ProtocolError("datagram is not valid UTF-8") from None
    except (ET.ParseError, ValueError, LookupError) as err:  # LookupError: unknown declared encoding
        raise ProtocolError(f"not well-formed XML ({err})") from None


parse_xml = decode  # the name the server's tests and fuzzers know
