"""The official grade of one episode, in one function: what the graders of C1–C4 give (spec §8.1–8.4).

The env's tasks (``info["official"]``), ``baselines.classical.run``, ``ciberrato-gym rollout``
and the tuning objective all read their scores from :func:`grade_episode`, so "finished at the
start" or "the map ratio" cannot mean two things in two places:

* **finished** — the robot sent Finish (EndLed) before SimTime ran out;
* **finished at the start** (C4, §8.4: "the agent must return to the start and send Finish") —
  finished, and the final position lies in the start's cell (the truncation rule of §1,
  :func:`~ciberrato_gym.scoring.cells.same_cell`);
* **map score** — ``mapping_score.awk`` against the reference map (``mapping.out`` in C2,
  ``planning.out`` in C4, §8.2/§8.4), with the maximum the reference scores against itself;
* **path score** — ``planning_score.awk`` against ``planning.out`` (§8.3), maximum 1;
* **collisions** and **cycles** — the graders penalise collisions from the counter (§8.4).

The line years (§8.5.8) grade the same way against the 49 × 21 line reference files, with the script
version of their year (:func:`year_script`: ``2223`` for 2022/23, ``2311`` for 2023/24); ``script``
names another (:data:`~.scripts.SCRIPTS`), and without one the reference's width decides.
A file that was not handed in scores 0 (``*_submitted`` says which were).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from .cells import same_cell
from .mapscore import score_map
from .pathscore import score_path
from .scripts import choose_script

Point = tuple[float, float]

# The scripts the line years graded with (§8.5.8): 2022/23 the cf2ce28 version, 2023/24 from
# 2023-11 on (the version its C2-C4 deliveries met) e533b73.
# The scripts each year's students were graded with (§8.3 "Older versions", §8.5.8); 2024/25 uses
# the current one (``None``: chosen from the reference file's shape).
YEAR_SCRIPTS = {"rmi-2122": "2122", "rmi-2223": "2223", "rmi-2324": "2311"}


def year_script(year: str) -> str | None:
    """The scoring-script version a year graded with; ``None`` (the reference decides) for 2024/25."""
    return YEAR_SCRIPTS.get(year)


@lru_cache(maxsize=64)
def map_maximum(reference: str, script: str | None = None) -> int:
    """The best map score against ``reference``: the reference scored against itself."""
    return score_map(reference, reference, script).max


def finished_at_start(finished: bool, position: Point, start: Point) -> bool:
    """C4's success rule (§8.4): Finish sent with the robot in its start cell."""
    return bool(finished) and same_cell(position, start)


def map_grade(reference: str, map_text: str | None, script: str | None = None) -> dict[str, Any]:
    """``map_score`` (0 without a map), ``map_max`` and ``map_submitted``."""
    return {
        "map_score": float(score_map(reference, map_text, script).score) if map_text is not None else 0.0,
        "map_max": float(map_maximum(reference, script)),
        "map_submitted": map_text is not None,
    }


def path_grade(planning: str, path_text: str | None, script: str | None = None) -> dict[str, Any]:
    """``path_score`` (0 without a path), ``path_max`` (1), ``path_error`` and ``path_submitted``."""
    result = score_path(planning, path_text, script=script) if path_text is not None else None
    return {
        "path_score": float(result.score) if result else 0.0,
        "path_max": 1.0,
        "path_error": result.error if result else None,
        "path_submitted": path_text is not None,
    }


def grade_episode(
    finished: bool,
    position: Point,
    start: Point,
    collisions: int,
    cycles: int,
    map_reference: str | None = None,
    path_reference: str | None = None,
    map_text: str | None = None,
    path_text: str | None = None,
    script: str | None = None,
) -> dict[str, Any]:
    """The official grade of an episode: always ``finished``, ``finished_at_start``,
    ``collisions`` and ``cycles``; the map keys when ``map_reference`` is given (C2, C4), the
    path keys when ``path_reference`` (the ``planning.out`` text) is given (C3, C4), and then
    ``script``, the name of the scoring-script version that graded them.

    The env passes the arguments by position at every episode's end (ten keywords cost ~2 µs
    more a call); elsewhere name them."""
    grade: dict[str, Any] = {
        "finished": bool(finished),
        "finished_at_start": finished_at_start(finished, position, start),
        "collisions": int(collisions),
        "cycles": int(cycles),
    }
    if map_reference is not None or path_reference is not None:
        grade.update(_file_grades(map_reference, path_reference, map_text, path_text, script))
    return grade


@lru_cache(maxsize=64)
def _file_grades(
    map_reference: str | None,
    path_reference: str | None,
    map_text: str | None,
    path_text: str | None,
    script: str | None,
) -> dict[str, Any]:
    """:func:`grade_episode`'s file keys: a pure function of the texts, so kept for the next
    episode (a task grades the same references, mostly with nothing handed in, at every end:
    ~3 µs an episode); the caller merges it into a grade of its own, never hands it on."""
    grade: dict[str, Any] = {}
    if map_reference is not None:
        grade.update(map_grade(map_reference, map_text, script))
    if path_reference is not None:
        grade.update(path_grade(path_reference, path_text, script))
    reference = map_reference if map_reference is not None else path_reference
    if reference is not None:
        grade["script"] = choose_script(reference, script).name
    return grade


def map_ratio(grade: dict[str, Any]) -> float:
    """map score / maximum of a grade (0 when the reference has nothing to score)."""
    return grade["map_score"] / grade["map_max"] if grade.get("map_max") else 0.0


def perfect(result: dict[str, Any]) -> bool:
    """Finished at the start with the full map score, path score 1 and no collision (the README's bar)."""
    full_map = result["map_max"] > 0 and result["map_score"] >= result["map_max"]
    return bool(result["finished_at_start"] and full_map and result["path_score"] >= 1.0 and result["collisions"] == 0)
