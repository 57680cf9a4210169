"""What racing evaluates: an ``Evaluator`` runs one episode for one candidate's parameters.

``baselines.rl.racing`` races candidates on common episodes; everything agent-specific is here:

* ``EpisodeSpec``: an episode (lab, seed, C4 config XML) — the same for every candidate.
* ``EpisodeResult``: its ``cost`` (lower is better), whether it was ``perfect`` and the ``record``
  logged to ``episodes.jsonl``. ``EpisodeResult.of_run`` makes one from an official grade (finished
  at the start, cycles, collisions, map and path scores) with the racing cost ``episode_cost``.
* ``Evaluator``: ``evaluate(params, episode, slot=…)`` and ``summary(params)``. It is pickled to
  every worker process, and several processes call ``evaluate`` at once (``slot``: this worker's
  index on this machine, for an evaluator that needs its own port or folder per process).
* ``ClassicalEvaluator``: the project's classical agent, its parameters the search-space vector
  of ``baselines.rl.space`` (``u_<name>`` in [−radius, radius], 0 = the hand value).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from ciberrato_gym.scoring.grading import perfect

from .param_space import Param
from .space import HAND_VECTOR, PARAM_NAMES, params_to_dict, vector_to_params

IMPERFECT_COST = 5000.0  # a whole C4 run's time


def shortfall(result: dict[str, Any]) -> float:
    """How far an episode is from perfect, in [0, 1]: the mean of its four shortfalls (not finished at the
    start, the map score's missing share, the path score's, collisions up to 10)."""
    map_share = result["map_score"] / result["map_max"] if result["map_max"] > 0 else 0.0
    terms = (
        0.0 if result["finished_at_start"] else 1.0,
        1.0 - min(max(map_share, 0.0), 1.0),
        1.0 - min(max(result["path_score"], 0.0), 1.0),
        min(result["collisions"], 10) / 10,
    )
    return sum(terms) / len(terms)


def episode_cost(result: dict[str, Any]) -> float:
    """Cycles, plus ``IMPERFECT_COST`` × (1 + ``shortfall``) unless the episode is perfect: one imperfect
    episode outweighs any saving, and the shortfall tells failures apart (a crash costs more than one
    collision), so that successive halving is not left with ties among failing candidates."""
    if perfect(result):
        return float(result["cycles"])
    return result["cycles"] + IMPERFECT_COST * (1.0 + shortfall(result))


@dataclass(frozen=True)
class EpisodeSpec:
    """One race episode: the lab, the episode seed and the C4 config XML (None: the lab's own default)."""

    maze: str
    seed: int
    config: str | None = None


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode of one candidate gave: ``cost`` (what racing minimises), ``perfect`` and the log record."""

    cost: float
    perfect: bool
    record: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of_run(cls, record: dict[str, Any]) -> EpisodeResult:
        """From an official grade (``finished_at_start``, ``cycles``, ``collisions``, ``map_score``, ``map_max``,
        ``path_score``), with the racing cost."""
        return cls(episode_cost(record), perfect(record), record)


class Evaluator(Protocol):
    """What racing needs of an agent (see the module docstring)."""

    def evaluate(self, params: dict[str, Any], episode: EpisodeSpec, *, slot: int = 0) -> EpisodeResult:
        """Run ``episode`` with the candidate's ``params`` (trial parameter name → value)."""
        ...

    def summary(self, params: dict[str, Any]) -> dict[str, Any]:
        """What ``params`` mean, for ``best.json``: at least ``gains``, a flat {name: value} dict (the
        columns of ``trials.csv``)."""
        ...


def classical_name(name: str) -> str:
    """The trial parameter of a component of the classical search-space vector."""
    return f"u_{name}"


@dataclass(frozen=True)
class ClassicalEvaluator:
    """The classical agent (``baselines.classical``) on C4 episodes of ``CiberRato-C4-v0``.

    ``names``: the components tuned (the others keep the hand values); each in [−radius, radius].
    """

    names: tuple[str, ...] = PARAM_NAMES
    radius: float = 1.0

    def space(self) -> tuple[Param, ...]:
        return tuple(Param(classical_name(n), -self.radius, self.radius) for n in PARAM_NAMES if n in self.names)

    def params(self, vector: Any) -> dict[str, float]:
        """The trial parameters of the tuned components of a vector."""
        return {classical_name(n): float(u) for n, u in zip(PARAM_NAMES, vector) if n in self.names}

    def start(self, moves: dict[str, float]) -> dict[str, float]:
        """The trial parameters of the hand set with ``moves`` ({name: u}, clipped to the radius) applied."""
        vector = HAND_VECTOR.copy()
        for name, u in moves.items():
            vector[PARAM_NAMES.index(name)] = max(-self.radius, min(self.radius, u))
        return self.params(vector)

    @staticmethod
    def vector(params: dict[str, Any]) -> list[float]:
        """The vector of a trial's parameters; components not tuned stay at the hand set."""
        return [params.get(classical_name(n), float(h)) for n, h in zip(PARAM_NAMES, HAND_VECTOR)]

    def evaluate(self, params: dict[str, Any], episode: EpisodeSpec, *, slot: int = 0) -> EpisodeResult:
        from baselines.classical.run import run_episode

        gains, config = vector_to_params(self.vector(params))
        result = run_episode(episode.maze, episode.seed, gains, params=episode.config, config=config)
        result.pop("wall_s", None)  # so equal inputs log equal records
        return EpisodeResult.of_run(result)

    def summary(self, params: dict[str, Any]) -> dict[str, Any]:
        vector = self.vector(params)
        return {"gains": params_to_dict(*vector_to_params(vector)), "vector": [round(u, 6) for u in vector]}
