"""The faithful CiberRato physics: world geometry, motors, pose, collisions, sensors, cycle."""

from .robot import Action, Measures, Robot, RobotState, ScoreInfo
from .simulator import RegistrationError, Scorer, SimState, Simulator
from .world import World

__all__ = [
    "Action", "Measures", "RegistrationError", "Robot", "RobotState", "ScoreInfo", "Scorer",
    "SimState", "Simulator", "World",
]  # fmt: skip
