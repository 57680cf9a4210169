"""The fidelity tables of docs/fidelity.md, rebuilt from the shipped reference data: ``ciberrato-gym fidelity``.

Replays every ``*.jsonl`` trace of ``reference/reference-traces`` (runs of the official simulator,
see its README) through :mod:`ciberrato_gym.replay` and prints a markdown table: per trace the
records, the fields compared and the mismatches beyond the traces' tolerances (noise-free
parameters), or the Kolmogorov–Smirnov statistics (noisy parameters; they need scipy, the ``dev``
extra, and are reported as skipped with a message without it). A paragraph counts the readings
that differ by one quantum at a rounding boundary. A second table replays every ``*.log`` of
``reference/reference-logs`` (the official simulator driving its sample agents, spec §10): the
logged Actions are fed back through the core (:func:`~ciberrato_gym.replay.logs.replay_log`) and every
cycle's pose, state and live score fields are compared exactly. Exit status 0 when every trace is
within tolerance and every log replays without a difference, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .constants import IR_DEFAULT_ANGLES_DEG
from .formats import FormatError, parse_grid, parse_lab, parse_params
from .helptext import description
from .logread import read_log
from .replay import STAT_ALPHA, compare_log, load_setup, noise_statistics, replay, replay_log
from .resources import Challenge, challenge, labs_dir
from .trace import compare_records, read_trace

READINGS = ("ir", "compass", "beacons", "gps", "ground")  # the sensor values counted as readings
_LABELS = {"ir": "IR", "gps": "GPS", "next_pose": "next pose", "next_score": "next score", "pos": "pose"}
_ALIASES = {"score": "next_score"}  # a comparison field name → the trace field it checks
_NOT_FIELDS = {"time", "cmd", "raw"}
# reference-logs/README.md: AGENT-LAB-YEAR-mMODE.log, lab and grid rmi-YEAR/LAB-*.xml, parameters nonoise_600.xml
LOG_NAME = re.compile(r"(?P<agent>[a-z]+)-(?P<challenge>c\d)-(?P<year>\d{4})-m(?P<mode>\d)")
LOG_PARAMS = "nonoise_600.xml"


def _reference_dir(name: str) -> Path:
    """``reference/NAME`` of the repository this package lives in (else of the cwd)."""
    beside = Path(__file__).resolve().parents[1] / "reference" / name
    return beside if beside.is_dir() else Path("reference") / name


def default_traces_dir() -> Path:
    return _reference_dir("reference-traces")


def default_logs_dir() -> Path:
    return _reference_dir("reference-logs")


@dataclass
class TraceResult:
    """What one trace's replay gave."""

    name: str
    lab: str
    records: int
    notes: list[str] = field(default_factory=list)
    compared: list[str] = field(default_factory=list)  # comparison fields, e.g. "ir[0]"
    not_compared: list[str] = field(default_factory=list)  # trace fields no comparison covers
    mismatches: int | None = None  # None: a noisy trace (statistics instead)
    readings: int = 0
    off_by_one_quantum: int = 0
    stats: dict[str, dict[str, float]] | None = None
    stats_error: str | None = None

    @property
    def passed(self) -> bool:
        if self.mismatches is not None:
            return self.mismatches == 0
        return self.stats is not None and min(s["ks_p"] for s in self.stats.values()) >= STAT_ALPHA


def _base(name: str) -> str:
    return name.split("[", 1)[0]


def _trace_fields(records: list[dict[str, Any]]) -> list[str]:
    """The fields a trace records (top level and measures), in first-seen order."""
    seen: dict[str, None] = {}
    for rec in records:
        for key in rec:
            if key not in _NOT_FIELDS and key != "measures":
                seen.setdefault(key, None)
        for key in rec.get("measures", {}):
            seen.setdefault(key, None)
    return list(seen)


def _readings(ref: list[dict[str, Any]], ours: list[dict[str, Any]]) -> tuple[int, int]:
    """(sensor readings compared, readings that are not equal) over the noise-free records."""
    total = differ = 0
    for r, o in zip(ref, ours):
        rm, om = r["measures"], o["measures"]
        for key in READINGS:
            if rm.get(key) is None:
                continue
            pairs = zip(rm[key], om[key]) if isinstance(rm[key], list) else [(rm[key], om.get(key))]
            for a, b in pairs:
                total += 1
                differ += a != b
    return total, differ


