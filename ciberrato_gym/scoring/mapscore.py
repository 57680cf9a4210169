"""Score an agent's ``.map`` exactly as ``mapping_score.awk`` does (spec §8.2; line years §8.5.8).

For any input, with L the script's line length (55, or 49 in the line years) and N its line count
(27, or 21):

* REF is read whole; its line r takes part only if it has exactly L characters (a planning.out's tour
  lines, a CRLF line and a missing line never do). An empty REF makes awk read AGENT as REF too.
* AGENT line a (n characters) meets REF line a + di for each shift (di, dj) ∈ {−2 … 2}²; REF character
  i = 1 … L meets AGENT position k = i + dj if 0 ≤ k ≤ n. Position 0 is an empty string (awk creates the
  missing element 0 when it reads it, which also lets k reach n); an empty AGENT line meets nothing.
* A position that takes part scores 0 if it is a space, +10 if it equals REF character i, −5 otherwise.
* Printed: ``length of line a is not correct!`` for each AGENT line with n ≠ L, then ``number of lines is
  not correct!`` unless AGENT has N lines, then ``mapping score:`` and the first strictly greatest of the
  25 totals (di outer, dj inner) × 0.85^(|di|+|dj|), in awk's number format. Exit status 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .awk import power, records, to_string
from .scripts import ScoringScript, choose_script

MAP_MATCH_POINTS = 10
MAP_MISMATCH_POINTS = -5
MAP_MAX_SHIFT = 2
MAP_SHIFT_FACTOR = 0.85
MAP_SCORE_FLOOR = -200000  # the script's initial best total
SHIFTS = range(-MAP_MAX_SHIFT, MAP_MAX_SHIFT + 1)


@dataclass
class MapScore:
    """The official map score, the maximum, the winning shift (di, dj), and what the script printed."""

    score: float
    max: int
    shift: tuple[int, int] = (0, 0)
    warnings: list[str] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)  # every line the script prints, the score last
    script: str = "head"
    exit_status: int = 0


def _pair_points(reference: str, agent: str) -> int:
    """Points of AGENT characters against the REF characters they meet (spaces score 0)."""
    total = 0
    for expected, char in zip(reference, agent):
        if char != " ":
            total += MAP_MATCH_POINTS if char == expected else MAP_MISMATCH_POINTS
    return total


def _pass_points(reference: str, agent: str, dj: int) -> int:
    """One AGENT line against one REF line at column shift dj (REF column i meets AGENT position i + dj)."""
    n = len(agent)
    if n == 0:  # split() of an empty line leaves no element, so not even position 0 is read
        return 0
    total = MAP_MISMATCH_POINTS if 1 <= -dj <= len(reference) else 0  # position 0: "" is no space, no match
    first = max(1, 1 - dj)  # REF columns whose AGENT position is 1 … n
    last = min(len(reference), n - dj)
    if first <= last:
        total += _pair_points(reference[first - 1 : last], agent[first - 1 + dj : last + dj])
    return total


def _totals(reference: list[str], agent: list[str], columns: int) -> dict[tuple[int, int], int]:
    totals = {(di, dj): 0 for di in SHIFTS for dj in SHIFTS}
    for a, line in enumerate(agent, start=1):
        for di in SHIFTS:
            r = a + di
            ref_line = reference[r - 1] if 1 <= r <= len(reference) else ""
            if len(ref_line) != columns:
                continue
            for dj in SHIFTS:
                totals[di, dj] += _pass_points(ref_line, line, dj)
    return totals


def _best(totals: dict[tuple[int, int], int]) -> tuple[int, tuple[int, int], int]:
    """(total, shift, |di|+|dj|) of the first strictly greatest total, scanning di then dj."""
    best, shift, distance = MAP_SCORE_FLOOR, (0, 0), 0  # distmax unset reads as 0
    for di in SHIFTS:
        for dj in SHIFTS:
            if totals[di, dj] > best:
                best, shift, distance = totals[di, dj], (di, dj), abs(di) + abs(dj)
    return best, shift, distance


def map_maximum(reference_text: str, script: ScoringScript) -> int:
    """10 × the non-space characters of REF's lines that take part: what an exact copy scores."""
    taking_part = [line for line in records(reference_text) if len(line) == script.columns]
    return MAP_MATCH_POINTS * sum(len(line) - line.count(" ") for line in taking_part)


def score_map(reference_text: str, agent_text: str, script: str | None = None) -> MapScore:
    """Score ``agent_text`` (a ``.map``) against ``reference_text`` (mapping.out or planning.out).

    ``script`` names the version (:data:`~.scripts.SCRIPTS`); by default the reference's width decides.
    """
    chosen = choose_script(reference_text, script)
    reference, agent = records(reference_text), records(agent_text)
    if not reference:  # FNR == NR stays true through the second file
        reference, agent = agent, []
    warnings = [f"length of line {a} is not correct!" for a, line in enumerate(agent, 1) if len(line) != chosen.columns]
    if len(agent) != chosen.lines:
        warnings.append("number of lines is not correct!")
    best, shift, distance = _best(_totals(reference, agent, chosen.columns))
    score = best * power(MAP_SHIFT_FACTOR, distance)
    lines = [*warnings, f"mapping score:{to_string(score)}"]
    return MapScore(score, map_maximum(reference_text, chosen), shift, warnings, lines, chosen.name)
