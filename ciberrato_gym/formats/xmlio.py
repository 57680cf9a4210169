"""Reading and writing XML the way the CiberRato SAX handlers do: typed attributes, named errors.

Reading is bounded before any world is built (docs/limits.md): the file's size is checked
before it is read, and elements are counted while expat parses, so a file with 200,000
``<Beacon>`` elements stops at the first one past the limit instead of building a huge tree.
Numbers follow one rule (:func:`parse_number`); writers escape every text value
(:func:`xml_attr`) and write numbers that read back exactly (:func:`fmt_exact`).
"""

from __future__ import annotations

import difflib
import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
import xml.parsers.expat as expat
from collections.abc import Mapping, Set
from dataclasses import dataclass, field
from pathlib import Path

from ..constants import MAX_WHOLE_NUMBER, MAX_XML_ELEMENTS, MAX_XML_FILE_BYTES
from .errors import FormatError, FormatWarning

XmlSource = str | os.PathLike | bytes

# C's strtod decimal syntax, ASCII only: Python's float() also takes "1_000" and non-ASCII digits
# ("١٢"), which C's atof does not. inf/nan are matched so that they get the "not finite" message.
_NUMBER = re.compile(
    r"\s*[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf(?:inity)?|nan)\s*", re.I | re.ASCII
)
_CHUNK = 65536  # bytes fed to expat at a time
# The warnings registry of the unknown-element warning: a file read again is not warned about again.
_WARNED: dict[str | tuple[str, type[Warning], int], int] = {}


def parse_number(raw: str) -> float:
    """The one number rule of every CiberRato input (files and datagrams).

    A decimal number in ASCII as C's ``atof`` reads it (sign, digits, point, exponent; blanks
    around it), returned as a float that may be infinite or NaN (callers refuse those). Raises
    ``ValueError`` for anything else: ``"1_000"``, ``"١٢"``, ``"0x10"``, ``"5abc"``, ``""``.
    """
    if not _NUMBER.fullmatch(raw):
        raise ValueError(raw)
    return float(raw)


@dataclass(frozen=True)
class Schema:
    """What a file may hold: the root tag, the known children of each element, per-tag limits.

    ``children`` maps an element to the tags the official parser reads inside it; any other
    child is ignored, as the official parser does, with one :class:`FormatWarning`. ``limits``
    caps the number of elements of a tag in the file (the excess stops the parse).
    """

    root: str
    children: Mapping[str, Set[str]] = field(default_factory=dict)
    limits: Mapping[str, int] = field(default_factory=dict)


class _Bounded:
    """An expat handler that builds an ElementTree, counting elements and noting unknown ones."""

    def __init__(self, schema: Schema, label: str) -> None:
        self.schema, self.label = schema, label
        self.builder = ET.TreeBuilder()
        self.stack: list[str] = []
        self.total = 0
        self.counts: dict[str, int] = {}
        self.unknown: list[tuple[str, str, int]] = []  # (tag, parent, line)
        self.parser = expat.ParserCreate()
        self.parser.StartElementHandler = self.start
        self.parser.EndElementHandler = self.end
        self.parser.EntityDeclHandler = self.entity
        self.parser.buffer_text = True

    def start(self, tag: str, attrs: dict[str, str]) -> None:
        self.total += 1
        if self.total > MAX_XML_ELEMENTS:
            raise FormatError(self.label, f"more than {MAX_XML_ELEMENTS} elements (the limit of one file)", tag)
        count = self.counts[tag] = self.counts.get(tag, 0) + 1
        limit = self.schema.limits.get(tag)
        if limit is not None and count > limit:
            raise FormatError(self.label, f"more than {limit} such elements (the limit of one file)", tag)
        if self.stack:
            parent = self.stack[-1]
            known = self.schema.children.get(parent)
            if known is not None and tag not in known:
                self.unknown.append((tag, parent, self.parser.CurrentLineNumber))
        self.stack.append(tag)
        self.builder.start(tag, attrs)

    def end(self, tag: str) -> None:
        self.stack.pop()
        self.builder.end(tag)

    def entity(self, name: str, *_: object) -> None:
        raise FormatError(self.label, f"entity declarations are not accepted (<!ENTITY {name}>)")