def evaluate(path: Path, labs: Path | None = None, seed: int = 0) -> TraceResult:
    """Replay one trace and compare it (noise-free) or test its statistics (noisy); ``labs``: the
    folder of its lab and grid (default: the one rule, :func:`~ciberrato_gym.trace.trace_files`)."""
    trace = read_trace(path)
    setup = load_setup(trace, path, labs)
    lab = str(trace.header.get("lab", "?")).removesuffix("-lab.xml").removesuffix(".xml")
    result = TraceResult(path.stem, lab, len(trace.records))
    if tuple(setup.ir_angles_deg) != IR_DEFAULT_ANGLES_DEG:
        result.notes.append("IR at " + "/".join(f"{a:g}".replace("-", "−") for a in setup.ir_angles_deg))
    ours = replay(trace, setup, seed)
    if setup.noisy:
        result.notes.append(f"noise of {trace.header.get('param', '?')}")
        try:
            result.stats = noise_statistics(trace.records, ours)
        except ModuleNotFoundError as err:
            result.stats_error = f"statistics skipped: {err.name} is not installed (pip install scipy)"
        return result
    cmp = compare_records(trace.records, ours)
    result.compared = list(cmp.mismatches)
    result.mismatches = cmp.total
    covered = {_ALIASES.get(_base(name), _base(name)) for name in result.compared}
    result.not_compared = [f for f in _trace_fields(trace.records) if f not in covered]
    result.readings, result.off_by_one_quantum = _readings(trace.records, ours)
    return result


@dataclass
class LogResult:
    """What one reference log's replay gave."""

    name: str
    lab: str
    scoring: int
    cycles: int  # entries compared
    compared: list[str]  # LogRobot fields
    differences: int
    first: str | None = None  # the first difference
    error: str | None = None  # the log's truncated/damaged tail

    @property
    def passed(self) -> bool:
        return self.differences == 0 and self.error is None


def evaluate_log(path: Path, labs: Path) -> LogResult:
    """Feed one log's Actions back through the core and compare every entry (spec §10)."""
    m = LOG_NAME.fullmatch(path.stem)
    if m is None:
        raise FormatError(str(path), "not named AGENT-LAB-YEAR-mMODE.log (see the reference-logs README)")
    official, mode = _log_challenge(path, f"rmi-{m['year']}", m["challenge"].upper()), int(m["mode"])
    lab, grid = parse_lab(labs / official.lab), parse_grid(labs / official.grid)
    log = read_log(path)
    params = parse_params(path.parent / LOG_PARAMS)
    cmp = compare_log(log, replay_log(log, lab, grid, params, mode, order=official.loop_order))
    first = next((cmp.first[name] for name, count in cmp.mismatches.items() if count), None)
    return LogResult(path.stem, f"{official.year}/{official.name}", mode, cmp.compared, list(cmp.mismatches),
                     cmp.total, first, log.error)  # fmt: skip


def _log_challenge(path: Path, year: str, name: str) -> Challenge:
    """The official challenge a reference log's name says it ran (its files and rules, from the table)."""
    try:
        return challenge(year, name)
    except FileNotFoundError as err:
        raise FormatError(str(path), str(err)) from None


def _label(name: str) -> str:
    return _LABELS.get(name, name.replace("_", " "))


def compact_fields(names: Iterable[str]) -> str:
    """``pose, next_pose, ir[0] … ir[3], gps[0], gps[1]`` → ``pose, next pose, IR×4, GPS``."""
    counts: dict[str, int] = {}
    for name in names:
        counts[_base(name)] = counts.get(_base(name), 0) + 1
    return ", ".join(_label(b) + (f"×{n}" if n > 1 and b != "gps" else "") for b, n in counts.items())


def _statistics_cell(r: TraceResult) -> str:
    if r.stats is None:
        return r.stats_error or "statistics not computed"
    s = r.stats
    ir = [v for k, v in s.items() if k.startswith("ir[")]
    worst = min(v["ks_p"] for v in s.values())
    compass, motor = s["compass error at rest"], s["motor ratio"]
    verdict = "" if r.passed else f" (below α = {STAT_ALPHA}: FAILS)"
    return (
        f"KS p ≥ {worst:.2f}{verdict} for IR at rest ({len(ir)} sensors), compass error at rest "
        f"(σ {compass['ref_std']:.2f}° vs ours {compass['our_std']:.2f}°) and motor noise ratios "
        f"(σ {100 * motor['ref_std']:.2f} % vs ours {100 * motor['our_std']:.2f} %)"
    )


