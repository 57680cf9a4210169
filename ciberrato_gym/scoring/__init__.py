"""Official scoring (spec §8): reference maps, map/path/control scorers and the agent file formats.

* :mod:`.reference` — what the simulator writes at Time 0: ``mapping.out`` / ``planning.out``
  (:func:`reference_file` for every mode that writes one; :mod:`.linemap` the line years' 49×21 files);
* :mod:`.mapfile` — the 27×55 map canvas and the ``.path`` format agents write;
* :mod:`.mapscore` / :mod:`.pathscore` — exactly what ``mapping_score.awk`` / ``planning_score.awk`` print,
  in every version (:mod:`.scripts`), on gawk's value rules (:mod:`.awk`);
* :mod:`.control` — the C1 loop and its live score (a :class:`~ciberrato_gym.physics.simulator.Scorer`);
* :mod:`.competitive` / :mod:`.line_control` — the live scores of modes 0, 2, 3 and 4–7;
* :mod:`.modes` — the one table of the ``--scoring`` modes 0–7 (scorer, reference file, map kind,
  loop rule, default script); :mod:`.live` — ``make_scorer(mode, …)``, which builds a row's scorer;
* :mod:`.cli` — ``ciberrato-gym reference`` and ``ciberrato-gym score``.
"""

from __future__ import annotations

from .control import ControlScorer, c1_loop
from .live import make_scorer
from .mapfile import MapCanvas, format_path
from .mapscore import MapScore, score_map
from .pathscore import PathScore, score_path
from .reference import best_tour, mapping_out, planning_out, reference_file, reference_map, shortest_closed_tour
from .scripts import SCRIPTS, choose_script

__all__ = [
    "SCRIPTS", "ControlScorer", "MapCanvas", "MapScore", "PathScore", "best_tour", "c1_loop", "choose_script",
    "format_path", "make_scorer", "mapping_out", "planning_out", "reference_file", "reference_map", "score_map",
    "score_path", "shortest_closed_tour",
]  # fmt: skip
