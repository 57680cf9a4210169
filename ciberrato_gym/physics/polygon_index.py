"""A uniform grid of polygon bounding boxes, for "is this point inside any polygon?" (spec §5.7, §8.5).

The line sensor and the line scorers ask, for a point, whether any wall polygon contains it
(even-odd rule per polygon). A polygon can only contain points of its bounding box, so each
grid cell keeps the polygons whose box meets it, once per lab, and a query runs the exact
inside test on that cell's few polygons instead of all of them. The answer is the same as the
test over every polygon (tests/core/test_speed_exact.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..formats.lab import Point

CELL_SIZE = 0.5  # arena units; line polygons are ~0.2 wide, so a cell meets one to three of them
# The even-odd test's crossing abscissa is computed in floats and can land a few ulps past the
# polygon's extreme x, so each box is widened by far more than that before it is gridded.
_MARGIN = 1e-6

Polygon = tuple[Point, ...]
Contains = Callable[[float, float, Polygon], bool]


class PolygonIndex:
    """Candidate polygons per grid cell; ``inside_any`` runs ``contains`` on a point's cell only."""

    def __init__(self, polygons: Sequence[Polygon], contains: Contains) -> None:
        self.contains = contains
        boxes = [_box(corners) for corners in polygons if corners]
        self.x0 = min((b[0] for b in boxes), default=0.0)
        self.y0 = min((b[1] for b in boxes), default=0.0)
        self.x1 = max((b[2] for b in boxes), default=-1.0)
        self.y1 = max((b[3] for b in boxes), default=-1.0)
        self.nx = self._cell(self.x1, self.x0) + 1 if boxes else 0
        self.ny = self._cell(self.y1, self.y0) + 1 if boxes else 0
        cells: list[list[Polygon]] = [[] for _ in range(self.nx * self.ny)]
        for corners, (bx0, by0, bx1, by1) in zip((c for c in polygons if c), boxes):
            for iy in range(self._cell(by0, self.y0), self._cell(by1, self.y0) + 1):
                for ix in range(self._cell(bx0, self.x0), self._cell(bx1, self.x0) + 1):
                    cells[iy * self.nx + ix].append(corners)
        self._cells: list[tuple[Polygon, ...]] = [tuple(c) for c in cells]

    @staticmethod
    def _cell(v: float, origin: float) -> int:
        # Monotonic in v, so every point of a box falls in one of the box's cells.
        return math.floor((v - origin) / CELL_SIZE)

    def candidates(self, x: float, y: float) -> tuple[Polygon, ...]:
        """The polygons whose (widened) box may contain (x, y); empty outside every box."""
        # The range test also turns away NaN and infinities, which floor cannot take.
        if not (self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1):
            return ()
        return self._cells[self._cell(y, self.y0) * self.nx + self._cell(x, self.x0)]

    def inside_any(self, x: float, y: float) -> bool:
        """Whether any polygon contains (x, y) by ``contains``."""
        contains = self.contains
        return any(contains(x, y, corners) for corners in self.candidates(x, y))


def _box(corners: Polygon) -> tuple[float, float, float, float]:
    xs = [x for x, _ in corners]
    ys = [y for _, y in corners]
    return min(xs) - _MARGIN, min(ys) - _MARGIN, max(xs) + _MARGIN, max(ys) + _MARGIN