def read_root(source: XmlSource, schema: Schema | str, name: str | None = None) -> tuple[ET.Element, str]:
    """Parse ``source`` (a path, or XML text/bytes) within the limits and check the root's tag.

    Returns the root and the name used in error messages. Unknown children of the elements the
    schema describes are ignored with one :class:`FormatWarning` naming them and their lines.
    """
    if isinstance(schema, str):
        schema = Schema(schema)
    text, label = load_source(source, name)
    handler = _Bounded(schema, label)
    try:
        for i in range(0, len(text), _CHUNK):
            handler.parser.Parse(text[i : i + _CHUNK], False)
        handler.parser.Parse(b"", True)
    except expat.ExpatError as err:
        raise FormatError(label, f"not well-formed XML ({expat.ErrorString(err.code)}: line {err.lineno}, "
                                 f"column {err.offset})") from None  # fmt: skip
    except LookupError as err:  # an encoding expat and Python do not know
        raise FormatError(label, f"not well-formed XML ({err})") from None
    root = handler.builder.close()
    if root.tag != schema.root:
        raise FormatError(label, f"root element is <{root.tag}>, expected <{schema.root}>")
    if handler.unknown:
        _warn_unknown(handler.unknown, schema, label)
    return root, label


def _warn_unknown(unknown: list[tuple[str, str, int]], schema: Schema, label: str) -> None:
    """One warning for every file with elements the official parser skips (a typo such as <Traget>).

    It is issued at the file and line of the first such element, so Python shows it as
    ``FILE:LINE: FormatWarning: …`` followed by that line of the file.
    """
    parts = []
    for tag, parent, line in unknown[:5]:
        guess = difflib.get_close_matches(tag, sorted(schema.children.get(parent, ())), n=1)
        hint = f" (did you mean <{guess[0]}>?)" if guess else ""
        parts.append(f"<{tag}> in <{parent}> at line {line}{hint}")
    more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
    message = f"ignored unknown element(s), as the official parser does: {'; '.join(parts)}{more}"
    warnings.warn_explicit(message, FormatWarning, label, unknown[0][2], __name__, _WARNED)


def load_source(source: XmlSource, name: str | None = None, limit: int = MAX_XML_FILE_BYTES) -> tuple[bytes, str]:
    """The bytes of a path or XML text, and the name to use in error messages.

    A file or text longer than ``limit`` bytes is refused before it is read.
    """
    if isinstance(source, bytes):
        data, label = source, name or "<bytes>"
    elif isinstance(source, str) and source.lstrip().startswith("<"):
        data, label = source.encode(), name or "<string>"
    else:
        data, label = _read_file(Path(source), name, limit)
    if len(data) > limit:
        raise FormatError(label, f"{len(data)} bytes is beyond the limit of {limit} bytes for one file")
    return data, label


def _read_file(path: Path, name: str | None, limit: int) -> tuple[bytes, str]:
    label = name or str(path)
    try:
        size = path.stat().st_size
        if size > limit:
            raise FormatError(label, f"{size} bytes is beyond the limit of {limit} bytes for one file")
        with path.open("rb") as f:
            return f.read(limit + 1), label  # a file growing meanwhile is still cut at the limit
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
        value = parse_number(raw)
    except ValueError:
        raise FormatError(label, f"{raw!r} is not a number", el.tag, attr) from None
    if not math.isfinite(value):
        raise FormatError(label, f"{raw!r} is not a finite number", el.tag, attr)
    return value


def get_int(el: ET.Element, attr: str, default: int | None, label: str) -> int:
    """An integer attribute (C ``atoi``-like: ``"5000.0"`` is accepted as 5000) of at most 32 bits."""
    value = get_float(el, attr, None if default is None else float(default), label)
    if value != int(value):
        raise FormatError(label, f"{el.get(attr)!r} is not a whole number", el.tag, attr)
    if abs(value) > MAX_WHOLE_NUMBER:
        raise FormatError(
            label, f"{el.get(attr)!r} is beyond the range of a whole number (±{MAX_WHOLE_NUMBER})", el.tag, attr
        )
    return int(value)


def get_bool(el: ET.Element, attr: str, default: bool) -> bool:
    """CiberRato booleans: exactly ``"On"`` is true, anything else false (spec §6.1)."""
    raw = el.get(attr)
    return default if raw is None else raw == "On"


def fmt_g(value: float) -> str:
    """C's ``%g``: 6 significant digits, as every number the simulator writes."""
    return f"{value:g}"


def fmt_exact(value: float) -> str:
    """``%g`` when it reads back as the same number (every value of the official files), else
    the shortest text that does (``repr``): ``13.99999999`` is not written as 14."""
    text = f"{value:g}"
    return text if float(text) == value else repr(value)


_ATTR_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "\t": "&#9;", "\n": "&#10;", "\r": "&#13;"}
_ATTR_SPECIAL = re.compile('[&<>"\t\n\r]')


def xml_attr(text: str) -> str:
    """``text`` escaped for a double-quoted XML attribute, so that it reads back unchanged.

    Besides ``& < > "``, tabs and line breaks become character references: a parser would
    otherwise normalise them to spaces.
    """
    return _ATTR_SPECIAL.sub(lambda m: _ATTR_ESCAPES[m.group()], text)
