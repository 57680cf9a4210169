"""The few GNU Awk rules the official scoring scripts depend on (spec §8.2, §8.3, §8.5.8).

The scripts are judged by what gawk prints, so the scorers reproduce gawk's handling of values:

* records: the text split at ``\\n`` (a CR stays in the record), no empty record after a final newline;
* fields: the default field splitting, at runs of blanks, tabs and newlines (a CR stays in a field);
* a string's numeric value: its leading decimal number (sign, digits, point, exponent), 0 if it has none,
  and 0 for hexadecimal or a leading letter (gawk without ``--non-decimal-data``);
* "looks numeric" (a *strnum*): the whole field, blanks around it allowed, is such a number; only then does
  a comparison with a number compare numbers, otherwise the number is turned into a string and compared;
* a number as a string (``print``, concatenation, array subscripts): integral values as integers, others
  with ``%.6g`` (CONVFMT / OFMT); infinities and NaN as ``+inf``, ``-inf``, ``+nan``, ``-nan``;
* ``x ^ n`` for an integral n by repeated squaring, as gawk does (not ``pow``).
"""

from __future__ import annotations

import math
import re
import sys

FIELD_SEPARATORS = re.compile(r"[ \t\n]+")
AWK_SPACE = " \t\n\r\v\f"  # C isspace: what gawk trims around a number
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_SPECIAL = re.compile(r"[+-](?:inf(?:inity)?|nan)", re.IGNORECASE)
_HEX = re.compile(r"[+-]?0[xX]")
_LONG_LIMIT = 2**63


class AwkFatalError(Exception):
    """What makes gawk stop with ``fatal:`` and exit status 2 (division by zero)."""


def records(text: str) -> list[str]:
    """The records of a file as awk reads them with the default RS."""
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def fields(record: str) -> list[str]:
    """``$1 … $NF`` under the default FS: leading and trailing blanks ignored."""
    return [f for f in FIELD_SEPARATORS.split(record) if f]


def field(record: str, number: int) -> str:
    """``$number`` (1-based); the empty string past NF."""
    found = fields(record)
    return found[number - 1] if number <= len(found) else ""


def _leading_number(text: str) -> tuple[float, int]:
    """(value, characters used) of the number strtod reads at the start of ``text`` (after blanks)."""
    stripped = text.lstrip(AWK_SPACE)
    skipped = len(text) - len(stripped)
    if not stripped or stripped[0].isalpha() or _HEX.match(stripped):
        return 0.0, 0
    special = _SPECIAL.match(stripped)
    if special:
        word = special.group()
        value = math.nan if word[1:].lower() == "nan" else math.inf
        return (math.copysign(value, -1.0) if word[0] == "-" else value), skipped + len(word)
    match = _DECIMAL.match(stripped)
    if not match:
        return 0.0, 0
    return float(match.group()), skipped + match.end()


def to_number(text: str) -> float:
    """A string's numeric value (``s + 0``)."""
    return _leading_number(text)[0]


def _out_of_range(text: str, value: float) -> bool:
    """strtod's ERANGE: a decimal that overflows, or one with a non-zero digit that underflows."""
    if math.isinf(value):
        return not _SPECIAL.search(text)
    mantissa = re.split(r"[eE]", text)[0]
    return abs(value) < sys.float_info.min and any(c in "123456789" for c in mantissa)


def looks_numeric(text: str) -> bool:
    """Whether a field is a strnum: nothing but one number, blanks around it allowed."""
    core = text.strip(AWK_SPACE)
    if not core:
        return False
    value, used = _leading_number(core)
    return used == len(core) and not _out_of_range(core, value)


def to_string(value: float) -> str:
    """A number as gawk writes it (CONVFMT / OFMT ``%.6g``, integral values as integers)."""
    if math.isnan(value):
        return "-nan" if math.copysign(1.0, value) < 0 else "+nan"
    if math.isinf(value):
        return "+inf" if value > 0 else "-inf"
    if value == int(value):
        return str(int(value)) if abs(value) < _LONG_LIMIT else f"{value:.0f}"
    return f"{value:.6g}"


def power(base: float, exponent: int) -> float:
    """``base ^ exponent`` for an integral exponent, by gawk's repeated squaring."""
    if exponent == 0:
        return 1.0
    n, mult = abs(exponent), 1.0
    while n > 1:
        if n % 2 == 1:
            mult *= base
        base *= base
        n //= 2
    result = mult * base
    return result if exponent > 0 else 1.0 / result


def differs_from_zero(text: str | None) -> bool:
    """``v != 0`` for a field value (``None``: a variable never set, which equals 0)."""
    if text is None:
        return False
    if looks_numeric(text):
        return to_number(text) != 0
    return text != "0"


def less_than(number: float, text: str) -> bool:
    """``number < v`` for a field value v: numeric if v looks numeric, else as strings."""
    if looks_numeric(text):
        return number < to_number(text)
    return to_string(number) < text


def divide(a: float, b: float) -> float:
    """``a / b``; gawk stops with a fatal error on a zero divisor."""
    if b == 0:
        raise AwkFatalError("fatal: division by zero attempted")
    return a / b
