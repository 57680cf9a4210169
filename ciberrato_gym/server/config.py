"""What ``ciberrato-gym serve`` can be told, as one object: :class:`ServerConfig`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..constants import DEFAULT_PORT
from ..formats.grid import Grid
from ..formats.lab import Lab
from ..formats.params import SimParams
from .defaults import AUTOSTART_ROBOTS, DEFAULT_HOST, GRACE_S, SYNC_SILENCE_S


@dataclass
class ServerConfig:
    """Everything ``ciberrato-gym serve`` can be told (see ``docs/server.md``)."""

    lab: Lab
    grid: Grid
    params: SimParams
    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    scoring: int = 0
    loop_order: str | None = None  # the C1 turn order (§8.1); None: the mode's (scoring.modes.MODES)
    log_path: str | None = None
    sync: bool = False
    sync_timeout_ms: float | None = None  # None: SYNC_ANSWER_TIMEOUT_MS
    silent_after_s: float = SYNC_SILENCE_S  # sync mode stops waiting for a robot silent this long
    sync_settle_ms: float = 0.0  # > 0: a fixed quiet period after the last datagram replaces the rule
    sync_proc: bool = True  # ask /proc whether a local agent has finished answering
    autostart: bool = False
    autostart_robots: int = AUTOSTART_ROBOTS
    exit_on_finish: bool = False
    grace_s: float = GRACE_S
    max_seconds: float | None = None
    seed: int | None = None
    gps_offset: tuple[float, float] | None = None  # None: drawn per run, as the original
    workdir: Path = field(default_factory=Path.cwd)
    quiet: bool = False
    hold_start: bool = True  # sync mode: a Start before any robot is kept until the first one registers
