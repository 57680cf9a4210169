"""Grade a user's own agent, unmodified, over many runs: ``ciberrato-gym grade`` (docs/grade.md).

One module per job: :mod:`.agent` starts and stops the agent's command, :mod:`.episode` plans the
runs (mazes × seeds, their config, scoring mode and grading), :mod:`.run` does one run against a
sync server (:func:`run_episode`, the entry point a tuner wraps), :mod:`.result` is the run record
and its JSONL file, :mod:`.campaign` runs many at once, :mod:`.summary` and :mod:`.plot` report
them, :mod:`.cli` is the command line.
"""

from .agent import AgentSpec
from .episode import Episode, episode_for, plan
from .result import RunResult
from .run import run_episode

__all__ = ["AgentSpec", "Episode", "RunResult", "episode_for", "plan", "run_episode"]
