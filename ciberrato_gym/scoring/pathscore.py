"""Score an agent's ``.path`` against ``planning.out``, as the current ``planning_score.awk`` does (§8.3).

Rules: the first and the last point must be ``0 0`` (else 0); every step must go to a
4-neighbouring cell (±2 units in x or y) through an ``X`` gap of the reference map (else
"Error in path" and 0); a point on a digit visits that target. With robDist the summed step
lengths and bestDist planning.out's tour length::

    score = min(bestDist / robDist − unvisited / nTargets,  visited / nTargets)

so 1.0 is the maximum. Fields after the first two of a line are ignored (``0 0 # start``).

Choices where the script gives none (docs/scoring.md): blank lines are skipped; a line with
fewer than two fields or non-numeric ones is an error (where awk would silently read 0) and the
score is 0; a path with no step scores 0 (the script would divide by zero); nTargets is the
number of distinct digits in the reference map, and with none the score is min(ratio, 1).
The score is not floored at 0.
"""

from __future__ import annotations

import math
import string
from dataclasses import dataclass, field

from ..constants import CELL_SIZE, MAP_LINES
from ..formats.errors import FormatError
from .mapfile import OPEN, MapCanvas, map_lines

PATH_MAX_SCORE = 1.0
PATH_ERROR = "Error in path"


@dataclass
class PathScore:
    """The official path score (max 1.0), why it is 0 if it is, the targets visited and robDist."""

    score: float
    max: float = PATH_MAX_SCORE
    error: str | None = None
    visited: list[int] = field(default_factory=list)
    length: float = 0.0
    malformed: bool = False  # the path file itself could not be read (garbage), not just a bad path


@dataclass(frozen=True)
class PlanningReference:
    """What the scorer needs from planning.out: the map, the best tour and its length."""

    canvas: MapCanvas
    tour: tuple[int, ...]
    best_length: float
    targets: int


def parse_planning(text: str, source: str = "planning.out") -> PlanningReference:
    """Read planning.out; raises :class:`FormatError` if it has no tour and length lines."""
    lines = map_lines(text)
    if len(lines) < MAP_LINES + 2:
        raise FormatError(source, f"has {len(lines)} lines; a planning.out has {MAP_LINES} map lines, a tour, a length")
    try:
        tour = tuple(int(field) for field in lines[MAP_LINES].split())
        best = float(lines[MAP_LINES + 1].split()[0])
    except (ValueError, IndexError):
        raise FormatError(source, f"lines {MAP_LINES + 1}-{MAP_LINES + 2} are not a tour and a length") from None
    digits = {char for line in lines[:MAP_LINES] for char in line if char in string.digits}
    return PlanningReference(MapCanvas.from_text(text), tour, best, len(digits))


def parse_path(text: str) -> list[tuple[float, float]]:
    """The points of a ``.path`` file; ``ValueError`` naming the line for an unreadable one."""
    points = []
    for number, line in enumerate(map_lines(text), start=1):
        fields = line.split()
        if not fields:
            continue
        try:
            x, y = float(fields[0]), float(fields[1])
        except (ValueError, IndexError):
            raise ValueError(f"line {number}: expected 'x y', got {line.strip()!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"line {number}: coordinates must be finite, got {line.strip()!r}")
        points.append((x, y))
    return points


def _gap(canvas: MapCanvas, a: tuple[float, float], b: tuple[float, float]) -> str:
    """The reference character half-way between two points (the separator of a cell step)."""
    mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
    return canvas.get(canvas.centre[0] + int(mx), canvas.centre[1] + int(my))


def _is_cell_step(a: tuple[float, float], b: tuple[float, float]) -> bool:
    dx, dy = abs(b[0] - a[0]), abs(b[1] - a[1])
    return (dx, dy) in ((CELL_SIZE, 0), (0, CELL_SIZE))  # neighbouring cell centres


def _visited(canvas: MapCanvas, points: list[tuple[float, float]]) -> list[int]:
    found = set()
    for x, y in points:
        char = canvas.get(canvas.centre[0] + int(x), canvas.centre[1] + int(y))
        if char in string.digits:
            found.add(int(char))
    return sorted(found)


def score_path(planning_text: str, path_text: str, reference_name: str = "planning.out") -> PathScore:
    """Score ``path_text`` (a ``.path``) against ``planning_text`` (``planning.out``).

    A malformed *planning.out* raises :class:`FormatError` (naming ``reference_name``); every
    fault of the path is reported in :attr:`PathScore.error` with score 0.
    """
    reference = parse_planning(planning_text, reference_name)
    try:
        points = parse_path(path_text)
    except ValueError as err:
        return PathScore(0.0, error=str(err), malformed=True)
    if not points:
        return PathScore(0.0, error="the path is empty")
    if points[0] != (0, 0) or points[-1] != (0, 0):
        return PathScore(0.0, error=f"the path must start and end at 0 0 (it runs {points[0]} to {points[-1]})")
    canvas = reference.canvas
    for number, (a, b) in enumerate(zip(points, points[1:]), start=2):
        if not _is_cell_step(a, b) or _gap(canvas, a, b) != OPEN:
            where = f"point {number} ({b[0]:g} {b[1]:g}) is not a neighbour of ({a[0]:g} {a[1]:g})"
            return PathScore(0.0, error=f"{PATH_ERROR}: {where} through an open gap")
    length = float(CELL_SIZE * (len(points) - 1))
    if length == 0:
        return PathScore(0.0, error="the path has no step", visited=_visited(canvas, points))
    visited = _visited(canvas, points)
    ratio = reference.best_length / length
    n = reference.targets
    if n == 0:
        return PathScore(min(ratio, PATH_MAX_SCORE), visited=visited, length=length)
    score = min(ratio - (n - len(visited)) / n, len(visited) / n)
    return PathScore(score, visited=visited, length=length)
