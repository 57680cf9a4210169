"""Replays of the official simulator's runs, the fidelity contract (docs/fidelity.md).

* :mod:`.traces`: replaying an official trace (``ciberrato-trace/1``) open-loop;
* :mod:`.logs`: replaying an official log (``--log``, spec §10) through the core;
* :mod:`.stats`: the noise statistics a noisy trace's replay is tested by;
* :mod:`.cli`: ``ciberrato-gym replay TRACE.jsonl [--check]``.

The names below are re-exported so that ``from ciberrato_gym.replay import …`` keeps working.
"""

from __future__ import annotations

from .cli import main
from .logs import LOG_FIELDS, compare_log, replay_log
from .stats import STAT_ALPHA, motor_ratios, noise_statistics
from .traces import Setup, load_setup, loop_order, replay

__all__ = [
    "LOG_FIELDS",
    "STAT_ALPHA",
    "Setup",
    "compare_log",
    "load_setup",
    "loop_order",
    "main",
    "motor_ratios",
    "noise_statistics",
    "replay",
    "replay_log",
]
