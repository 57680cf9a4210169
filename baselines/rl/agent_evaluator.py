"""The racing evaluator of a user's own agent program: one race episode is one graded run of its command.

``AgentEvaluator`` implements ``baselines.rl.evaluator.Evaluator`` with
:func:`ciberrato_gym.grade.run_episode`: a trial's values (``values_of``: whole numbers for integer
parameters, Python's shortest float text otherwise) go to the agent's environment and fill the
``{NAME}`` placeholders of its command. Every run binds its own free loopback address, so several
worker processes evaluate at once. A crash, a hang or a run the grader could not do comes back as
an imperfect result (cost SimTime + ``IMPERFECT_COST`` × (1 + shortfall)), never as an exception: one bad candidate
must not stop a study.
"""

from __future__ import annotations

import signal
import traceback
from dataclasses import dataclass
from typing import Any

from ciberrato_gym.formats import parse_params
from ciberrato_gym.grade import AgentSpec, episode_for, run_episode
from ciberrato_gym.scoring.grading import perfect

from .evaluator import IMPERFECT_COST, EpisodeResult, EpisodeSpec, episode_cost
from .param_space import Param

DROPPED = ("wall_s", "host", "port", "output_tail")  # vary between equal runs: kept only for a failed run
_guarded = False  # this process's SIGTERM handler kills the running agent first (install_term_guard)


def values_of(params: dict[str, Any], space: tuple[Param, ...]) -> dict[str, str]:
    """The text each parameter is handed to the agent as (environment variable and ``{NAME}``)."""
    out = {}
    for p in space:
        if p.name in params:
            value = params[p.name]
            out[p.name] = str(int(round(value))) if p.integer else repr(float(value))
    return out


def graded(record: dict[str, Any], sim_time: float = IMPERFECT_COST) -> dict[str, Any]:
    """A run record whose missing grade (an agent that never started, a grader error) reads as zero scores,
    so the racing cost, ``perfect`` and the held-out statistics can read it."""
    out = dict(record)
    for key in ("map_score", "map_max", "path_score"):
        if out.get(key) is None:
            out[key] = 0.0
    if not out.get("finished") and not out.get("cycles"):
        out["cycles"] = sim_time  # no run at all: as slow as one that never finished
    return out


def install_term_guard() -> None:
    """Make SIGTERM (how racing stops its workers) kill this process's running agent before the
    previous handler unwinds the worker: the agent runs in its own session and would outlive it."""
    global _guarded
    if _guarded:
        return
    from ciberrato_gym.grade.run import kill_running, when_launched

    previous = signal.getsignal(signal.SIGTERM)

    def on_term(signum: int, frame: Any) -> None:
        if when_launched(lambda: on_term(signum, frame)):
            return  # an agent is being started: stopped once it is recorded, so that it is killed too
        kill_running()
        if callable(previous):
            previous(signum, frame)
        else:
            raise SystemExit(128 + signum)

    try:
        signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not the main thread: nothing to install
        return
    _guarded = True


@dataclass(frozen=True)
class AgentEvaluator:
    """A user's agent command on race episodes. ``space``: the tuned parameters; ``pos``, ``grid`` and
    ``scoring`` as ``grade``'s flags (None: each lab's own); an ``EpisodeSpec.config`` overrides the config."""

    agent: AgentSpec
    space: tuple[Param, ...]
    pos: int = 1
    grid: str | None = None
    scoring: int | None = None

    def evaluate(self, params: dict[str, Any], episode: EpisodeSpec, *, slot: int = 0) -> EpisodeResult:
        from ciberrato_gym.grade.run import prefer_address

        install_term_guard()
        prefer_address(slot)  # each worker starts its search for a free address at its own one
        values = values_of(params, self.space)
        sim_time = IMPERFECT_COST
        try:
            spec = episode_for(episode.maze, episode.seed, self.pos, self.grid, episode.config, self.scoring)
            sim_time = parse_params(spec.params).sim_time
            record = run_episode(self.agent, spec, values).as_dict()
        except Exception as err:  # the grader failed on this run: an imperfect result, not a lost study
            record = {"maze": episode.maze, "seed": episode.seed, "status": "error", "finished": False,
                      "finished_at_start": False, "cycles": 0, "collisions": 0, "values": values,
                      "output_tail": traceback.format_exception_only(err)[-3:]}  # fmt: skip
        record = graded(record, sim_time)
        failed = record.get("status") != "ok"
        for key in DROPPED if not failed else ("wall_s",):
            record.pop(key, None)
        return EpisodeResult(episode_cost(record), perfect(record), record)

    def summary(self, params: dict[str, Any]) -> dict[str, Any]:
        values = values_of(params, self.space)
        return {"gains": {k: float(v) for k, v in values.items()}, "values": values}
