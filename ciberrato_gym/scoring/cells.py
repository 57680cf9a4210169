"""Cell geometry, in one place: the cell of a point, cell centres, and the lab as a graph of cells.

Spec §1: the maze is a grid of ``CELL_SIZE`` × ``CELL_SIZE`` cells (2 units, the simulator's
PATHCUBESIZE, also the length of one step of a ``.path`` file); cell (i, j) has its centre at
(2i + 1, 2j + 1) and a point's cell is found by *truncating* x/2 and y/2 to int, as the
simulator's getRobotCell does. Agents that know no absolute position (C4) count cells from the
start, whose centre is their origin: :func:`relative_cell` / :func:`relative_centre`.

One place also answers "is there a wall between these two cells?" (spec §8.1–8.3: the loop
walk, the reference map and the tour distances all use the same ray test, World.reachable).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator

from ..constants import CELL_SIZE
from ..formats.lab import Lab
from ..physics.world import World

Cell = tuple[int, int]
_trunc = math.trunc  # a global: one lookup a call

# Headings in counter-clockwise order, so "left" is +1 and "right" is −1 (mod 4).
DIRECTIONS: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))  # east, north, west, south


def cell_of(x: float, y: float) -> Cell:
    """The cell holding a point: truncation to int, as the simulator's getRobotCell does (§1)."""
    qx, qy = x / CELL_SIZE, y / CELL_SIZE
    try:  # math.trunc of a float is int() of it (one C function) without int's type call: ~0.15 µs less
        return _trunc(qx), _trunc(qy)
    except TypeError:  # a type without __trunc__ (numpy's float32): int() as the rule says
        return int(qx), int(qy)


def cell_centre(cell: Cell) -> tuple[float, float]:
    """The centre of an absolute cell (i, j): (2i + 1, 2j + 1)."""
    return CELL_SIZE * cell[0] + CELL_SIZE / 2, CELL_SIZE * cell[1] + CELL_SIZE / 2


def same_cell(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether two points lie in the same cell (e.g. "finished at the start", §8.4)."""
    return cell_of(a[0], a[1]) == cell_of(b[0], b[1])  # not cell_of(*a): unpacking costs a third more


def relative_cell(dx: float, dy: float) -> Cell:
    """The cell of a displacement from the start (whose centre is a cell centre), rounded."""
    return round(dx / CELL_SIZE), round(dy / CELL_SIZE)


def relative_centre(cell: Cell) -> tuple[float, float]:
    """The displacement from the start of a start-relative cell's centre."""
    return CELL_SIZE * cell[0], CELL_SIZE * cell[1]


class CellGraph:
    """Cells of one lab and the open passages between 4-neighbours (queries are cached)."""

    def __init__(self, lab: Lab, world: World | None = None) -> None:
        self.lab = lab
        self.world = world if world is not None and world.lab is lab else World(lab)
        self.columns, self.rows = lab.columns, lab.cell_rows
        self._open: dict[tuple[Cell, Cell], bool] = {}

    def cells(self) -> Iterator[Cell]:
        """Every cell of the arena, column-major (i, then j)."""
        for i in range(self.columns):
            for j in range(self.rows):
                yield i, j

    def inside(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.columns and 0 <= cell[1] < self.rows

    def is_open(self, a: Cell, b: Cell) -> bool:
        """No solid wall edge (border included) on the segment between the two centres."""
        key = (a, b) if a <= b else (b, a)
        found = self._open.get(key)
        if found is None:
            found = self.world.reachable(cell_centre(key[0]), cell_centre(key[1]))
            self._open[key] = found
        return found

    def neighbours(self, cell: Cell) -> Iterator[Cell]:
        """The in-arena 4-neighbours reachable from ``cell`` (east, north, west, south)."""
        for dx, dy in DIRECTIONS:
            other = (cell[0] + dx, cell[1] + dy)
            if self.inside(other) and self.is_open(cell, other):
                yield other

    def steps_from(self, source: Cell) -> dict[Cell, int]:
        """Breadth-first number of cell steps from ``source`` to every cell reachable from it."""
        steps = {source: 0}
        queue = deque([source])
        while queue:
            cell = queue.popleft()
            for other in self.neighbours(cell):
                if other not in steps:
                    steps[other] = steps[cell] + 1
                    queue.append(other)
        return steps