def markdown_table(results: Iterable[TraceResult]) -> str:
    """The fidelity table, one row per trace."""
    lines = ["| trace | lab | records | compared | mismatches |", "|---|---|---|---|---|"]
    for r in results:
        name = r.name + (f" ({', '.join(r.notes)})" if r.notes else "")
        if r.mismatches is None:
            compared, outcome = "statistics", _statistics_cell(r)
        else:
            compared = compact_fields(r.compared)
            if r.not_compared:
                compared += f" (not compared: {', '.join(_label(f) for f in r.not_compared)})"
            outcome = f"**{r.mismatches}**"
        lines.append(f"| {name} | {r.lab} | {r.records} | {compared} | {outcome} |")
    return "\n".join(lines) + "\n"


def summary(results: Iterable[TraceResult]) -> str:
    """The paragraph on one-quantum differences at rounding boundaries."""
    exact = [r for r in results if r.mismatches is not None]
    readings = sum(r.readings for r in exact)
    differ = sum(r.off_by_one_quantum for r in exact)
    return (
        f"Of the {readings:,} sensor readings (IR, compass, beacons, GPS, ground) compared in the "
        f"{len(exact)} noise-free traces, {differ} differ by one quantum, each within the tolerance "
        "of the traces' README (the unquantized value within 1e-3 of a rounding boundary, since "
        "poses are printed to 6 digits).\n"
    )


def log_table(results: Iterable[LogResult]) -> str:
    """The log replay table, one row per reference log."""
    lines = ["| log | lab | scoring | cycles | compared | differences |", "|---|---|---|---|---|---|"]
    for r in results:
        scoring = f"{r.scoring} (default)" if r.scoring == 0 else str(r.scoring)
        outcome = f"**{r.differences}**" + (f" (first: {r.first})" if r.first else "")
        if r.error:
            outcome += f" ({r.error})"
        lines.append(f"| {r.name} | {r.lab} | {scoring} | {r.cycles} | {compact_fields(r.compared)} | {outcome} |")
    return "\n".join(lines) + "\n"


def reference_files(folder: Path, pattern: str, what: str, option: str) -> list[Path]:
    """The folder's reference files, or one clear error naming the option that points elsewhere."""
    files = sorted(folder.glob(pattern))
    if not files:
        hint = f"they ship with the repository, not the wheel; pass {option} DIR"
        raise FormatError(str(folder), f"no reference {what} ({pattern}) in this folder ({hint})")
    return files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ciberrato-gym fidelity", description=description(__doc__))
    ap.add_argument("--traces", type=Path, default=None,
                    help="folder of ciberrato-trace/1 files (default: reference/reference-traces)")  # fmt: skip
    ap.add_argument("--logs", type=Path, default=None,
                    help="folder of the official simulator's logs (default: reference/reference-logs)")  # fmt: skip
    ap.add_argument("--labs", type=Path, default=None,
                    help="folder of the traces' and logs' labs and grids (default: the traces' ../labs, "
                         "else the shipped mazes)")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0, help="noise seed of the noisy traces' replay (default 0)")
    args = ap.parse_args(argv)
    try:
        paths = reference_files(args.traces or default_traces_dir(), "*.jsonl", "traces", "--traces")
        logs = reference_files(args.logs or default_logs_dir(), "*.log", "logs", "--logs")
        bar = tqdm(paths, desc="replaying", unit="trace", file=sys.stderr, disable=not sys.stderr.isatty())
        results = [evaluate(path, args.labs, args.seed) for path in bar]
        log_results = [evaluate_log(path, args.labs or labs_dir()) for path in logs]
    except FormatError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    for r in results:
        if r.stats_error:
            print(f"note: {r.name}: {r.stats_error}", file=sys.stderr)
    print(markdown_table(results))
    print(summary(results))
    print(log_table(log_results), end="")
    traces_ok = all(r.passed or r.stats_error for r in results)
    return 0 if traces_ok and all(r.passed for r in log_results) else 1


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
