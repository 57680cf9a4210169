"""The line-following years' live scores (spec §8.5): the loops of modes 4 and 7 and their
scores, and the modes-5/6 score for time spent away from every line.

"Inside a line" is the line sensor's even-odd test against every wall but the border
(:meth:`~ciberrato_gym.physics.world.World.inside_any_polygon`, §8.5). Every score here is
``penalty + control`` (``penalty`` alone in a cycle with EndLed on, §8.5.2), the penalty falling
by CollisionWallPenalty (robot–robot: CollisionRobotPenalty) per collision episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from ..constants import (
    BORDER_HEIGHT,
    CONTROL_CELL_REWARD,
    LINE_2022_PROBE,
    LINE_2023_CORNER,
    LINE_2023_MAX_POINTS,
    LINE_2023_PROBE,
    LINE_AWAY_DISTANCE,
    LINE_AWAY_MIN_HEIGHT,
    LINE_AWAY_REWARD,
    LINE_OFF_PENALTY,
)
from ..formats.errors import FormatError
from ..formats.lab import Lab
from ..formats.params import SimParams
from ..physics.robot import signed_score
from ..physics.world import World
from .competitive import collision_penalty

if TYPE_CHECKING:
    from ..physics.robot import Robot
    from ..physics.simulator import Simulator

Point = tuple[int, int]

NO_LOOP = "Lab has no Loop! Does not fit for this challenge!"
TURNS_2022 = (-90, 0, 90)  # right, straight, left (§8.5.3)
TURNS_2023 = (-135, -90, -45, 0, 45, 90, 135)  # sharpest right first (§8.5.4)


class NoLoopError(FormatError):
    """The loop walk of modes 4/7 found no way on, never returned, or grew too long (§8.5.2).

    Where the official simulator hangs (a modal box nobody closes) or exits silently, this
    names the lab and the point of the walk that failed.
    """


def _direction(degrees: int) -> tuple[float, float]:
    rad = degrees * math.pi / 180.0
    return math.cos(rad), math.sin(rad)


def _walk(
    world: World, start: Point, turns: tuple[int, ...], probe: float, scale: float, limit: int | None
) -> list[Point]:
    where = f"lab {world.lab.name!r}"
    """The loop from ``start``: first step east, then at each point the first turn whose probe
    is inside a line. Points are in units of ``scale``; the start is not repeated at the end."""
    loop = [start]
    heading, point = 0, (start[0] + 1, start[1])
    seen: set[tuple[Point, int]] = set()
    while point != start:
        if (point, heading) in seen:  # the original would walk (and write) forever
            raise NoLoopError(where, f"{NO_LOOP} (the walk from {_units(start, scale)} circles without coming back)")
        seen.add((point, heading))
        loop.append(point)
        if limit is not None and len(loop) > limit:
            raise NoLoopError(where, f"the loop from {_units(start, scale)} is longer than {limit} points (§8.5.4)")
        for turn in turns:
            dx, dy = _direction(heading + turn)
            if world.inside_any_polygon(point[0] * scale + probe * dx, point[1] * scale + probe * dy):
                point = (point[0] + round(dx), point[1] + round(dy))
                heading = (heading + turn + 360) % 360
                break
        else:
            raise NoLoopError(where, f"{NO_LOOP} (no line leads on from {_units(point, scale)})")
    return loop


def _units(point: Point, scale: float) -> str:
    return f"({point[0] * scale:g}, {point[1] * scale:g})"


def loop_2022(world: World, start: tuple[float, float]) -> list[Point]:
    """Mode 4's loop of 1×1 cells centred on integer points, from a start point (§8.5.3)."""
    p0 = (math.floor(start[0] + 0.5), math.floor(start[1] + 0.5))
    return _walk(world, p0, TURNS_2022, LINE_2022_PROBE, 1.0, None)


def loop_2023(world: World, start: tuple[float, float]) -> list[Point]:
    """Mode 7's loop of points 0.5 apart, in doubled coordinates, from a start point (§8.5.4)."""
    p0 = (math.floor(2 * start[0] + 0.5), math.floor(2 * start[1] + 0.5))
    return _walk(world, p0, TURNS_2023, LINE_2023_PROBE, 0.5, LINE_2023_MAX_POINTS)


@dataclass
class _Progress:
    loop: list[Point]
    members: frozenset[Point]
    next_index: int = 1
    control: int = 0
    penalty: int = 0
    paid: int = 0  # loop points paid, +10 each
    off: int = 0  # cycles with the robot off the loop, −10 each
    finished: bool = False  # EndLed was on in the last update: the control points are void


