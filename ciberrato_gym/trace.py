"""The ``ciberrato-trace/1`` format (reference-traces/README.md): read, write, compare.

A trace is a header plus one record per cycle: the true pose, the Measures sensed there (the
line sensor's 7-character string among them, in the line labs), the command sent in reply, the
pose after the move that applied it, the collision counter and, where the header names a
``scoring`` mode, the live score after that move (``next_score``). :func:`trace_files` is the one
rule of where the files the header names are found, for the replay and the viewer alike.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any

from .constants import GPS_QUANTUM, IR_DEFAULT_ANGLES_DEG, IR_QUANTUM
from .formats.errors import FormatError
from .resources import labs_dir

TRACE_FORMAT = "ciberrato-trace/1"
POSE_TOLERANCE = 1e-3  # units
DIR_TOLERANCE_DEG = 0.01
BOUNDARY_TOLERANCE = 1e-3  # an unquantized value this close to a rounding boundary may differ by one quantum


@dataclass
class Trace:
    header: dict[str, Any]
    records: list[dict[str, Any]]


def read_trace(path: str | Path, label: str | None = None) -> Trace:
    """Read and validate a trace file; errors name the file (``label``, default its path) and line."""
    path = Path(path)
    label = str(path) if label is None else label
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError:
        raise FormatError(label, f"is not a text file (a {TRACE_FORMAT} trace is UTF-8 JSON lines)") from None
    except OSError as err:
        raise FormatError(label, f"cannot be read ({err.strerror})") from None
    rows = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        rows.append(_json_object(line, f"{label}:{n}"))
    if not rows or rows[0].get("format") != TRACE_FORMAT:
        raise FormatError(label, f"line 1 must be a header with format {TRACE_FORMAT!r}", attribute="format")
    header, records = rows[0], rows[1:]
    for key in ("lab", "grid"):
        if not isinstance(header.get(key), str) or not header[key]:
            raise FormatError(label, "missing from the header (a file name)", attribute=key)
    for n, rec in enumerate(records, 2):
        for key in ("time", "pose", "cmd"):
            if key not in rec:
                raise FormatError(f"{label}:{n}", "missing from the record", attribute=key)
    return Trace(header, records)


def _json_object(line: str, where: str) -> dict[str, Any]:
    """One line's JSON object; a deeply nested line is refused, not a RecursionError."""
    try:
        row = json.loads(line)
    except json.JSONDecodeError as err:
        raise FormatError(where, f"not JSON ({err.msg})") from None
    except RecursionError:
        raise FormatError(where, "JSON nested too deeply to be a trace record") from None
    if not isinstance(row, dict):
        raise FormatError(where, f"a trace line must be a JSON object, not {type(row).__name__}")
    return row


def contained_name(header: dict[str, Any], key: str, label: str) -> str:
    """The header's file name under ``key``, refused unless it is a relative path that stays in
    the folder it is looked up in (no absolute path, drive or ``..``): a reader that serves
    what it reads (the viewer) must not be led to other files."""
    value = header.get(key)
    if not isinstance(value, str) or not value:
        raise FormatError(label, "must be a file name", attribute=key)
    name = PurePath(value.replace("\\", "/"))
    if name.is_absolute() or value.startswith(("/", "\\")) or ".." in name.parts or ":" in value:
        raise FormatError(label, f"{value!r} must be a relative path inside its folder", attribute=key)
    return value


@dataclass(frozen=True)
class TraceFiles:
    """The files a trace's header names; ``param`` is ``None`` where it names none (the built-in
    defaults of §6.1 apply)."""

    lab: Path
    grid: Path
    param: Path | None


def trace_files(header: dict[str, Any], trace_path: Path, label: str, labs: Path | None = None) -> TraceFiles:
    """Where the header's files are (reference-traces/README.md): ``lab`` and ``grid`` under
    ``labs`` if given, else in ``../labs/`` beside the trace's folder, the shipped labs or the
    trace's folder, the first that has it; ``param`` in the trace's folder. A named file that is
    not there raises :class:`FormatError` naming it: nothing falls back to defaults silently."""
    folder = trace_path.parent
    bases = (labs,) if labs is not None else (folder.parent / "labs", labs_dir(), folder)
    where = f"in {labs}" if labs is not None else "in ../labs, the shipped labs or the trace's folder"
    lab, grid = (_named_file(header, key, label, bases, where) for key in ("lab", "grid"))
    param = _named_file(header, "param", label, (folder,), "in the trace's folder") if header.get("param") else None
    return TraceFiles(lab, grid, param)


def _named_file(header: dict[str, Any], key: str, label: str, bases: tuple[Path, ...], where: str) -> Path:
    """The header's file ``key`` in the first of ``bases`` that has it. The name must stay inside
    its folder (:func:`contained_name`), so only files under these folders are ever read (a link
    placed there by the user is followed, as the user's choice)."""
    name = contained_name(header, key, label)
    for base in bases:
        candidate = base / name
        if candidate.is_file():
            return candidate
    raise FormatError(label, f"{name!r} not found {where}", attribute=key)


