"""A simulator log (spec §10) as a :class:`~.scene.Run`: the official simulator's and
``ciberrato-gym serve --log``'s, which share the layout.

Reading is :func:`ciberrato_gym.logread.read_log`'s (incremental, so a truncated or damaged
log still shows every cycle before the fault, with ``Run.error`` saying where it broke); this
module only converts its entries into the page's frames. Errors name the file, never its path.
"""

from __future__ import annotations

from pathlib import Path

from ..logread import read_log
from .scene import Run, robot_json


def log_run(path: str | Path) -> Run:
    """A log file as a Run. Raises FormatError if it cannot be read or has no scene."""
    log = read_log(path, label=Path(path).name)
    return Run(
        source=log.source,
        kind="log",
        lab=log.lab,
        grid=log.grid,
        sim_time=log.params.sim_time,
        cycle_time_ms=log.params.cycle_time,
        frames=[{"t": t, "robots": [robot_json(r) for r in robots]} for t, robots in log.entries],
        error=log.error,
    )
