"""A racing search space: named parameters, each with a range, a scale and a type, in code or a TOML file.

The TOML file (``load_space``) holds one ``[[param]]`` table per parameter::

    [[param]]
    name = "KP"        # the trial's parameter name: a letter or _, then letters, digits, _
    low = 0.05
    high = 5.0
    log = true         # optional (false): sample on a log scale; needs low > 0
    integer = false    # optional (false): whole numbers only; low and high must be whole
    default = 0.5      # optional: the value of the first candidate (the hand set); all or none

Every mistake is one ``ValueError`` naming the file, the table and the field.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")  # also an environment variable name and a {placeholder}
FIELDS = ("name", "low", "high", "log", "integer", "default")


@dataclass(frozen=True)
class Param:
    """One tuned parameter: ``low ≤ value ≤ high``, on a log scale if ``log``, whole if ``integer``."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False
    default: float | None = None

    def distribution(self) -> Any:
        """Optuna's distribution for the parameter."""
        from optuna.distributions import FloatDistribution, IntDistribution

        if self.integer:
            return IntDistribution(int(self.low), int(self.high), log=self.log)
        return FloatDistribution(self.low, self.high, log=self.log)


def distributions(space: tuple[Param, ...]) -> dict[str, Any]:
    """``{name: distribution}``: what ``study.ask`` takes."""
    return {p.name: p.distribution() for p in space}


def defaults(space: tuple[Param, ...]) -> dict[str, float] | None:
    """The first candidate (every parameter's ``default``, ``int`` if integer), None if the space gives none."""
    if not space or any(p.default is None for p in space):
        return None
    return {p.name: int(p.default) if p.integer else float(p.default) for p in space if p.default is not None}


def _number(where: str, table: dict[str, Any], key: str) -> float:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: {key} = {value!r} is not a finite number")
    return float(value)


def _flag(where: str, table: dict[str, Any], key: str) -> bool:
    value = table.get(key, False)
    if not isinstance(value, bool):
        raise ValueError(f"{where}: {key} = {value!r} must be true or false")
    return value


def parse_param(where: str, table: Any) -> Param:
    """One ``[[param]]`` table, checked (``where`` names it in errors)."""
    if not isinstance(table, dict):
        raise ValueError(f"{where}: expected a table with name, low and high")
    if "name" not in table:
        raise ValueError(f"{where}: missing name")
    name = table["name"]
    if not isinstance(name, str) or not NAME.fullmatch(name):
        raise ValueError(f"{where}: name = {name!r} must be a letter or _ then letters, digits or _")
    where = f"{where} ({name})"
    unknown = sorted(set(table) - set(FIELDS))
    if unknown:
        raise ValueError(f"{where}: unknown field {unknown[0]!r} (fields: {', '.join(FIELDS)})")
    for key in ("low", "high"):
        if key not in table:
            raise ValueError(f"{where}: missing {key}")
    low, high = _number(where, table, "low"), _number(where, table, "high")
    log, integer = _flag(where, table, "log"), _flag(where, table, "integer")
    if not low < high:
        raise ValueError(f"{where}: low = {low:g} must be below high = {high:g}")
    if log and low <= 0:
        raise ValueError(f"{where}: log = true needs low > 0 (low = {low:g})")
    if integer and not (low.is_integer() and high.is_integer()):
        raise ValueError(f"{where}: integer = true needs whole low and high ({low:g}, {high:g})")
    default = _number(where, table, "default") if "default" in table else None
    if default is not None and not low <= default <= high:
        raise ValueError(f"{where}: default = {default:g} is outside [{low:g}, {high:g}]")
    if default is not None and integer and not default.is_integer():
        raise ValueError(f"{where}: default = {default:g} must be whole (integer = true)")
    return Param(name, low, high, log, integer, default)


def _toml() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    else:  # an else branch, so that mypy (3.11) skips it
        try:
            import tomli  # the same parser, for Python 3.10
        except ImportError:
            raise ValueError("reading a search-space TOML file on Python 3.10 needs tomli: pip install tomli") from None
        return tomli


def parse_space(text: str, source: str) -> tuple[Param, ...]:
    """The parameters of a TOML text (``source`` names it in errors)."""
    toml = _toml()
    try:
        document = toml.loads(text)
    except toml.TOMLDecodeError as err:
        raise ValueError(f"{source}: not TOML: {err}") from None
    unknown = sorted(set(document) - {"param"})
    if unknown:
        raise ValueError(f"{source}: unknown key {unknown[0]!r} (expected [[param]] tables)")
    tables = document.get("param")
    if not isinstance(tables, list) or not tables:
        raise ValueError(f"{source}: no [[param]] table")
    space = tuple(parse_param(f"{source}: [[param]] {i + 1}", t) for i, t in enumerate(tables))
    names = [p.name for p in space]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"{source}: parameter {twice[0]!r} is defined twice")
    given = [p.default is not None for p in space]
    if any(given) and not all(given):
        missing = next(p.name for p in space if p.default is None)
        raise ValueError(f"{source}: [[param]] {missing!r} has no default while others do (all or none)")
    return space


def load_space(path: str | Path) -> tuple[Param, ...]:
    """The parameters of a search-space TOML file (see the module docstring)."""
    path = Path(path)
    return parse_space(path.read_text(encoding="utf-8"), str(path))
