"""Score an agent's ``.map`` against ``mapping.out`` / ``planning.out``, as ``mapping_score.awk`` does (§8.2).

Rules: every non-space character of the agent map scores +10 where it equals the reference
character at the same place and −5 where it does not; spaces score 0. This is evaluated for
every shift (di, dj) ∈ [−2, 2]² of rows and columns; the result is the best shifted score times
0.85^(|di|+|dj|). The maximum is 10 × the reference's non-space characters.

Choices where the spec leaves room (see docs/scoring.md):

* the agent character at (row r, column c) is compared with the reference at (r+di, c+dj);
  agent characters shifted outside rows 0–26 or outside columns 0–53 are not compared (the
  official bounds check, which is why the 55th column never counts, §13 item 12);
* the best shift is the one with the highest *weighted* score; ties go to the smaller
  |di|+|dj|, then to the first in (di, dj) order from (−2, −2);
* agent lines beyond the 27th and characters beyond the 55th are ignored, missing ones are
  spaces; both give a warning, as the script does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..constants import MAP_COLUMNS, MAP_LINES
from .mapfile import EMPTY, map_lines

MAP_MATCH_POINTS = 10
MAP_MISMATCH_POINTS = -5
MAP_MAX_SHIFT = 2
MAP_SHIFT_FACTOR = 0.85


@dataclass
class MapScore:
    """The official map score, its maximum, the shift (di, dj) it was found at, and warnings."""

    score: float
    max: int
    shift: tuple[int, int] = (0, 0)
    warnings: list[str] = field(default_factory=list)


def _shape_warnings(lines: list[str], what: str) -> list[str]:
    warnings = []
    if len(lines) != MAP_LINES:
        warnings.append(f"{what} has {len(lines)} lines, expected {MAP_LINES}")
    for number, line in enumerate(lines[:MAP_LINES], start=1):
        if len(line) != MAP_COLUMNS:
            warnings.append(f"{what} line {number} has {len(line)} characters, expected {MAP_COLUMNS}")
    return warnings


def _marks(lines: list[str]) -> list[tuple[int, int, str]]:
    """(row, column, char) of every non-space character of the map area."""
    return [
        (r, c, char)
        for r, line in enumerate(lines[:MAP_LINES])
        for c, char in enumerate(line[:MAP_COLUMNS])
        if char != EMPTY
    ]


def _shifted_score(agent: list[tuple[int, int, str]], reference: list[str], di: int, dj: int) -> int:
    total = 0
    for r, c, char in agent:
        rr, cc = r + di, c + dj
        if not (0 <= rr < MAP_LINES and 0 <= cc < MAP_COLUMNS - 1):  # the script's bounds check
            continue
        line = reference[rr] if rr < len(reference) else ""
        expected = line[cc] if cc < len(line) else EMPTY
        total += MAP_MATCH_POINTS if char == expected else MAP_MISMATCH_POINTS
    return total


def _shifts() -> list[tuple[int, int]]:
    """Every shift, the unshifted first, then by growing |di|+|dj| (the tie-break order)."""
    span = range(-MAP_MAX_SHIFT, MAP_MAX_SHIFT + 1)
    return sorted(((di, dj) for di in span for dj in span), key=lambda s: abs(s[0]) + abs(s[1]))


def score_map(reference_text: str, agent_text: str) -> MapScore:
    """Score ``agent_text`` (a ``.map``) against ``reference_text`` (``mapping.out`` or ``planning.out``)."""
    reference = map_lines(reference_text)
    agent = map_lines(agent_text)
    warnings = _shape_warnings(agent, "agent map")
    if len(reference) < MAP_LINES:  # planning.out's extra lines are fine, missing ones are not
        warnings.append(f"reference map has {len(reference)} lines, expected {MAP_LINES}")
    maximum = MAP_MATCH_POINTS * len(_marks(reference))
    marks = _marks(agent)
    best, best_shift = None, (0, 0)
    for di, dj in _shifts():
        weighted = _shifted_score(marks, reference, di, dj) * MAP_SHIFT_FACTOR ** (abs(di) + abs(dj))
        if best is None or weighted > best:
            best, best_shift = weighted, (di, dj)
    return MapScore(float(best or 0.0), maximum, best_shift, warnings)
