"""A classical C4 agent: PD/P control, odometry + IR recalibration, a heading Kalman filter,
IR mapping, BFS exploration and a shortest closed tour through the targets."""

from .agent import ClassicalAgent
from .control import Gains

__all__ = ["ClassicalAgent", "Gains"]
