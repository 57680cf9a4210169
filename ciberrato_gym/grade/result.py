"""What one graded run records, and the results file: JSON Lines, one run a line, appended as runs end.

The keys a grade shares with ``baselines.classical.run.run_episode`` (``maze``, ``seed``,
``finished``, ``finished_at_start``, ``cycles``, ``collisions``, ``map_score``, ``map_max``,
``path_score``, ``path_error``, ``wall_s``) mean the same, so the tuning code's cost and
``perfect`` read either.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from ..formats import FormatError

# Why a run ended as it did, in the order they are decided.
STATUSES = (
    "ok",  # the run ended (finished or SimTime) and the agent did not fail
    "crash",  # the agent exited with a failure status (or by a signal) before the run ended
    "timeout",  # the run hit its wall-time limit: the agent was killed
    "no_robot",  # the agent exited without registering a robot
    "no_start",  # the agent's command could not be started
    "error",  # the grader itself failed on this run (the message is in output_tail)
)


@dataclass
class RunResult:
    """One run's record: the episode, the official grade (spec §8), the agent's end and its output tail.

    ``cycles`` is the finish cycle if the robot sent Finish, else SimTime (as an env episode
    truncated there; ``sim_cycles`` holds the cycles really simulated). The map and
    path keys are ``None`` for a challenge that hands in no such file; ``perfect`` (finished at the
    start, full map, path 1, 0 collisions) is ``None`` outside C4.
    """

    agent: str
    maze: str
    lab: str
    seed: int
    pos: int
    challenge: str
    scoring: int
    host: str
    port: int
    status: str
    finished: bool = False
    finished_at_start: bool = False
    cycles: int = 0
    collisions: int = 0
    score: int = 0
    state: str | None = None
    map_score: float | None = None
    map_max: float | None = None
    map_submitted: bool | None = None
    path_score: float | None = None
    path_error: str | None = None
    path_submitted: bool | None = None
    script: str | None = None
    perfect: bool | None = None
    wall_s: float = 0.0
    sim_cycles: int = 0
    exit_code: int | None = None
    killed: bool = False
    output_tail: list[str] = field(default_factory=list)
    values: dict[str, str] = field(default_factory=dict)

    @property
    def key(self) -> tuple[str, int, int]:
        """The run's :attr:`ciberrato_gym.grade.episode.Episode.key`."""
        return (self.lab, self.seed, self.pos)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def result_key(record: dict[str, Any]) -> tuple[str, int, int]:
    return (record["lab"], int(record["seed"]), int(record.get("pos", 1)))


def append(stream: TextIO, record: dict[str, Any]) -> None:
    """Write one run's line and push it to the disk at once: an interrupted campaign keeps every finished run."""
    stream.write(json.dumps(record) + "\n")
    stream.flush()
    os.fsync(stream.fileno())


def read(path: str | Path) -> list[dict[str, Any]]:
    """Every run in a results file (a partly written last line, from a kill, is left out)."""
    return list(_records(Path(path)))


def _records(path: Path) -> Iterator[dict[str, Any]]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as err:
        raise FormatError(str(path), f"cannot be read ({err.strerror})") from None
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):  # cut off mid-write: that run is simply run again
                return
            raise FormatError(str(path), f"line {number} is not JSON (not a results file of 'grade'?)") from None
        if not isinstance(record, dict) or not {"lab", "seed", "cycles", "status"} <= record.keys():
            raise FormatError(str(path), f"line {number} is not a run record of 'grade'")
        yield record


def done_keys(records: Iterable[dict[str, Any]]) -> set[tuple[str, int, int]]:
    return {result_key(r) for r in records}


def drop_partial_line(path: Path) -> None:
    """Cut a last line that a kill left half-written, so that appending starts on a fresh line."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)
