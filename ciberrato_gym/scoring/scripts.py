"""The versions of the official scoring scripts, and which one scores a given reference file (spec §8.3, §8.5.8).

``mapping_score.awk`` kept its logic from 2021-12 on; only the map size changed for the line years.
``planning_score.awk`` changed more. The versions, named by when they were used (iris-ua commits):

* ``head`` (0e69ad1, 2024-09-19 on: 2024/25 and today): 55 × 27; the midpoint must be ``X``; robDist is
  the sum of step lengths, 0 scores 0; the score is capped at the visited fraction.
* ``2122`` (e3a1f79, 2021/22): 55 × 27; midpoint ``X``; robDist = 2·steps floored at bestDist; no cap;
  no early-exit guard (the END block runs after an error).
* ``2223`` (cf2ce28, 2022-09-29 → 2023-09-22): 49 × 21; the midpoint must not be a space; robDist =
  2·steps floored at bestDist; no cap.
* ``2309`` (64de037, 2023-09-22 → 2023-11-10): 49 × 21; not a space; sum of step lengths with no floor,
  no zero guard (a one-point path divides by zero) and no cap.
* ``2311`` (e533b73, 2023-11-10 → 2024-09-19): 49 × 21; not a space; otherwise as ``head``.

Without a name, :func:`choose_script` picks ``2311`` for a reference whose map lines are 49 characters wide
(a line-year ``mapping.out`` / ``planning.out``) and ``head`` otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..constants import LINE_MAP_COLUMNS, LINE_MAP_LINES, MAP_COLUMNS, MAP_LINES
from .awk import records

MIDPOINT_OPEN = "X"  # the cell years: the midpoint must be an open gap or cell
MIDPOINT_NOT_SPACE = "not space"  # the line years: anything but a space passes


@dataclass(frozen=True)
class ScoringScript:
    """One version of the scripts: map size and the path rules that changed over the years."""

    name: str
    commit: str
    used: str
    columns: int
    lines: int
    midpoint: str = MIDPOINT_OPEN
    steps_distance: bool = False  # robDist = 2·(steps) floored at bestDist, instead of Σ step lengths
    zero_distance_scores_zero: bool = True  # robDist = 0 → score 0 (else: a division by zero)
    capped: bool = True  # the score is lowered to the visited fraction
    early_exit_guard: bool = True  # after an error the END block exits at once

    @property
    def start_row(self) -> float:
        """The map row of the start, ``(nlines + 1) / 2`` (14 or 11), row 1 being the bottom line."""
        return (self.lines + 1) / 2

    @property
    def start_column(self) -> float:
        """The map column of the start, ``(linelength + 1) / 2`` (28 or 25)."""
        return (self.columns + 1) / 2


_LINE: dict[str, Any] = {"columns": LINE_MAP_COLUMNS, "lines": LINE_MAP_LINES, "midpoint": MIDPOINT_NOT_SPACE}
SCRIPTS: dict[str, ScoringScript] = {
    "head": ScoringScript("head", "0e69ad1", "2024/25 and the current scripts", MAP_COLUMNS, MAP_LINES),
    "2122": ScoringScript(
        "2122", "e3a1f79", "2021/22", MAP_COLUMNS, MAP_LINES,
        steps_distance=True, zero_distance_scores_zero=False, capped=False, early_exit_guard=False,
    ),
    "2223": ScoringScript(
        "2223", "cf2ce28", "2022/23 (line maps)", **_LINE, steps_distance=True, zero_distance_scores_zero=False,
        capped=False,
    ),
    "2309": ScoringScript(
        "2309", "64de037", "2023-09 to 2023-11 (line maps)", **_LINE, zero_distance_scores_zero=False, capped=False
    ),
    "2311": ScoringScript("2311", "e533b73", "2023-11 to 2024-09 (line maps)", **_LINE),
}  # fmt: skip
DEFAULT_CELL_SCRIPT = "head"
DEFAULT_LINE_SCRIPT = "2311"


def is_line_reference(reference_text: str) -> bool:
    """A line-year reference: some record is 49 characters wide and none 55."""
    widths = {len(record) for record in records(reference_text)}
    return LINE_MAP_COLUMNS in widths and MAP_COLUMNS not in widths


def choose_script(reference_text: str, name: str | None = None) -> ScoringScript:
    """The script called ``name``, or the default for the reference's shape; ``ValueError`` for an unknown name."""
    if name is None:
        name = DEFAULT_LINE_SCRIPT if is_line_reference(reference_text) else DEFAULT_CELL_SCRIPT
    try:
        return SCRIPTS[name]
    except KeyError:
        raise ValueError(f"unknown scoring script {name!r} (choose from {', '.join(SCRIPTS)})") from None
