"""Target localisation from beacon bearings: a least-squares intersection of bearing lines per beacon.

In C4 2024/25 beacon k stands on target k. Every visible bearing, turned into a world direction
with the heading estimate, is a line through the robot's estimated position; the point nearest
to all of a beacon's lines (in the least-squares sense) is its position, and the cell around it
is where target k must be. The agent uses it to stop visiting cells once every target is located,
and to drive to a located target the ground sensor has not confirmed yet.
"""

from __future__ import annotations

import math

from ciberrato_gym.scoring.cells import relative_cell, relative_centre

from .mapping import Cell

MIN_RAYS = 40
MIN_SPREAD = 0.03  # smallest eigenvalue of the mean normal outer product: the lines must cross
MAX_CELL_OFFSET = 0.6  # the estimate must lie this close to a cell centre (targets sit on centres)


class BeaconLocator:
    """Accumulates A = Σ n nᵀ and b = Σ n nᵀ p over the bearing lines of each beacon."""

    def __init__(self, n_beacons: int) -> None:
        self.sums = [[0.0] * 6 for _ in range(n_beacons)]  # a11, a12, a22, b1, b2, count

    def add(self, k: int, x: float, y: float, world_bearing: float) -> None:
        s, c = math.sin(world_bearing), math.cos(world_bearing)
        nx, ny = -s, c  # the line's normal
        proj = nx * x + ny * y
        acc = self.sums[k]
        acc[0] += nx * nx
        acc[1] += nx * ny
        acc[2] += ny * ny
        acc[3] += nx * proj
        acc[4] += ny * proj
        acc[5] += 1

    def position(self, k: int) -> tuple[float, float] | None:
        """The least-squares position of beacon k, or None while the lines do not pin it down."""
        a11, a12, a22, b1, b2, n = self.sums[k]
        if n < MIN_RAYS:
            return None
        trace, det = (a11 + a22) / n, (a11 * a22 - a12 * a12) / (n * n)
        smallest = trace / 2 - math.sqrt(max(trace * trace / 4 - det, 0.0))
        if smallest < MIN_SPREAD:
            return None
        det *= n * n
        return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det

    def cell(self, k: int) -> Cell | None:
        """The cell of beacon k's target when the estimate is confident and near a cell centre."""
        p = self.position(k)
        if p is None:
            return None
        cell = relative_cell(p[0], p[1])
        cx, cy = relative_centre(cell)
        if math.hypot(p[0] - cx, p[1] - cy) > MAX_CELL_OFFSET:
            return None
        return cell
