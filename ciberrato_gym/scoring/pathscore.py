"""Score an agent's ``.path`` exactly as ``planning_score.awk`` does, in each of its versions (spec §8.3, §8.5.8).

With N the script's line count (27, or 21 in the line years), L its line length, and (R, C) =
((N + 1)/2, (L + 1)/2) the start's map position (row 1 = the bottom line):

* *planning.out.* Lines 1 … N are the map (line ℓ is row N + 1 − ℓ, character j column j). The fields of
  line N + 1 are the target ids, "not visited". Every other line sets bestDist to its first field, so the
  last one wins (normally the length line).
* *Records.* Every path line is a record, blank and comment lines included; x, y are its first two fields
  as written, printed first as ``x <x> y <y>``. In arithmetic a field counts as its leading number.
* *First record.* Unless x and y both equal 0 under awk's comparison rules (a field that is not entirely
  a number is compared with "0" as a string), ``Path does not start at 0 0``, score 0, exit status 1.
* *Each later record*, from p to c, m = (c − p)/2: the map character at (R + p_y + m_y, C + p_x + m_x), the
  **midpoint**, must be ``X`` (cell years) or must not be a space (line years; an off-map or non-integer
  position reads as empty and passes). Else ``prevY … movX …``, ``Error in path``, score 0, exit status 1.
  A digit at c marks that target visited; robDist grows by |c − p| (the versions that sum lengths).
* *End.* ``Path does not finish at 0 0`` unless the last record is 0 0; ``Target t not visited`` per id;
  then the score of the version (:mod:`.scripts`): bestDist/robDist − nonVisited/nTargets, possibly
  floored, guarded and capped. A division by zero is gawk's fatal error: no score line, exit status 2.

:func:`score_path` returns the number, the printed lines and the exit status, plus the project's own
diagnostic (:attr:`PathScore.error`: which step failed and why), which is never part of the printed lines.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .awk import AwkFatalError, differs_from_zero, divide, fields, less_than, records, to_number, to_string
from .awk import field as nth_field
from .scripts import MIDPOINT_OPEN, ScoringScript, choose_script

PATH_MAX_SCORE = 1.0
PATH_ERROR = "Error in path"
STEP_UNITS = 2  # units between neighbouring nodes: the scripts halve each step to find its midpoint
_INTEGER_KEY = re.compile(r"0|-?[1-9][0-9]*")


@dataclass
class PathScore:
    """The official path score, what the script printed and its exit status, and a diagnostic.

    ``score`` is the number of the last ``Planning score:`` line (0 when gawk stopped without one);
    ``error`` says why the script failed (``None`` when it scored the path normally).
    """

    score: float
    max: float = PATH_MAX_SCORE
    error: str | None = None
    visited: list[str] = field(default_factory=list)
    length: float = 0.0  # robDist as the script computes it
    lines: list[str] = field(default_factory=list)
    exit_status: int = 0
    script: str = "head"


@dataclass
class _Reference:
    rows: dict[str, dict[str, str]]
    visited: dict[str, int]
    best: str | None  # bestDist as read (a field); None if never set


def _read_reference(reference: list[str], script: ScoringScript) -> _Reference:
    rows: dict[str, dict[str, str]] = {}
    visited: dict[str, int] = {}
    best = None
    for number, record in enumerate(reference, start=1):
        if number <= script.lines:
            rows[to_string(script.lines + 1 - number)] = {str(j): char for j, char in enumerate(record, start=1)}
        if number == script.lines + 1:
            for target in fields(record):
                visited[target] = 0
        else:
            best = nth_field(record, 1)
    return _Reference(rows, visited, best)


def _awk_order(keys: list[str]) -> list[str]:
    """``for (t in visited)``: integer ids ascending (gawk's order in practice), then the others."""
    integers = sorted((k for k in keys if _INTEGER_KEY.fullmatch(k)), key=int)
    return integers + [k for k in keys if not _INTEGER_KEY.fullmatch(k)]


class _Run:
    """One run of the script over the path records: its state and what it prints."""

    def __init__(self, script: ScoringScript, reference: _Reference) -> None:
        self.script, self.ref = script, reference
        self.visited = dict(reference.visited)
        self.lines: list[str] = []
        self.x: str | None = None  # the last record's fields (None: no record read)
        self.y: str | None = None
        self.prev = ("", "")
        self.pathind = 1
        self.rob_dist = 0.0
        self.exit_status = 0
        self.error: str | None = None

    def char_at(self, row: float, column: float) -> str:
        """``mapref[row][column]``: subscripts are the numbers as strings; a missing element is empty."""
        return self.ref.rows.get(to_string(row), {}).get(to_string(column), "")

    def fail(self, message: str, diagnostic: str) -> None:
        self.lines += [message, "Planning score: 0"]
        self.exit_status, self.error = 1, diagnostic

    def passes(self, char: str) -> bool:
        return char == "X" if self.script.midpoint == MIDPOINT_OPEN else char != " "

    def record(self, text: str) -> bool:
        """Process one path record; False when the script exits."""
        x, y = nth_field(text, 1), nth_field(text, 2)
        self.x, self.y = x, y
        self.lines.append(f"x {x} y {y}")
        if self.pathind == 1:
            if differs_from_zero(x) or differs_from_zero(y):
                self.fail("Path does not start at 0 0", f"line 1 ({text.strip()!r}) is not the point 0 0")
                return False
            self.visited["0"] = 1
        elif not self.step(x, y):
            return False
        self.prev = (x, y)
        self.pathind += 1
        return True

    def step(self, x: str, y: str) -> bool:
        px, py = self.prev
        mx, my = (to_number(x) - to_number(px)) / STEP_UNITS, (to_number(y) - to_number(py)) / STEP_UNITS
        script = self.script
        mid = self.char_at(to_number(py) + my + script.start_row, to_number(px) + mx + script.start_column)
        if not self.passes(mid):
            self.lines.append(f"prevY {py} prevX {px} movY {to_string(my)} movX {to_string(mx)}")
            want = "an 'X'" if script.midpoint == MIDPOINT_OPEN else "not a space"
            where = f"({to_string(to_number(px) + mx)}, {to_string(to_number(py) + my)})"
            self.fail(PATH_ERROR, f"line {self.pathind}: the step from ({px} {py}) to ({x} {y}) has its midpoint "
                      f"{where} on {mid!r}, which must be {want}")  # fmt: skip
            return False
        here = self.char_at(to_number(y) + script.start_row, to_number(x) + script.start_column)
        if any(c.isdigit() and c.isascii() for c in here):
            self.visited[to_string(to_number(here))] = 1
        if not script.steps_distance:
            self.rob_dist += math.sqrt(4 * mx * mx + 4 * my * my)
        return True

    def finish(self) -> float:
        """The END block; returns the printed score (0 if none)."""
        if self.exit_status and self.script.early_exit_guard:
            return 0.0
        if differs_from_zero(self.x) or differs_from_zero(self.y):
            self.lines += ["Path does not finish at 0 0", "Planning score: 0"]
            self.exit_status, self.error = 1, self.error or f"the last point ({self.x} {self.y}) is not 0 0"
            return 0.0
        order = _awk_order(list(self.visited))
        missing = [t for t in order if self.visited[t] != 1]
        self.lines += [f"Target {t} not visited" for t in missing]
        score = self.formula(len(missing), len(order))
        self.lines.append(f"Planning score: {to_string(score)}")
        return score

    def formula(self, non_visited: int, n_targets: int) -> float:
        best, script = to_number(self.ref.best or ""), self.script
        if script.steps_distance:
            self.rob_dist = (self.pathind - 2) * STEP_UNITS
            if (self.ref.best is None and self.rob_dist < 0) or (
                self.ref.best is not None and less_than(self.rob_dist, self.ref.best)
            ):
                self.rob_dist = best  # floored at bestDist
        if script.zero_distance_scores_zero and self.rob_dist == 0:
            return 0.0
        score = divide(best, self.rob_dist) - divide(non_visited, n_targets)
        if script.capped:
            cap = divide(n_targets - non_visited, n_targets)  # the visited fraction
            if score > cap:
                score = cap
        return score

    def visited_ids(self) -> list[str]:
        return [t for t in _awk_order(list(self.visited)) if self.visited[t] == 1]


def score_path(planning_text: str, path_text: str, reference_name: str = "planning.out",
               script: str | None = None) -> PathScore:  # fmt: skip
    """Score ``path_text`` (a ``.path``) against ``planning_text`` (a planning.out), as the script does.

    ``script`` names the version (:data:`~.scripts.SCRIPTS`); by default the reference's width decides
    (``2311`` for a 49-wide line map, else ``head``). ``reference_name`` is kept for the callers' messages.
    """
    del reference_name  # any file is a valid reference for awk
    chosen = choose_script(planning_text, script)
    reference, path = records(planning_text), records(path_text)
    if not reference:  # FNR == NR stays true through the second file: the path is read as the reference
        reference, path = path, []
    run = _Run(chosen, _read_reference(reference, chosen))
    for text in path:
        if not run.record(text):
            break
    try:
        score = run.finish()
    except AwkFatalError as fatal:
        run.exit_status, run.error, score = 2, str(fatal), 0.0
    return PathScore(score, PATH_MAX_SCORE, run.error, run.visited_ids(), run.rob_dist, run.lines,
                     run.exit_status, chosen.name)  # fmt: skip
