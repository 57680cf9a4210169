"""Official scoring (spec §8): reference maps, map/path/control scorers and the agent file formats.

* :mod:`.reference` — what the simulator writes at Time 0: ``mapping.out`` / ``planning.out``;
* :mod:`.mapfile` — the 27×55 map canvas and the ``.path`` format agents write;
* :mod:`.mapscore` / :mod:`.pathscore` — the ``mapping_score.awk`` / ``planning_score.awk`` rules;
* :mod:`.control` — the C1 loop and its live score (a :class:`~ciberrato_gym.physics.simulator.Scorer`);
* :mod:`.cli` — ``ciberrato-gym reference`` and ``ciberrato-gym score``.
"""

from __future__ import annotations

from .control import ControlScorer, c1_loop
from .mapfile import MapCanvas, format_path
from .mapscore import MapScore, score_map
from .pathscore import PathScore, score_path
from .reference import best_tour, mapping_out, planning_out, reference_map, shortest_closed_tour

__all__ = [
    "ControlScorer", "MapCanvas", "MapScore", "PathScore", "best_tour", "c1_loop", "format_path",
    "mapping_out", "planning_out", "reference_map", "score_map", "score_path", "shortest_closed_tour",
]  # fmt: skip
