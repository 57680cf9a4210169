"""A row index of the polygon vertices, for the IR cone's vertex rule (spec §5.2).

The vertex rule takes, for each sensor, the nearest polygon vertex whose bearing lies inside
the cone. A vertex can only change a sensor's distance if it is nearer than what the cone's
rays already found, so the sensors cast their rays first and ask this index only for the
vertices in the square of half-side "best distance so far" around the sensor: rows of unit
height hold their vertices sorted by x, so a query is a few bisections, not a pass over every
corner of the lab. The distance and cone test are the same float operations, in the same
order, as the all-vertex rule, so the result is identical bit for bit (tests/test_speed_exact.py).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right

import numpy as np

ROW_HEIGHT = 1.0  # one row per arena unit: a corridor is 2 units, so a query spans few rows
# Widen each query by far more than a rounding error, so no vertex that the float test could
# accept is left out by the box (a wider box only costs a few more exact tests).
_MARGIN = 1e-6


class VertexIndex:
    """The vertices bucketed in horizontal rows, each row sorted by x."""

    def __init__(self, vertices: np.ndarray) -> None:
        points = [(float(x), float(y)) for x, y in vertices.reshape(-1, 2)]
        self.all = points
        self.y0 = min((y for _, y in points), default=0.0)
        rows: dict[int, list[tuple[float, float]]] = {}
        for p in points:
            rows.setdefault(self._row(p[1]), []).append(p)
        self.rows_count = max(rows, default=-1) + 1
        self._rows: list[list[tuple[float, float]]] = [sorted(rows.get(r, [])) for r in range(self.rows_count)]
        self._xs: list[list[float]] = [[x for x, _ in row] for row in self._rows]

    def _row(self, y: float) -> int:
        # Monotonic in y (floor of a rounded, increasing expression), so a y range maps to a
        # contiguous row range that contains the rows of every y inside it.
        return math.floor((y - self.y0) / ROW_HEIGHT)

    def nearest_in_cone(self, px: float, py: float, c: float, s: float, cos_aperture: float, best: float) -> float:
        """min(``best``, distance to the nearest vertex inside the cone at (px, py), direction (c, s)).

        The cone test is the all-vertex rule's: a vertex at offset (rx, ry) and distance
        d = √(rx² + ry²) is inside when c·rx + s·ry ≥ d·cos(aperture).
        """
        if best == math.inf:
            candidates = [self.all]
        else:
            reach = best + _MARGIN
            lo_row = max(self._row(py - reach), 0)
            hi_row = min(self._row(py + reach), self.rows_count - 1)
            candidates = []
            for r in range(lo_row, hi_row + 1):
                xs = self._xs[r]
                lo, hi = bisect_left(xs, px - reach), bisect_right(xs, px + reach)
                if lo < hi:
                    candidates.append(self._rows[r][lo:hi])
        sqrt = math.sqrt
        for row in candidates:
            for vx, vy in row:
                rx, ry = vx - px, vy - py
                d = sqrt(rx * rx + ry * ry)
                if d < best and c * rx + s * ry >= d * cos_aperture:
                    best = d
        return best
