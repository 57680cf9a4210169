"""A classical C4 agent: PD/P control, odometry + IR recalibration, a heading Kalman filter,
IR mapping, BFS exploration and a shortest closed tour through the targets.

``ClassicalAgent`` is imported on first use: it needs filterpy (the ``classical`` extra), and
``python -m baselines.classical.run`` must be able to start and say so when it is missing.
"""

from typing import Any

from .control import Gains

__all__ = ["ClassicalAgent", "Gains"]


def __getattr__(name: str) -> Any:
    if name == "ClassicalAgent":
        from .agent import ClassicalAgent

        return ClassicalAgent
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
