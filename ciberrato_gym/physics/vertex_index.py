"""A grid of per-cell vertex lists, nearest first, for the IR cone's vertex rule (spec §5.2).

The vertex rule takes, for each sensor, the nearest polygon vertex whose bearing lies inside
the cone. A vertex can only change a sensor's distance if it is nearer than what the cone's
rays already found, so the sensors cast their rays first and then ask this index: each unit
cell of the arena keeps the vertices sorted by a lower bound of their distance from any point
of the cell, and a query walks its cell's list up to the first bound that cannot beat the best
distance so far (usually after a few vertices). Cell lists are built the first time a sensor
is in the cell, so building a world stays cheap, and worlds of the same lab share one index
(:func:`shared_vertex_index`), so N envs of one lab hold the lists once (≈6 MB for every
cell of the 2024/25 C4 lab).

The distance and cone test are the same float operations, in the same order, as the
all-vertex rule, so the result is identical bit for bit (tests/core/test_speed_exact.py); the
bounds only leave out vertices that the test could not accept. (Splitting each list by
direction sector as well was measured: no faster on robot trajectories, so not done.)
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..constants import IR_APERTURE

CELL_SIZE = 1.0  # arena units; a corridor is 2 wide
REACH = 10.0  # cell lists stop at this bound; a longer best distance scans every vertex
# Bounds are lowered by far more than any rounding of the float distance or of the cell
# lookup, so a vertex left out can never pass the exact test.
_MARGIN = 1e-6

Entry = tuple[float, float, float]  # (distance bound, x, y)


class VertexIndex:
    """The vertices of a lab, for "nearest vertex inside this cone, if nearer than d"."""

    def __init__(self, vertices: np.ndarray, aperture: float = IR_APERTURE) -> None:
        self.vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
        v = self.vertices
        self.aperture = aperture
        self.cos_aperture = math.cos(aperture)
        self.all: tuple[Entry, ...] = tuple((-math.inf, x, y) for x, y in v.tolist())
        self.x0 = float(v[:, 0].min()) if len(v) else 0.0
        self.y0 = float(v[:, 1].min()) if len(v) else 0.0
        self.nx = self._cell(float(v[:, 0].max()), self.x0) + 1 if len(v) else 0
        self.ny = self._cell(float(v[:, 1].max()), self.y0) + 1 if len(v) else 0
        self.x1, self.y1 = self.x0 + self.nx * CELL_SIZE, self.y0 + self.ny * CELL_SIZE
        self._cells: list[tuple[Entry, ...] | None] = [None] * (self.nx * self.ny)

    @staticmethod
    def _cell(v: float, origin: float) -> int:
        # Monotonic in v, so a sensor in a cell's square (to rounding) gets that cell.
        return math.floor((v - origin) / CELL_SIZE)

    def cell_list(self, ix: int, iy: int) -> tuple[Entry, ...]:
        """The vertices with bound < ``REACH`` from cell (ix, iy), by bound; built on first use."""
        k = iy * self.nx + ix
        entries = self._cells[k]
        if entries is None:
            entries = self._cells[k] = self._build_cell(self.x0 + ix * CELL_SIZE, self.y0 + iy * CELL_SIZE)
        return entries

    def _build_cell(self, cx: float, cy: float) -> tuple[Entry, ...]:
        vx, vy = self.vertices[:, 0], self.vertices[:, 1]
        # Distance from each vertex to the cell's square (0 inside it), lowered by the margin.
        dx = np.maximum(np.maximum(cx - vx, vx - (cx + CELL_SIZE)), 0.0)
        dy = np.maximum(np.maximum(cy - vy, vy - (cy + CELL_SIZE)), 0.0)
        bound = np.hypot(dx, dy) - _MARGIN
        order = np.argsort(bound, kind="stable")
        order = order[bound[order] < REACH].tolist()
        xs, ys, bs = vx.tolist(), vy.tolist(), bound.tolist()
        return tuple((bs[i], xs[i], ys[i]) for i in order)

    def nearest_in_cone(self, px: float, py: float, c: float, s: float, best: float) -> float:
        """min(``best``, distance to the nearest vertex inside the cone at (px, py), direction (c, s).

        The cone test is the all-vertex rule's: a vertex at offset
        (rx, ry) and distance d = √(rx² + ry²) is inside when c·rx + s·ry ≥ d·cos(aperture).
        """
        entries = self.all
        # The range test also turns away NaN and infinities, which floor cannot take.
        if best < REACH and self.x0 <= px < self.x1 and self.y0 <= py < self.y1:
            ix, iy = math.floor((px - self.x0) / CELL_SIZE), math.floor((py - self.y0) / CELL_SIZE)
            if ix < self.nx and iy < self.ny:
                cell = self._cells[iy * self.nx + ix]
                entries = self.cell_list(ix, iy) if cell is None else cell
        return _scan(entries, px, py, c, s, self.cos_aperture, best)


def _scan(
    entries: tuple[Entry, ...], px: float, py: float, c: float, s: float, cos_aperture: float, best: float
) -> float:
    """The all-vertex rule over ``entries`` (sorted by bound), stopping where no bound beats best."""
    sqrt = math.sqrt
    for bound, vx, vy in entries:
        if bound >= best:
            break  # sorted by bound: no later vertex of this list can be nearer
        rx, ry = vx - px, vy - py
        d = sqrt(rx * rx + ry * ry)
        if d < best and c * rx + s * ry >= d * cos_aperture:
            best = d
    return best


@lru_cache(maxsize=32)
def _shared(key: bytes) -> VertexIndex:
    return VertexIndex(np.frombuffer(key, dtype=float).reshape(-1, 2))


def shared_vertex_index(vertices: np.ndarray) -> VertexIndex:
    """The index of these vertices, one per distinct vertex set in the process (read-only once built)."""
    return _shared(np.ascontiguousarray(vertices, dtype=float).reshape(-1, 2).tobytes())
