"""A grid of per-cell vertex lists, nearest first, for the IR cone's vertex rule (spec §5.2).

The vertex rule takes, for each sensor, the nearest polygon vertex whose bearing lies inside
the cone. A vertex can only change a sensor's distance if it is nearer than what the cone's
rays already found, so the sensors cast their rays first and then ask this index. Each unit
cell of the arena keeps, once per lab, the vertices sorted by a lower bound of their distance
from any point of the cell; a query walks its cell's list and stops at the first bound that
cannot beat the best distance so far (usually after a vertex or two). The distance and cone
test are the same float operations, in the same order, as the all-vertex rule, so the result
is identical bit for bit (tests/test_speed_exact.py).
"""

from __future__ import annotations

import math

import numpy as np

CELL_SIZE = 1.0  # arena units; a corridor is 2 wide
REACH = 4.0  # cell lists stop at this bound; a longer best distance scans every vertex
# Bounds are lowered by far more than any rounding of the distance (or of the cell lookup), so
# "bound ≥ best" proves the float distance cannot be below best.
_MARGIN = 1e-6

Entry = tuple[float, float, float]  # (distance bound, x, y)


class VertexIndex:
    """Per-cell lists of (bound, x, y), sorted by bound, of the vertices with bound < ``REACH``."""

    def __init__(self, vertices: np.ndarray) -> None:
        v = np.asarray(vertices, dtype=float).reshape(-1, 2)
        self.all: tuple[Entry, ...] = tuple((-math.inf, float(x), float(y)) for x, y in v.tolist())
        if not len(v):
            self.x0 = self.y0 = self.x1 = self.y1 = 0.0
            self.nx = self.ny = 0
            self._cells: list[tuple[Entry, ...]] = []
            return
        self.x0, self.y0 = float(v[:, 0].min()), float(v[:, 1].min())
        self.nx = self._cell(float(v[:, 0].max()), self.x0) + 1
        self.ny = self._cell(float(v[:, 1].max()), self.y0) + 1
        self.x1, self.y1 = self.x0 + self.nx * CELL_SIZE, self.y0 + self.ny * CELL_SIZE
        self._cells = self._build(v)

    def _build(self, v: np.ndarray) -> list[tuple[Entry, ...]]:
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny))  # row-major: iy * nx + ix
        lo_x = (self.x0 + ix.ravel() * CELL_SIZE)[:, None]
        lo_y = (self.y0 + iy.ravel() * CELL_SIZE)[:, None]
        # Distance from each vertex to each cell's rectangle (0 inside it).
        dx = np.maximum(np.maximum(lo_x - v[None, :, 0], v[None, :, 0] - (lo_x + CELL_SIZE)), 0.0)
        dy = np.maximum(np.maximum(lo_y - v[None, :, 1], v[None, :, 1] - (lo_y + CELL_SIZE)), 0.0)
        bound = np.hypot(dx, dy) - _MARGIN
        cells = []
        xs, ys = v[:, 0].tolist(), v[:, 1].tolist()
        for row in bound:
            order = np.argsort(row, kind="stable")
            order = order[row[order] < REACH].tolist()
            cells.append(tuple((float(row[i]), xs[i], ys[i]) for i in order))
        return cells

    @staticmethod
    def _cell(v: float, origin: float) -> int:
        return math.floor((v - origin) / CELL_SIZE)

    def nearest_in_cone(self, px: float, py: float, c: float, s: float, cos_aperture: float, best: float) -> float:
        """min(``best``, distance to the nearest vertex inside the cone at (px, py), direction (c, s)).

        The cone test is the all-vertex rule's: a vertex at offset (rx, ry) and distance
        d = √(rx² + ry²) is inside when c·rx + s·ry ≥ d·cos(aperture).
        """
        entries = self.all
        # The range test also turns away NaN and infinities, which floor cannot take.
        if best < REACH and self.x0 <= px < self.x1 and self.y0 <= py < self.y1:
            ix, iy = self._cell(px, self.x0), self._cell(py, self.y0)
            if ix < self.nx and iy < self.ny:
                entries = self._cells[iy * self.nx + ix]
        sqrt = math.sqrt
        for bound, vx, vy in entries:
            if bound >= best:
                break  # the list is sorted: no later vertex can be nearer than best
            rx, ry = vx - px, vy - py
            d = sqrt(rx * rx + ry * ry)
            if d < best and c * rx + s * ry >= d * cos_aperture:
                best = d
        return best
