"""The agent's maze map: cells relative to the start on a grid twice the maze size each way, walls
voted from IR readings, target cells from the ground sensor, and the official ``.map`` text.

Cell (i, j) is the cell i columns right and j rows up from the start; its centre is (2i, 2j) in
the agent's frame (units, relative to the start). Directions: 0 = east, 1 = north, 2 = west, 3 = south.
A side's evidence is the sum of wall (+) and open (−) votes; it is known once |evidence| ≥ 2,
so a single noisy reading never decides and later readings can overturn a mistake — except a
near reading (``NEAR_WALL``), which is a wall whatever odometry says and overrules open votes.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from collections.abc import Iterator

import numpy as np

from ciberrato_gym.scoring.cells import relative_cell, relative_centre

from .heading import wrap

Cell = tuple[int, int]
DIRS: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))
UNKNOWN, OPEN, WALL = 0, 1, 2
KNOWN_AT = 2  # |votes| needed to call a side known
# IR interpretation, validated by ray casting the shipped and generated mazes with the simulator's
# IR model: facing a wall on the current cell's side, the wall face is 0.9 from the centre (inner
# walls, 0.2 thick) or 1.0 (the zero-thickness outer border), so the "excess" is ≤ 0.1. With that
# side open, a side sensor u off the centre along the run (lateral offset ≤ 0.12, heading ≤ 4°
# off) reads an excess ≥ 0.94 − 1.75·|u| (the cone then catches the next cell's wall corners):
# ≥ 0.33 for |u| ≤ 0.35, ≥ 0.24 at 0.4.
# Votes: wall below WALL_BELOW, open above OPEN_ABOVE, nothing in between (weight 2 when clear).
# Sensors along the run (front/back) see the side they approach with the along-track error of
# odometry in the excess, so they need a wide gap; sensors across the run (sides) measure with
# the well-held cross-track error but see neighbouring walls' corners, so they need a small offset.
WALL_BELOW = {True: 0.3, False: 0.2}  # keyed by "sensor along the run"
OPEN_ABOVE = {True: 0.6, False: 0.24}
STRONG_WALL, STRONG_OPEN_EXTRA = 0.12, 0.3
BORDER_EXCESS = 0.05  # mean excess above this: the side is the outer border (face at 1.0)
BORDER_SAMPLES = 4
SENSE_PERPENDICULAR = {True: 0.25, False: 0.38}
SENSE_ALONG = (-0.2, 0.35)  # offset towards the side: farther readings are too noisy
ALIGN_TOLERANCE = math.radians(10)
# A sensor reading an obstacle nearer than NEAR_WALL (from the sensor) sees a wall on the side it
# faces, wherever the robot is along that axis, if it is within NEAR_PERPENDICULAR of the cell's
# middle across it: with that side open nothing is nearer than 0.89 there (ray casting, heading
# ≤ 10° off; tests), a wall is nearer than 0.51 once the centre is passed. The test needs no offset
# towards the side, so it holds where odometry has drifted (open areas, and after a turn the old
# along-track error is across the run), which shifts the voting windows' excess; the border's
# face, 0.1 farther than an inner wall's, leaves those windows the least room.
NEAR_WALL = 0.6
NEAR_PERPENDICULAR = 0.25


def ir_excess(reading: float, along: float, deviation: float) -> float:
    """How much farther than an inner wall face of the current cell a reading puts the obstacle."""
    distance = 1.0 / reading if reading > 0.01 else math.inf
    return (distance + 0.5) * math.cos(deviation) - (0.9 - along)


def ir_vote(excess: float, lengthwise: bool) -> int:
    """Wall (+) or open (−) vote, weight 1 or 2, for the side a sensor faces; 0 when ambiguous."""
    if excess < WALL_BELOW[lengthwise]:
        return 2 if excess < STRONG_WALL else 1
    if excess > OPEN_ABOVE[lengthwise]:
        return -2 if excess > OPEN_ABOVE[lengthwise] + STRONG_OPEN_EXTRA else -1
    return 0


def side_slots(nx: int, ny: int) -> dict[Cell, tuple[int, int, int, int]]:
    """Each cell of the grid −nx..nx × −ny..ny → the evidence slots of its four sides (−1 beyond
    the grid): the east sides (i, j)|(i+1, j) first, then the north sides (i, j)|(i, j+1), a
    side shared by its two cells. Cells off the grid have no side in it."""
    w, h = 2 * nx + 1, 2 * ny + 1
    north_base = (w - 1) * h

    def east(i: int, j: int) -> int:  # the side between (i, j) and (i + 1, j)
        return (i + nx) * h + (j + ny) if -nx <= i < nx else -1

    def north(i: int, j: int) -> int:  # the side between (i, j) and (i, j + 1)
        return north_base + (i + nx) * (h - 1) + (j + ny) if -ny <= j < ny else -1

    return {
        (i, j): (east(i, j), north(i, j), east(i - 1, j), north(i, j - 1))
        for i in range(-nx, nx + 1)
        for j in range(-ny, ny + 1)
    }


@functools.cache
def lengthwise_sensor(alpha: float) -> bool:
    """Whether a sensor mounted at ``alpha`` (radians) looks along the run: front/back (cached:
    the mounting angles are asked for every reading)."""
    return abs(math.cos(alpha)) > 0.5


Geometry = tuple[Cell, int, float, float, float]  # cell, side, along, perpendicular, deviation


def sensor_geometry(x: float, y: float, theta: float, alpha: float) -> Geometry | None:
    """Where a sensor at ``alpha`` (radians) looks: (cell, side, along, perpendicular, deviation).

    ``along`` is the robot's offset from the cell centre towards that side, ``perpendicular`` its
    offset across the sensor axis and ``deviation`` the sensor's angle off the axis; None when the
    sensor is not within ``ALIGN_TOLERANCE`` of an axis.
    """
    return sensor_geometries(x, y, theta, (alpha,))[0]


def sensor_geometries(x: float, y: float, theta: float, alphas: tuple[float, ...]) -> list[Geometry | None]:
    """``sensor_geometry`` of every sensor mounted at ``alphas`` (the robot's cell found once)."""
    cell = relative_cell(x, y)
    cx, cy = relative_centre(cell)
    ux, uy = x - cx, y - cy
    geometries: list[Geometry | None] = []
    for alpha in alphas:
        phi = theta + alpha
        d = round(phi / (math.pi / 2)) % 4
        deviation = wrap(phi - d * math.pi / 2)
        if abs(deviation) > ALIGN_TOLERANCE:
            geometries.append(None)
            continue
        ax, ay = DIRS[d]
        geometries.append((cell, d, ux * ax + uy * ay, ux * ay - uy * ax, deviation))
    return geometries


class MazeMap:
    """Evidence per cell side; ``width`` × ``height`` is the maze size in cells (14 × 7)."""

    def __init__(self, width: int = 14, height: int = 7) -> None:
        self.nx, self.ny = width - 1, height - 1  # the start can be anywhere: cells −n..n
        # Sides between grid cells only: beyond the grid's own border nothing exists (a wall).
        # One evidence value per side, in a flat list (per-cycle reads of numpy scalars cost more
        # than the rest of a side's state); ``_sides`` gives each grid cell's four slots in it.
        self._sides = side_slots(self.nx, self.ny)
        self._evidence = [0] * (1 + max(k for slots in self._sides.values() for k in slots))
        self.excess: dict[int, list[float]] = {}  # slot → [sum, count] over wall votes
        self.clear_open: set[int] = set()  # slots with a clear (weight 2) open vote
        self.visited: set[Cell] = set()
        self._extent = (0, 0, 0, 0)  # min i, max i, min j, max j of the visited cells
        # ``sides`` remembers cells' side states while neither the evidence nor the extent changes
        # (every write of either bumps ``_changes``): one replan's searches ask for the same cells.
        self._changes = 0
        self._memo: dict[Cell, tuple[int, int, int, int]] = {}
        self._memo_at = 0
        self.targets: dict[int, Cell] = {}
        self.version = 0  # bumped whenever a side's state changes: plans depend on it

    # --- sides -----------------------------------------------------------------------------------

    def inside(self, cell: Cell) -> bool:
        return abs(cell[0]) <= self.nx and abs(cell[1]) <= self.ny

    def _slot(self, cell: Cell, d: int) -> int | None:
        """The index of side d of ``cell`` in ``_evidence``; None beyond the grid."""
        slots = self._sides.get(cell)
        if slots is None or slots[d] < 0:
            return None
        return slots[d]

    def side(self, cell: Cell, d: int) -> int:
        slots = self._sides.get(cell)  # ``_slot`` inlined: BFS asks this for every side it looks at
        if slots is None or slots[d] < 0:
            return WALL
        v = self._evidence[slots[d]]
        if v <= -KNOWN_AT:
            return OPEN if self._fits(cell[0] + DIRS[d][0], cell[1] + DIRS[d][1]) else WALL
        return WALL if v >= KNOWN_AT else UNKNOWN

    def _fits(self, i: int, j: int) -> bool:
        """Whether a cell can exist: visited cells must fit with it in the width × height maze."""
        lo_i, hi_i, lo_j, hi_j = self._extent
        # max(hi, i) − min(lo, i), spelled out: this runs for every open side BFS looks at.
        width = (hi_i if hi_i > i else i) - (lo_i if lo_i < i else i)
        return width <= self.nx and (hi_j if hi_j > j else j) - (lo_j if lo_j < j else j) <= self.ny

    def visit(self, cell: Cell) -> None:
        if cell not in self.visited:
            self.visited.add(cell)
            lo_i, hi_i, lo_j, hi_j = self._extent
            self._extent = (min(lo_i, cell[0]), max(hi_i, cell[0]), min(lo_j, cell[1]), max(hi_j, cell[1]))
            self._changes += 1
            self.version += 1

    def vote(self, cell: Cell, d: int, weight: int) -> None:
        k = self._slot(cell, d)
        if k is None or weight == 0:
            return
        before = self.side(cell, d)
        self._evidence[k] = max(-8, min(8, self._evidence[k] + weight))
        self._changes += 1
        if weight <= -2:
            self.clear_open.add(k)
        if self.side(cell, d) != before:
            self.version += 1

    def confirm_wall(self, cell: Cell, d: int) -> None:
        """A wall for certain (a near reading, ``NEAR_WALL``): open votes from farther, less
        certain readings are overruled at once."""
        k = self._slot(cell, d)
        if k is not None:
            self.vote(cell, d, max(0, -self._evidence[k]) + KNOWN_AT)

    def set_side(self, cell: Cell, d: int, state: int) -> None:
        """Force a side's state (tests, priors)."""
        k = self._slot(cell, d)
        if k is not None:
            self._evidence[k] = {WALL: KNOWN_AT, OPEN: -KNOWN_AT, UNKNOWN: 0}[state]
            self._changes += 1
            self.version += 1

    def forget_visits(self) -> None:
        """Mark every cell unvisited again (the extent of the maze seen so far is kept)."""
        self.visited.clear()
        self.version += 1

    def neighbours(self, cell: Cell) -> Iterator[tuple[int, Cell]]:
        """(direction, cell) of the neighbours behind a known-open side."""
        for d, (dx, dy) in enumerate(DIRS):
            if self.side(cell, d) == OPEN:
                yield d, (cell[0] + dx, cell[1] + dy)

    def sides(self, cell: Cell) -> tuple[int, int, int, int]:
        """``side(cell, d)`` for d = 0 … 3, remembered until the evidence or the extent changes."""
        if self._memo_at != self._changes:
            self._memo.clear()
            self._memo_at = self._changes
        states = self._memo.get(cell)
        if states is None:
            side = self.side
            states = self._memo[cell] = (side(cell, 0), side(cell, 1), side(cell, 2), side(cell, 3))
        return states

    def complete(self, cell: Cell) -> bool:
        return UNKNOWN not in self.sides(cell)

    def clearly_open(self, cell: Cell, d: int) -> bool:
        """Open, and some reading put the obstacle far beyond a wall face (a weight-2 open vote):
        drift cannot fake that, while weak open votes alone can be a border seen from 0.15 off."""
        return self.side(cell, d) == OPEN and self._slot(cell, d) in self.clear_open

    # --- sensing ---------------------------------------------------------------------------------

    def observe_ir(
        self,
        geometries: list[Geometry | None],
        ir: np.ndarray,
        angles: tuple[float, ...],
        sense_ahead: float = -SENSE_ALONG[0],
    ) -> None:
        """Vote the current cell's sides from the IR sensors that face an axis.

        ``geometries[k]`` is ``sensor_geometry`` of sensor k (mounted at ``angles[k]`` radians);
        ``sense_ahead``: the front/back sensors vote from this far before the centre on (the
        side sensors' window, ``SENSE_ALONG``, is their cross-track offset and stays).
        """
        for k, g in enumerate(geometries):
            if g is None:
                continue
            cell, d, along, perpendicular, deviation = g
            near = abs(perpendicular) <= NEAR_PERPENDICULAR and ir[k] > 1.0 / NEAR_WALL
            if near:
                self.confirm_wall(cell, d)
            lengthwise = lengthwise_sensor(angles[k])
            low = -sense_ahead if lengthwise else SENSE_ALONG[0]
            if abs(perpendicular) <= SENSE_PERPENDICULAR[lengthwise] and low <= along <= SENSE_ALONG[1]:
                excess = ir_excess(float(ir[k]), along, deviation)
                # A near reading is a wall whatever the estimate says; an "open" excess then only
                # means the estimate has drifted towards the side (by up to 0.35 after a turn).
                weight = max(0, ir_vote(excess, lengthwise)) if near else ir_vote(excess, lengthwise)
                self.vote(cell, d, weight)
                if weight > 0:
                    self._add_excess(cell, d, excess)

    def _add_excess(self, cell: Cell, d: int, excess: float) -> None:
        k = self._slot(cell, d)
        if k is not None:
            acc = self.excess.setdefault(k, [0.0, 0])
            acc[0] += excess
            acc[1] += 1

    def wall_face(self, cell: Cell, d: int) -> float | None:
        """Distance from the cell centre to its wall's face on side d: 1.0 for the border, 0.9 for
        inner walls, None while the readings have not told them apart yet."""
        k = self._slot(cell, d)
        if k is None:
            return 1.0
        acc = self.excess.get(k)
        if acc is None or acc[1] < BORDER_SAMPLES:
            return None
        return 1.0 if acc[0] / acc[1] > BORDER_EXCESS else 0.9

    def observe_ground(self, cell: Cell, ground: int) -> None:
        """Ground k + 1 means the robot's centre is within 0.5 of target k's centre."""
        if ground > 0 and (ground - 1) not in self.targets:
            self.targets[ground - 1] = cell

    # --- graph -----------------------------------------------------------------------------------

    def reachable(self, start: Cell = (0, 0)) -> set[Cell]:
        """Cells connected to ``start`` through known-open sides."""
        seen, todo = {start}, deque([start])
        while todo:
            c = todo.popleft()
            for _, n in self.neighbours(c):
                if n not in seen:
                    seen.add(n)
                    todo.append(n)
        return seen

    # --- output ----------------------------------------------------------------------------------

    def to_text(self, targets: dict[int, Cell] | None = None) -> str:
        """The official 27×55 ``.map`` text: reachable cells, their sides, target digits (start = 0).

        ``targets`` defaults to the ones the ground sensor found.
        """
        from ciberrato_gym.scoring import MapCanvas

        canvas = MapCanvas()
        cells = self.reachable()
        for c in cells:
            canvas.mark_cell(*c)
            for d, (dx, dy) in enumerate(DIRS):
                n, state = (c[0] + dx, c[1] + dy), self.side(c, d)
                if not canvas.contains(*canvas.separator_position(c, n)):
                    continue
                if state == WALL:
                    canvas.mark_wall(c, n)
                elif state == OPEN:
                    canvas.mark_open(c, n)
        canvas.mark_cell(0, 0, "0")
        for k, c in (self.targets if targets is None else targets).items():
            if c in cells and 0 <= k <= 9:
                canvas.mark_cell(*c, str(k))
        return canvas.to_text()