def ir_angles(header: dict[str, Any], label: str) -> tuple[float, ...]:
    """The header's ``ir_angles_deg`` (the IR sensors' angles, degrees), else the default ones."""
    try:
        return tuple(float(a) for a in header.get("ir_angles_deg", IR_DEFAULT_ANGLES_DEG))
    except (TypeError, ValueError):
        raise FormatError(label, "must be a list of numbers", attribute="ir_angles_deg") from None


def write_trace(path: str | Path, trace: Trace) -> None:
    with open(path, "w") as fh:
        for row in [trace.header, *trace.records]:
            fh.write(json.dumps(row) + "\n")


def sig6(value: float) -> float:
    """Round to 6 significant digits, the precision the simulator prints poses with."""
    return float(f"{value:.6g}")


# --- comparison --------------------------------------------------------------------------------


def near_boundary(value: float, quantum: float) -> bool:
    """Whether an unquantized value lies within BOUNDARY_TOLERANCE of a round-half-up boundary."""
    steps = value / quantum + 0.5
    return abs(steps - round(steps)) * quantum <= BOUNDARY_TOLERANCE


@dataclass
class Comparison:
    """Mismatch counts per field between a reference trace and a replayed one."""

    compared: int = 0
    mismatches: dict[str, int] = field(default_factory=dict)
    first: dict[str, str] = field(default_factory=dict)

    def add(self, name: str, ok: bool, detail: str) -> None:
        self.mismatches.setdefault(name, 0)
        if not ok:
            self.mismatches[name] += 1
            self.first.setdefault(name, detail)

    @property
    def total(self) -> int:
        return sum(self.mismatches.values())


def _quantized_ok(ref: float | None, ours: float | None, raw: float | None, quantum: float) -> bool:
    if ref is None or ours is None:
        return ref is ours
    if abs(ref - ours) < quantum * 1e-3:
        return True
    return raw is not None and abs(abs(ref - ours) - quantum) < quantum * 1e-3 and near_boundary(raw, quantum)


def _angle_diff_deg(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def compare_records(ref: Iterable[dict[str, Any]], ours: Iterable[dict[str, Any]]) -> Comparison:
    """Field-by-field comparison with the tolerances of reference-traces/README.md.

    ``ours`` records may carry a ``raw`` dict of unquantized values (``ir``, ``compass``,
    ``beacons``, ``gps``), which grants the one-quantum allowance at rounding boundaries.
    """
    cmp = Comparison()
    for r, o in zip(ref, ours):
        cmp.compared += 1
        t = r["time"]
        for key in ("pose", "next_pose"):
            if key in r:
                (rx, ry, rd), (ox, oy, od) = r[key], o[key]
                ok = abs(rx - ox) <= POSE_TOLERANCE and abs(ry - oy) <= POSE_TOLERANCE
                ok = ok and _angle_diff_deg(rd, od) <= DIR_TOLERANCE_DEG
                cmp.add(key, ok, f"t={t}: reference {r[key]}, replay {o[key]}")
        if "collisions" in r:
            cmp.add("collisions", r["collisions"] == o["collisions"], f"t={t}: {r['collisions']} vs {o['collisions']}")
        if "next_score" in r:
            ours = o.get("next_score")  # type: ignore[assignment]
            cmp.add("next_score", r["next_score"] == ours, f"t={t}: {r['next_score']} vs {ours}")
        rm, om, raw = r.get("measures", {}), o.get("measures", {}), o.get("raw", {})
        for key in ("collision", "ground", "line"):
            if key in rm:
                cmp.add(key, rm[key] == om.get(key), f"t={t}: {rm[key]} vs {om.get(key)}")
        if "compass" in rm:
            ok = _quantized_ok(rm["compass"], om.get("compass"), raw.get("compass"), 1.0)
            cmp.add("compass", ok, f"t={t}: {rm['compass']} vs {om.get('compass')}")
        for key, quantum in (("ir", IR_QUANTUM), ("beacons", 1.0), ("gps", GPS_QUANTUM)):
            if key not in rm or rm[key] is None:
                continue
            values = om.get(key) or [None] * len(rm[key])
            raws = raw.get(key) or [None] * len(rm[key])
            for k, (a, b, c) in enumerate(zip(rm[key], values, raws)):
                cmp.add(f"{key}[{k}]", _quantized_ok(a, b, c, quantum), f"t={t}: {a} vs {b} (raw {c})")
    return cmp


def angle_boundary_raw(deg: float) -> float:
    """Unquantized degrees in the form ``_quantized_ok`` expects (wrapped to (−180, 180])."""
    return deg - 360.0 if deg > 180.0 else deg + 360.0 if deg <= -180.0 else deg
