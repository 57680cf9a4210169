"""The live score the simulator keeps in the mapping and planning modes (spec §8, modes 2/3).

In ``--scoring 2`` and ``3`` the real grades come offline from the agent's files; the live
score sent in ``<Score>``, shown to viewers and logged is the competitive formula starting
from 0: each collision episode *adds* CollisionWallPenalty. ``ArrivalTime`` counts the running
cycles until the robot switches EndLed on (the reference log shows 1, 2, … and then the cycle
before Finish, frozen).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..physics.robot import Robot
    from ..physics.simulator import Simulator


class MappingPlanningScorer:
    """The modes-2/3 live score: penalty points added per collision episode, arrival time."""

    def __init__(self, penalty: float) -> None:
        self.penalty = penalty

    def on_start(self, sim: Simulator, robot: Robot) -> None:
        robot.score.score = 0
        robot.score.arrival_time = 0

    def update(self, sim: Simulator, robot: Robot, collision_started: bool) -> None:
        if collision_started:
            robot.score.score += int(self.penalty)
        if not robot.blocked:  # still running: Finish takes effect at the end of its cycle
            robot.score.arrival_time = sim.time
