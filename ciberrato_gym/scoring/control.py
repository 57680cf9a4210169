"""The C1 control challenge (spec §8.1): the loop the simulator extracts and its live score.

The loop is walked once, when the robot first runs: from the start cell, heading east, first
step east; then at each cell the first of three turns (relative to the heading) whose
neighbour has no wall between the two centres. The live score is +10 per *next* loop cell
entered minus CollisionWallPenalty per collision episode; in the cycle EndLed is on the score
is the penalty term alone (Finish throws the control points away).

The original score is unsigned 32-bit; ``robot.score.score`` holds its signed reading, as
Measures print it, and ``robot.score.unsigned`` the value the log and the viewer print.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..constants import CONTROL_CELL_REWARD
from ..formats.lab import Lab
from .cells import DIRECTIONS, Cell, CellGraph, cell_of

if TYPE_CHECKING:
    from ..physics.robot import Robot
    from ..physics.simulator import Simulator


# Turn preference, as heading changes (+1 = left, −1 = right, counter-clockwise headings).
TURN_ORDERS: dict[str, tuple[int, ...]] = {
    "2425": (0, -1, 1),  # [I] since 2024-09: straight, right, left ("always go ahead")
    "2122": (-1, 0, 1),  # [N] 2021/22: right, straight, left
}

NO_LOOP = "Lab has no Loop!"


def _turns(order: str) -> tuple[int, ...]:
    try:
        return TURN_ORDERS[order]
    except KeyError:
        raise ValueError(f"unknown C1 turn order {order!r}; expected one of {', '.join(TURN_ORDERS)}") from None


def walk_loop(graph: CellGraph, start: Cell, turns: tuple[int, ...]) -> list[Cell]:
    """The loop from ``start``: its cells in walking order, the start first and not repeated."""
    loop = [start]
    heading, cell = 0, (start[0] + 1, start[1])  # the first step is east, unconditionally
    seen: set[tuple[Cell, int]] = set()
    while cell != start:
        if (cell, heading) in seen:  # the original would walk forever
            raise ValueError(f"{NO_LOOP} (the walk from cell {start} circles without coming back to it)")
        seen.add((cell, heading))
        loop.append(cell)
        for turn in turns:
            new_heading = (heading + turn) % 4
            dx, dy = DIRECTIONS[new_heading]
            after = (cell[0] + dx, cell[1] + dy)
            if graph.is_open(cell, after):
                heading, cell = new_heading, after
                break
        else:
            raise ValueError(f"{NO_LOOP} (dead end at cell {cell})")
    return loop


def c1_loop(lab: Lab, start: tuple[float, float], order: str = "2425") -> list[tuple[int, int]]:
    """The C1 loop of absolute cells (i, j) for a robot starting at ``start`` (a point in units).

    ``order`` is ``"2425"`` (straight, right, left) or ``"2122"`` (right, straight, left).
    Raises ``ValueError("Lab has no Loop! …")`` where the walk gets stuck or never returns.
    """
    return walk_loop(CellGraph(lab), cell_of(*start), _turns(order))


@dataclass
class _Progress:
    loop: list[Cell]
    next_index: int = 1  # the start cell itself is not worth points
    cells: int = 0
    collisions: int = 0
    finished: bool = False  # EndLed was on in the last update: the control points are void


class ControlScorer:
    """The ``--scoring 1`` live score, plugged into :class:`~ciberrato_gym.physics.simulator.Simulator`."""

    def __init__(self, lab: Lab, penalty: float, order: str = "2425") -> None:
        self.lab, self.penalty = lab, penalty
        self.turns = _turns(order)
        self.graph = CellGraph(lab)
        self._loops: dict[Cell, list[Cell]] = {}
        self._progress: dict[int, _Progress] = {}

    def loop_for(self, start: tuple[float, float]) -> list[Cell]:
        """The loop from a start point (cached per start cell)."""
        cell = cell_of(*start)
        if cell not in self._loops:
            self._loops[cell] = walk_loop(self.graph, cell, self.turns)
        return self._loops[cell]

    def on_start(self, sim: Simulator, robot: Robot) -> None:
        self._progress[robot.id] = _Progress(self.loop_for((robot.x, robot.y)))

    def laps(self, robot_id: int) -> int:
        """Completed laps of the loop (0 before the robot's start and after Finish, which throws
        the control points away, §8.1)."""
        progress = self._progress.get(robot_id)
        if progress is None or progress.finished:
            return 0
        return progress.cells // len(progress.loop)

    def update(self, sim: Simulator, robot: Robot, collision_started: bool) -> None:
        progress = self._progress.get(robot.id)
        if progress is None:  # attached after the start: take the current cell as the start
            self.on_start(sim, robot)
            progress = self._progress[robot.id]
        if collision_started:
            progress.collisions += 1
        if cell_of(robot.x, robot.y) == progress.loop[progress.next_index]:
            progress.cells += 1
            progress.next_index = (progress.next_index + 1) % len(progress.loop)
        progress.finished = robot.end_led
        penalty_term = -self.penalty * progress.collisions
        points = penalty_term if robot.end_led else CONTROL_CELL_REWARD * progress.cells + penalty_term
        robot.score.score = int(points)
