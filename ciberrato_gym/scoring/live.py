"""The live score of every ``--scoring`` mode 0–7, for the env and the server alike.

:func:`make_scorer` builds a mode's scorer from its row of :data:`.modes.MODES`, the one table of
the modes (scorer, reference file, map kind, loop rule, default script); this module keeps the
names the server and the replays import.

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
"""

from __future__ import annotations

from .modes import MODES, SCORING_MODES, make_scorer, scoring_mode

__all__ = ["MODES", "SCORING_MODES", "make_scorer", "scoring_mode"]
