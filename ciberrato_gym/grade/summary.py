"""The summary table of a campaign: per maze and overall, the median cycles with a 95 % interval and the perfect runs.

A run that did not finish in its start cell has no finish time: it counts as slower than any
finished run (+∞) in the median and its interval, so that failures move the median instead of
vanishing from it; a median that is such a run prints as ``-``. The interval is the
distribution-free one of the order statistics (the binomial(n, ½) rule): with fewer than 6 runs no
pair of order statistics covers 95 %, and the table then shows min–max with its real coverage.
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

LEVEL = 0.95
ALL = "all"


def median_interval(values: Sequence[float], level: float = LEVEL) -> tuple[float, float, float]:
    """(low, high, coverage): the narrowest order-statistic interval ``[x(j), x(n+1-j)]`` whose
    coverage of the median, ``1 - 2 P(Bin(n, ½) < j)``, is at least ``level``; min–max (and its
    lower coverage) when even that falls short."""
    data = sorted(values)
    n = len(data)
    if n == 0:
        return math.nan, math.nan, 0.0
    below = 0.0  # P(Bin(n, 1/2) < j)
    best = 1
    for j in range(1, n // 2 + 1):
        below += math.comb(n, j - 1) / 2**n
        if 1 - 2 * below < level:
            break
        best = j
    coverage = 1 - 2 * sum(math.comb(n, i) for i in range(best)) / 2**n
    return data[best - 1], data[n - best], coverage


def finish_time(record: dict[str, Any]) -> float:
    """The run's cycles if it finished in its start cell, else +∞ (see the module docstring)."""
    return float(record["cycles"]) if record.get("finished_at_start") else math.inf


@dataclass
class Row:
    """One line of the table."""

    maze: str
    runs: int
    ok: int
    finished: int
    perfect: int
    median: float
    low: float
    high: float
    coverage: float
    worst: float
    collisions: int
    map_min: float | None
    path_min: float | None
    wall_median: float


def _ratio(record: dict[str, Any]) -> float | None:
    if record.get("map_max") is None:
        return None
    return record["map_score"] / record["map_max"] if record["map_max"] else 0.0


def _min(values: Iterable[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return min(present) if present else None


def row(maze: str, records: list[dict[str, Any]]) -> Row:
    times = [finish_time(r) for r in records]
    low, high, coverage = median_interval(times)
    return Row(
        maze=maze,
        runs=len(records),
        ok=sum(r["status"] == "ok" for r in records),
        finished=sum(bool(r.get("finished_at_start")) for r in records),
        perfect=sum(bool(r.get("perfect")) for r in records),
        median=statistics.median(times),
        low=low,
        high=high,
        coverage=coverage,
        worst=max(times),
        collisions=sum(int(r.get("collisions", 0)) for r in records),
        map_min=_min(_ratio(r) for r in records),
        path_min=_min(r.get("path_score") for r in records),
        wall_median=statistics.median(float(r.get("wall_s", 0.0)) for r in records),
    )


def rows(records: list[dict[str, Any]]) -> list[Row]:
    """One row per maze (by name), then one for all runs (with several mazes)."""
    by_maze: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_maze.setdefault(r["maze"], []).append(r)
    out = [row(maze, by_maze[maze]) for maze in sorted(by_maze)]
    if len(by_maze) > 1:
        out.append(row(ALL, records))
    return out


def _cycles(value: float) -> str:
    return "-" if math.isinf(value) else f"{value:.0f}"


def _interval(r: Row) -> str:
    if math.isinf(r.low):
        return "-"  # even its low end is a run that did not finish
    text = f"{_cycles(r.low)}-{_cycles(r.high)}"
    return text if r.coverage >= LEVEL else f"{text} ({100 * r.coverage:.0f}%)"


def _score(value: float | None, percent: bool = False) -> str:
    if value is None:
        return "-"
    return f"{100 * value:.0f}%" if percent else f"{value:.2f}"


HEADER = ("maze", "runs", "ok", "fin", "perfect", "cyc med", "95% interval", "worst", "coll", "map min", "path min",
          "wall s")  # fmt: skip


def table(records: list[dict[str, Any]]) -> str:
    """The summary table as Markdown (a terminal reads it, and it pastes into a README)."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "|".join(["---"] + ["--:"] * (len(HEADER) - 1)) + "|"]
    for r in rows(records):
        cells = (r.maze, r.runs, r.ok, r.finished, r.perfect, _cycles(r.median), _interval(r), _cycles(r.worst),
                 r.collisions, _score(r.map_min, percent=True), _score(r.path_min), f"{r.wall_median:.1f}")  # fmt: skip
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def statuses(records: list[dict[str, Any]]) -> str:
    """``30 runs: 28 ok, 1 crash, 1 timeout``, and the wall time of the runs."""
    counts = Counter(r["status"] for r in records)
    walls = [float(r.get("wall_s", 0.0)) for r in records]
    parts = ", ".join(f"{n} {status}" for status, n in counts.most_common())
    timing = f"; run wall time min {min(walls):.1f} / median {statistics.median(walls):.1f} / max {max(walls):.1f} s"
    return f"{len(records)} runs: {parts}{timing if walls else ''}"
