"""One factory for the live score and robot state machine of every ``--scoring`` mode 0–7
(spec §8's table), for the env and the server alike: each rule lives once, in the core.

==== ============================================ ==============================================
mode live score                                   robot states
==== ============================================ ==============================================
0    competitive, from 100 + 100·nTargets (§8.6)  Running, Returning, Finished (§2.4, §8.6)
1    control: cells along the loop (§8.1)         Running → Finished on EndLed
2, 3 competitive, from 0 (§8)                     Running → Finished on EndLed
4    line control 2022 (§8.5.3)                   Running → Finished on EndLed (§8.5.2)
5, 6 +10 per cycle away from the lines (§8.5.7)   Running → Finished on EndLed
7    line control 2023, 45° lines (§8.5.4)        Running → Finished on EndLed
==== ============================================ ==============================================

The reference files of modes 2, 3, 5 and 6 (``mapping.out``, ``planning.out``) are written by
:mod:`.reference`, not here.
"""

from __future__ import annotations

from ..formats.grid import Grid
from ..formats.lab import Lab
from ..formats.params import SimParams
from ..physics.simulator import Scorer
from ..physics.world import World
from .competitive import CompetitiveScorer, competitive_initial_penalty
from .control import ControlScorer
from .line_control import LineAwayScorer, LineControl2022Scorer, LineControl2023Scorer

SCORING_MODES = tuple(range(8))


def loop_order(params: SimParams) -> str:
    """The C1 loop turn order of the lab's year (§8.1): 2122 if the lab path says so, else 2425."""
    return "2122" if params.lab and "2122" in params.lab else "2425"


def make_scorer(
    mode: int,
    lab: Lab,
    params: SimParams,
    *,
    grid: Grid | None = None,
    order: str | None = None,
    world: World | None = None,
) -> Scorer:
    """The core scorer of ``--scoring mode``.

    ``grid``: if given, the loop of modes 1, 4 and 7 is walked now from every grid position, so
    that a lab without a loop fails here with ``ValueError("Lab has no Loop! …")`` instead of
    at the Start step (where the official simulator hangs, §8.5.2). ``order``: the mode-1 turn
    order (``"2425"`` or ``"2122"``; default from the lab path, :func:`loop_order`).
    """
    if mode not in SCORING_MODES:
        raise ValueError(f"--scoring {mode}: unknown scoring mode; expected one of 0-7")
    scorer: Scorer
    if mode == 0:
        scorer = CompetitiveScorer(lab, params, competitive_initial_penalty(lab), returning=True, world=world)
    elif mode in (2, 3):
        scorer = CompetitiveScorer(lab, params, 0, returning=False, world=world)
    elif mode == 1:
        scorer = ControlScorer(lab, params.collision_wall_penalty, order or loop_order(params))
    elif mode == 4:
        scorer = LineControl2022Scorer(lab, params, world)
    elif mode == 7:
        scorer = LineControl2023Scorer(lab, params, world)
    else:
        scorer = LineAwayScorer(lab, params)
    if grid is not None and mode in (1, 4, 7):
        for pos in grid.positions:
            scorer.loop_for((pos.x, pos.y))  # type: ignore[attr-defined, union-attr]
    return scorer
