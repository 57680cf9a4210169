"""Choosing the shipped parameter set on validation runs: one rule for every tuner.

A validation row is one candidate's validation episodes summarised (:func:`validation_row`). The
chosen set is perfect on every validation episode (none is: the lowest median cost, cycles plus
the racing penalty), and among those:

* ``median`` (the default, docs/tuning.md round 2): the lowest validation median;
* ``worst`` (minimax over maze families, issue 21): the lowest *worst* group ratio — per group
  (a maze family), the candidate's median over the baseline's (the first row: the hand set or the
  space's defaults), and of those the largest — so the set is chosen for the family it serves
  worst, not for the mean. Ties go to the lower overall median.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from typing import Any

from ciberrato_gym.scoring.grading import perfect

from .evaluator import episode_cost

RULES = ("median", "worst")


def _perfect(record: dict[str, Any]) -> bool:
    """A graded run says it (``perfect``); a classical agent's result is graded here (the same rule)."""
    return bool(record["perfect"]) if "perfect" in record else perfect(record)


def validation_row(
    label: str,
    params: dict[str, Any],
    records: list[dict[str, Any]],
    group_of: Callable[[dict[str, Any]], str] | None = None,
) -> dict[str, Any]:
    """A candidate's validation summary; with ``group_of`` (record -> group name) its median per group."""
    row = {"label": label, "params": params, "episodes": len(records),
           "perfect": sum(_perfect(r) for r in records),
           "median_cycles": statistics.median(r["cycles"] for r in records),
           "median_cost": statistics.median(episode_cost(r) for r in records)}  # fmt: skip
    if group_of is not None:
        groups: dict[str, list[float]] = {}
        for r in records:
            groups.setdefault(group_of(r), []).append(r["cycles"])
        row["group_medians"] = {g: statistics.median(c) for g, c in groups.items()}
    return row


def worst_ratio(row: dict[str, Any], baseline: dict[str, Any]) -> float:
    """The largest per-group median ratio of ``row`` to ``baseline`` (> 1: slower than it on some group)."""
    base = baseline["group_medians"]
    return max(row["group_medians"][g] / base[g] for g in base)


def choose(rows: list[dict[str, Any]], rule: str = "median") -> dict[str, Any]:
    """The chosen row by ``rule`` (see the module docstring); ``rows[0]`` is the baseline of ``worst``."""
    if rule not in RULES:
        raise ValueError(f"unknown selection rule {rule!r}; expected one of {', '.join(RULES)}")
    clean = [r for r in rows if r["perfect"] == r["episodes"]]
    if not clean:
        return min(rows, key=lambda r: r["median_cost"])
    if rule == "worst":
        return min(clean, key=lambda r: (worst_ratio(r, rows[0]), r["median_cycles"]))
    return min(clean, key=lambda r: r["median_cycles"])
