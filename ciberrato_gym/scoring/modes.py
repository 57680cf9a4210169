"""The one table of the ``--scoring`` modes 0–7 (spec §8, §8.5.1): one row per mode.

A row names everything a mode decides, so that no reader infers it from a path or a name:

* ``scorer`` — the factory of its live score and robot states (:func:`.live.make_scorer` calls it);
* ``reference`` / ``writer`` — the file the simulator writes at Time 0 (``mapping.out``,
  ``planning.out`` or none, §7.4) and the function that writes it;
* ``maps`` — the map kind its files and the agent's are graded on: ``cells`` (27 × 55, §8.2) or
  ``lines`` (49 × 21, §8.5.6);
* ``loop`` — its loop rule (``cells`` §8.1, ``lines-2022`` §8.5.3, ``lines-2023`` §8.5.4, or none)
  and ``loop_order``, the default turn order of the cell loop (a setting: ``ServerConfig.loop_order``,
  :attr:`ciberrato_gym.resources.Challenge.loop_order`, the C1 task's ``loop_order=``);
* ``script`` — the scoring-script version that grades its files when nobody names one (§8.5.8).

The server (``make_scorer``, ``reference_file``), the tasks and ``ciberrato-gym reference`` read this
table, and only it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

from ..formats.grid import Grid
from ..formats.lab import Lab
from ..formats.params import SimParams
from ..physics.simulator import Scorer
from ..physics.world import World
from .competitive import CompetitiveScorer, competitive_initial_penalty
from .control import ControlScorer
from .line_control import LineAwayScorer, LineControl2022Scorer, LineControl2023Scorer
from .linemap import line_mapping_out, line_planning_out
from .reference import mapping_out, planning_out
from .scripts import DEFAULT_CELL_SCRIPT, DEFAULT_LINE_SCRIPT

Start = tuple[float, float]
MAPPING, PLANNING = "mapping.out", "planning.out"
CELLS, LINES = "cells", "lines"


class ScorerFactory(Protocol):
    """Builds a mode's live scorer. ``world``: the simulator's geometry, shared if given;
    ``loop_order``: the cell loop's turn order (mode 1; the others ignore it)."""

    def __call__(self, lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer: ...


class LapCounter(Protocol):
    """What the loop scorers (modes 1, 4, 7) tell about a robot's progress round their loop."""

    def loop_for(self, start: Start) -> list[tuple[int, int]]: ...

    def laps(self, robot_id: int) -> int: ...


@dataclass(frozen=True)
class ScoringMode:
    """One row of :data:`MODES`."""

    mode: int
    live: str  # what the live score counts, in a few words
    scorer: ScorerFactory
    reference: str | None
    writer: Callable[[Lab, Start], str] | None
    maps: str
    loop: str | None
    loop_order: str | None
    script: str


def _competitive(lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer:
    return CompetitiveScorer(lab, params, competitive_initial_penalty(lab), returning=True, world=world)


def _competitive_from_zero(lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer:
    return CompetitiveScorer(lab, params, 0, returning=False, world=world)


def _control(lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer:
    return ControlScorer(lab, params.collision_wall_penalty, loop_order)


def _line_2022(lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer:
    return LineControl2022Scorer(lab, params, world)


def _line_2023(lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer:
    return LineControl2023Scorer(lab, params, world)


def _line_away(lab: Lab, params: SimParams, world: World | None, loop_order: str) -> Scorer:
    return LineAwayScorer(lab, params, world)


_CELL, _LINE = DEFAULT_CELL_SCRIPT, DEFAULT_LINE_SCRIPT
# mode, live score, scorer, reference file and its writer, map kind, loop rule, loop order, script
_ROWS = (
    (0, "competitive, from 100 + 100·nTargets (§8.6)", _competitive, None, None, CELLS, None, None, _CELL),
    (1, "control: cells along the loop (§8.1)", _control, None, None, CELLS, "cells", "2425", _CELL),
    (2, "competitive, from 0 (§8.2)", _competitive_from_zero, MAPPING, mapping_out, CELLS, None, None, _CELL),
    (3, "competitive, from 0 (§8.3)", _competitive_from_zero, PLANNING, planning_out, CELLS, None, None, _CELL),
    (4, "line control 2022 (§8.5.3)", _line_2022, None, None, LINES, "lines-2022", None, _LINE),
    (5, "+10 per cycle off the lines (§8.5.7)", _line_away, MAPPING, line_mapping_out, LINES, None, None, _LINE),
    (6, "+10 per cycle off the lines (§8.5.7)", _line_away, PLANNING, line_planning_out, LINES, None, None, _LINE),
    (7, "line control 2023, 45° lines (§8.5.4)", _line_2023, None, None, LINES, "lines-2023", None, _LINE),
)  # fmt: skip
MODES: dict[int, ScoringMode] = {row[0]: ScoringMode(*row) for row in _ROWS}  # type: ignore[arg-type]
SCORING_MODES = tuple(MODES)


def scoring_mode(mode: int) -> ScoringMode:
    """The row of ``--scoring mode``; ``ValueError`` naming the known modes otherwise."""
    try:
        return MODES[mode]
    except KeyError:
        raise ValueError(f"--scoring {mode}: unknown scoring mode; expected one of 0-7") from None


def make_scorer(
    mode: int,
    lab: Lab,
    params: SimParams,
    *,
    grid: Grid | None = None,
    order: str | None = None,
    world: World | None = None,
) -> Scorer:
    """The live scorer of ``--scoring mode``, from its row's factory.

    ``grid``: if given, the loop of modes 1, 4 and 7 is walked now from every grid position, so
    that a lab without a loop fails here with ``ValueError("Lab has no Loop! …")`` instead of
    at the Start step (where the official simulator hangs, §8.5.2). ``order``: the mode-1 turn
    order (``"2425"`` or ``"2122"``); ``None`` is the row's default, whatever the lab's path says.
    """
    row = scoring_mode(mode)
    scorer = row.scorer(lab, params, world, order or MODES[1].loop_order or "")
    if grid is not None and row.loop is not None:
        for pos in grid.positions:
            scorer.loop_for((pos.x, pos.y))  # type: ignore[attr-defined]
    return scorer


def reference_file(mode: int, lab: Lab, start: Start | Grid) -> tuple[str, str] | None:
    """(file name, text) of the reference file ``--scoring mode`` writes at Time 0, or ``None`` if it writes none.

    ``start`` is the robot's start (x, y), or a grid (its slot 1). Modes 2 and 3 are the maze years'
    27 × 55 files, 5 and 6 the line years' 49 × 21 ones (§8.5.6). A beacon off the line network in mode 6
    raises :class:`ValueError` naming it, where the simulator aborts.
    """
    row = scoring_mode(mode)
    if row.writer is None or row.reference is None:
        return None
    if isinstance(start, Grid):
        start = (start.positions[0].x, start.positions[0].y)
    return row.reference, row.writer(lab, start)


def writing_modes() -> tuple[int, ...]:
    """The modes that write a reference file (2, 3, 5, 6)."""
    return tuple(m for m, row in MODES.items() if row.writer is not None)


@lru_cache(maxsize=32)  # a pure function: the N sub-envs of a vector env in one lab share it (~30 ms each)
def reference_text(maps: str, name: str, lab: Lab, start: Start) -> str:
    """The text of reference file ``name`` (``mapping.out``/``planning.out``) in map kind ``maps``:
    what the mode of that kind that writes it writes (the tasks grade any mode's run against it)."""
    row = next(r for r in MODES.values() if r.maps == maps and r.reference == name)
    written = reference_file(row.mode, lab, start)
    assert written is not None
    return written[1]