class _LoopScorer:
    """What modes 4 and 7 share: the loop at the Start step, the penalty, the EndLed rule."""

    def __init__(self, lab: Lab, params: SimParams, world: World | None = None) -> None:
        self.lab, self.params = lab, params
        self.world = world if world is not None and world.lab is lab else World(lab)
        self._loops: dict[tuple[float, float], list[Point]] = {}
        self._progress: dict[int, _Progress] = {}

    def loop_for(self, start: tuple[float, float]) -> list[Point]:
        if start not in self._loops:
            self._loops[start] = self._extract(start)
        return self._loops[start]

    def _extract(self, start: tuple[float, float]) -> list[Point]:
        raise NotImplementedError

    def laps(self, robot_id: int) -> int:
        """Laps of the loop the robot has been paid for (0 before its start and after Finish,
        which throws the control points away, §8.5.2)."""
        progress = self._progress.get(robot_id)
        if progress is None or progress.finished:
            return 0
        return progress.paid // len(progress.loop)

    def paid(self, robot_id: int) -> tuple[int, int]:
        """Loop points paid (+10 each) and cycles off the loop (−10 each) so far, Finish or not."""
        progress = self._progress.get(robot_id)
        return (0, 0) if progress is None else (progress.paid, progress.off)

    def _advance(self, progress: _Progress, x: float, y: float) -> None:
        raise NotImplementedError

    def on_start(self, sim: Simulator, robot: Robot) -> None:
        loop = self.loop_for((robot.x, robot.y))
        self._progress[robot.id] = _Progress(loop, frozenset(loop))

    def update(self, sim: Simulator, robot: Robot, collision_started: bool) -> None:
        progress = self._progress.get(robot.id)
        if progress is None:
            self.on_start(sim, robot)
            progress = self._progress[robot.id]
        if collision_started:
            progress.penalty -= collision_penalty(robot, self.params)
        self._advance(progress, robot.x, robot.y)
        progress.finished = robot.end_led
        score = progress.penalty if robot.end_led else progress.penalty + progress.control
        robot.score.score = signed_score(score)


class LineControl2022Scorer(_LoopScorer):
    """``--scoring 4`` (§8.5.3): +10 for the next loop cell entered, −10 per cycle off the loop."""

    def _extract(self, start: tuple[float, float]) -> list[Point]:
        return loop_2022(self.world, start)

    def _advance(self, progress: _Progress, x: float, y: float) -> None:
        cell = (math.floor(x + 0.5), math.floor(y + 0.5))
        loop = progress.loop
        if cell == loop[progress.next_index]:
            progress.control += CONTROL_CELL_REWARD
            progress.paid += 1
            progress.next_index = (progress.next_index + 1) % len(loop)
        if cell not in progress.members:
            progress.control -= LINE_OFF_PENALTY
            progress.off += 1


class LineControl2023Scorer(_LoopScorer):
    """``--scoring 7`` (§8.5.4): +10 when the next loop point is near (or, at an acute corner,
    the one after it), −10 per cycle with no loop point near."""

    def _extract(self, start: tuple[float, float]) -> list[Point]:
        return loop_2023(self.world, start)

    def _advance(self, progress: _Progress, x: float, y: float) -> None:
        dx, dy = 2.0 * x, 2.0 * y  # the robot centre in doubled coordinates
        loop, n, k = progress.loop, len(progress.loop), progress.next_index

        def near(q: Point) -> bool:
            return abs(q[0] - dx) < 1.0 and abs(q[1] - dy) < 1.0

        after, before = loop[(k + 1) % n], loop[(k - 1 + n) % n]
        if near(loop[k]):
            progress.control += CONTROL_CELL_REWARD
            progress.paid += 1
            progress.next_index = 0 if k + 1 >= n else k + 1
        elif abs(after[0] - before[0]) + abs(after[1] - before[1]) < LINE_2023_CORNER and near(after):
            progress.control += CONTROL_CELL_REWARD
            progress.paid += 1
            progress.next_index = 0 if k + 2 >= n else k + 2
        # The integer points within 1 of (X, Y) on both axes: floor and ceil of each.
        xs = {math.floor(dx), math.ceil(dx)}
        ys = {math.floor(dy), math.ceil(dy)}
        members = progress.members
        if not any((qx, qy) in members and near((qx, qy)) for qx in xs for qy in ys):
            progress.control -= LINE_OFF_PENALTY
            progress.off += 1


class LineAwayScorer:
    """``--scoring 5`` and ``6`` (§8.5.7): +10 per Running cycle with the robot centre farther
    than 0.5 from every edge of every wall of height > −1 (lines and border included).

    The edges are :class:`~ciberrato_gym.physics.world.World`'s: its solid edges (the border and
    the walls) and its outline edges (every polygon, lines included). A lab with a wall of height
    ≤ −1, which the rule leaves out, gets a World of the other walls.
    """

    def __init__(self, lab: Lab, params: SimParams, world: World | None = None) -> None:
        self.lab, self.params = lab, params
        assert BORDER_HEIGHT > LINE_AWAY_MIN_HEIGHT  # the border counts (§8.5.7)
        kept = tuple(w for w in lab.walls if w.height > LINE_AWAY_MIN_HEIGHT)
        if len(kept) < len(lab.walls):
            world = World(replace(lab, layout=kept))
        elif world is None or world.lab is not lab:
            world = World(lab)
        self.world = world
        self._penalty: dict[int, int] = {}

    def away(self, x: float, y: float) -> bool:
        """No wall edge within 0.5 of (x, y)."""
        world = self.world
        return (
            world.edge_distance(x, y, LINE_AWAY_DISTANCE) > LINE_AWAY_DISTANCE
            and world.outline_distance(x, y, LINE_AWAY_DISTANCE) > LINE_AWAY_DISTANCE
        )

    def on_start(self, sim: Simulator, robot: Robot) -> None:
        self._penalty[robot.id] = 0

    def update(self, sim: Simulator, robot: Robot, collision_started: bool) -> None:
        penalty = self._penalty.get(robot.id, 0)
        if collision_started:
            penalty -= collision_penalty(robot, self.params)
        if self.away(robot.x, robot.y):
            penalty += LINE_AWAY_REWARD
        self._penalty[robot.id] = penalty
        robot.score.score = signed_score(penalty)
