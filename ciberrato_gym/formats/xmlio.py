"""Reading XML the way the CiberRato SAX handlers do: typed attributes, named errors.

Each official file is small; ``xml.etree.ElementTree`` parses it and this module turns
attribute strings into numbers with errors that name file, element and attribute.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

from .errors import FormatError

XmlSource = str | os.PathLike | bytes


def read_root(source: XmlSource, expected: str, name: str | None = None) -> tuple[ET.Element, str]:
    """Parse ``source`` (a path, or XML text/bytes) and check the root element's tag.

    Returns the root and the name used in error messages.
    """
    text, label = load_source(source, name)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise FormatError(label, f"not well-formed XML ({err})") from None
    if root.tag != expected:
        raise FormatError(label, f"root element is <{root.tag}>, expected <{expected}>")
    return root, label


def load_source(source: XmlSource, name: str | None = None) -> tuple[bytes, str]:
    """The bytes of a path or XML text, and the name to use in error messages."""
    if isinstance(source, bytes):
        return source, name or "<bytes>"
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return source.encode(), name or "<string>"
    path = Path(source)
    label = name or str(path)
    try:
        return path.read_bytes(), label
    except FileNotFoundError:
        raise FormatError(label, "file not found") from None
    except IsADirectoryError:
        raise FormatError(label, "is a directory, not a file") from None
    except OSError as err:
        raise FormatError(label, f"cannot be read ({err.strerror})") from None


def get_float(el: ET.Element, attr: str, default: float | None, label: str) -> float:
    """A finite float attribute; ``default`` when absent (``None`` makes it required)."""
    raw = el.get(attr)
    if raw is None:
        if default is None:
            raise FormatError(label, "required attribute is missing", el.tag, attr)
        return default
    try:
        value = float(raw)
    except ValueError:
        raise FormatError(label, f"{raw!r} is not a number", el.tag, attr) from None
    if not math.isfinite(value):
        raise FormatError(label, f"{raw!r} is not a finite number", el.tag, attr)
    return value


def get_int(el: ET.Element, attr: str, default: int | None, label: str) -> int:
    """An integer attribute (C ``atoi``-like: ``"5000.0"`` is accepted as 5000)."""
    value = get_float(el, attr, None if default is None else float(default), label)
    if value != int(value):
        raise FormatError(label, f"{el.get(attr)!r} is not a whole number", el.tag, attr)
    return int(value)


def get_bool(el: ET.Element, attr: str, default: bool) -> bool:
    """CiberRato booleans: exactly ``"On"`` is true, anything else false (spec §6.1)."""
    raw = el.get(attr)
    return default if raw is None else raw == "On"


def fmt_g(value: float) -> str:
    """C's ``%g``: 6 significant digits, as every number the simulator writes."""
    return f"{value:g}"
