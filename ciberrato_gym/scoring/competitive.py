"""The competitive live score (spec §8.6) and mode 0's robot states (§2.4), also the live score
of modes 2 and 3 (§8: "the competitive formula starting from 0").

The score is ``penalty`` (a running sum) plus, depending on the robot's state at the time of
the update (before the end-of-step state change, §2.2):

* Running: the penalty alone; with VisitingLed on, +100 (BASESCORE) after each newly visited
  target gives −100 and each cycle outside every target +5; on ReturningLed (or EndLed) inside
  a target with every target visited, the return starts: the penalty falls by 100 (ReturningLed
  only), the distance to the start at that moment is kept, and the score is the penalty plus
  ``100 · distance to the start / that distance``. ArrivalTime follows the clock until the first
  target is visited (so it stays 0 for a robot that visits the start target at once).
* Returning (mode 0 only): ReturningTime counts from the return's start; the score is the
  penalty plus the distance term; a ReturningLed datagram received in a target restarts the
  return; VisitingLed keeps counting as in Running; at SimTime, +15 unless EndLed is on.

The distance to the start is the official simulator's, §8.6.1's return graph
(:mod:`.return_graph`: tangents of radius R around the convex wall corners, the robot-sized
free-segment test, arcs, the grid positions as start points, Dijkstra), which replays every
official log exactly. The distance at the start of the return, D, is kept as a double; each
cycle's distance d is rounded to a 32-bit float, scaled by 100 (in float) and divided by D (in
double): on the first cycle of a return that is just below 100 whenever the float rounds d
down (reference-logs README: 99 at cycle 3 of ``pc-c2-2122-m0``).

Collision episodes add CollisionWallPenalty (robot–robot: CollisionRobotPenalty). All of it is
unsigned 32-bit arithmetic; the distance term is converted as the simulator's x86-64 build
converts a double to ``unsigned int`` (through a 64-bit integer, so a division by a zero
distance at arrival, NaN or infinite, gives 0: the reference logs show exactly that).

Mode 0's states (§2.4): Running → Finished on EndLed; ReturningLed makes a Running robot
Returning if it is in a target and has visited every target, Finished otherwise; Returning →
Finished on EndLed. Modes 2 and 3 keep the common Running → Finished on EndLed.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..constants import (
    COMPETITIVE_BASE_PENALTY,
    COMPETITIVE_RETURN_SCALE,
    COMPETITIVE_TARGET_PENALTY,
    COMPETITIVE_VISIT_SCORE,
    COMPETITIVE_VISITING_OUTSIDE,
    NOT_FINISHED_PENALTY,
    ROBOT_RADIUS,
)
from ..formats.lab import Lab
from ..formats.params import SimParams
from ..physics.robot import RobotState, signed_score
from ..physics.world import World
from .return_graph import ReturnGraph

if TYPE_CHECKING:
    from ..physics.robot import Robot
    from ..physics.simulator import Simulator


_RETURNING = RobotState.RETURNING  # read every cycle: a global, not the Enum's ~0.2 µs class lookup


def float32(value: float) -> float:
    """Round to single precision (the simulator's graph distances are floats)."""
    return struct.unpack("f", struct.pack("f", value))[0]


def double_to_uint32(value: float) -> int:
    """C's ``(unsigned int)`` of a double on x86-64: truncate to a 64-bit integer (NaN, ±inf and
    out-of-range values give 0x8000000000000000), keep the low 32 bits."""
    if not math.isfinite(value) or abs(value) >= 2.0**63:
        return 0
    return int(value) & 0xFFFFFFFF


def collision_penalty(robot: Robot, params: SimParams) -> int:
    """The penalty of a collision episode by kind: wall, robot or both (§4, §8)."""
    wall = params.collision_wall_penalty * robot.collided_wall
    return int(wall + params.collision_robot_penalty * robot.collided_robot)


def target_at(lab: Lab, x: float, y: float) -> int:
    """The first target whose disc holds the robot with margin R (§5.6's condition), else −1."""
    return first_target([(t.x, t.y, t.radius) for t in lab.targets], x, y)


def first_target(discs: Sequence[tuple[float, float, float]], x: float, y: float) -> int:
    """:func:`target_at` over the targets' (x, y, radius) discs (``World.target_discs``)."""
    for i, (tx, ty, radius) in enumerate(discs):
        if math.hypot(x - tx, y - ty) <= radius - ROBOT_RADIUS:
            return i
    return -1


def visited_mask(visited: Sequence[bool]) -> str:
    """The ``VisitedMask`` field: one "1"/"0" per target, in target order."""
    return "".join(["1" if v else "0" for v in visited])  # a list, not a generator: half the cost


@dataclass(slots=True)  # slots: one per robot per reset, built a third faster
class _Run:
    penalty: int
    home: tuple[float, float]
    visited: list[bool] = field(default_factory=list)
    dist_at_arrival: float = 0.0
    return_start: int = 0
    mask: str = ""  # visited_mask(visited), rebuilt only when a target is first visited


class CompetitiveScorer:
    """The §8.6 live score; ``returning=True`` adds mode 0's Returning state (§2.4)."""

    def __init__(
        self, lab: Lab, params: SimParams, initial_penalty: int, returning: bool, world: World | None = None
    ) -> None:
        self.lab, self.params = lab, params
        self.initial_penalty = initial_penalty
        self.returning = returning
        self.world = world if world is not None and world.lab is lab else World(lab)
        self._discs = self.world.target_discs  # looked up every cycle: plain tuples, not Target objects
        self._graph: ReturnGraph | None = None
        self._runs: dict[int, _Run] = {}
        self._unvisited = visited_mask([False] * len(lab.targets))  # every run's first mask

    # --- Scorer protocol ---------------------------------------------------------------------

    def on_start(self, sim: Simulator, robot: Robot) -> None:
        if self._graph is None:  # every grid position is a start point of the graph (§8.6.1)
            world = sim.world if sim.world.lab is self.lab else self.world
            self._graph = ReturnGraph(world, [(p.x, p.y) for p in sim.grid.positions])
        visited = [False] * len(self.lab.targets)
        # Positional: a third of keywords' cost; the mask of no target visited is the same every start.
        self._runs[robot.id] = _Run(self.initial_penalty, (robot.x, robot.y), visited, 0.0, 0, self._unvisited)

    def update(self, sim: Simulator, robot: Robot, collision_started: bool) -> None:
        run = self._runs.get(robot.id)
        if run is None:  # attached after the start
            self.on_start(sim, robot)
            run = self._runs[robot.id]
        if collision_started:
            run.penalty += collision_penalty(robot, self.params)
        returning = robot.state is _RETURNING
        score = self._returning(sim, robot, run) if returning else self._running(sim, robot, run)
        info = robot.score
        info.score = signed_score(score)
        info.visited_mask = run.mask

    def update_state(self, sim: Simulator, robot: Robot) -> None:
        """Mode 0: ReturningLed ends the run, or starts the return from a target once all are visited."""
        run = self._runs.get(robot.id)
        if self.returning and robot.returning_led and run is not None:
            home_ready = first_target(self._discs, robot.x, robot.y) >= 0 and all(run.visited)
            robot.state = RobotState.RETURNING if home_ready else RobotState.FINISHED

    # --- the two states ----------------------------------------------------------------------

    def _running(self, sim: Simulator, robot: Robot, run: _Run) -> int:
        score = run.penalty
        # Which target the robot stands in matters only with an LED on: ready (every target
        # visited, standing in one) is asked only then, in the cheaper order (~1 µs a cycle).
        end_led, returning_led = robot.end_led, robot.returning_led
        ready = (end_led or returning_led) and all(run.visited) and first_target(self._discs, robot.x, robot.y) >= 0
        if end_led and ready:
            self._start_return(sim, robot, run)
            robot.score.arrival_time = sim.time
            score = run.penalty + self._distance_term(robot, run)
        elif returning_led and ready:
            self._start_return(sim, robot, run)
            run.penalty -= COMPETITIVE_TARGET_PENALTY
            score = run.penalty + self._distance_term(robot, run)
        elif robot.visiting_led:
            self._visit(run, first_target(self._discs, robot.x, robot.y))
            score = COMPETITIVE_VISIT_SCORE + run.penalty
        if not any(run.visited):
            robot.score.arrival_time = sim.time
        return score

    def _returning(self, sim: Simulator, robot: Robot, run: _Run) -> int:
        if sim.time == self.params.sim_time and not robot.end_led:
            run.penalty += NOT_FINISHED_PENALTY
        robot.score.returning_time = sim.time - run.return_start
        in_target = first_target(self._discs, robot.x, robot.y)
        if robot.returning_led and robot.received_returning_led and in_target >= 0 and all(run.visited):
            self._start_return(sim, robot, run)  # a new ReturningLed restarts the return
        elif robot.visiting_led:
            self._visit(run, in_target)
        return run.penalty + self._distance_term(robot, run)

    def _visit(self, run: _Run, target: int) -> None:
        if target < 0:
            run.penalty += COMPETITIVE_VISITING_OUTSIDE
        elif not run.visited[target]:
            run.visited[target] = True
            run.mask = visited_mask(run.visited)
            run.penalty -= COMPETITIVE_TARGET_PENALTY

    def _start_return(self, sim: Simulator, robot: Robot, run: _Run) -> None:
        run.dist_at_arrival = self._home_distance(robot, run)  # kept as a double (§8.6.1)
        run.return_start = sim.time
        robot.score.returning_time = 0

    def _home_distance(self, robot: Robot, run: _Run) -> float:
        if self._graph is None:
            self._graph = ReturnGraph(self.world)
        return self._graph.distance(run.home, (robot.x, robot.y))

    def _distance_term(self, robot: Robot, run: _Run) -> int:
        """``(unsigned) (100 · distance to the start / distance at arrival)``, in float then double."""
        scaled = float32(COMPETITIVE_RETURN_SCALE * float32(self._home_distance(robot, run)))
        try:
            ratio = scaled / run.dist_at_arrival
        except ZeroDivisionError:
            ratio = math.nan if scaled == 0 else math.inf
        return double_to_uint32(ratio)


def competitive_initial_penalty(lab: Lab) -> int:
    """Mode 0's starting penalty: 100 + 100 per target (§8.6)."""
    return COMPETITIVE_BASE_PENALTY + COMPETITIVE_TARGET_PENALTY * len(lab.targets)
