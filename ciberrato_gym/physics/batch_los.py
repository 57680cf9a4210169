"""The beacons' line of sight (spec §5.5) of many robots in one lab at once, in numpy.

``Robot.update_sensors`` asks ``World.segment_blocked(robot, beacon, filter)`` per beacon: one
pymunk segment query (Chipmunk's ``cpSpaceSegmentQueryFirst``) through the walls at least as
high as the beacon. :class:`BatchLOS` answers the same question for N robots with array
operations, exactly:

* **The per-edge test** is Chipmunk's radius-0 segment test in its own IEEE operations
  (:func:`~ciberrato_gym.physics.batch_ir.chipmunk_fractions`), so an edge the query visits
  hits here if and only if it hits there; the query can only find hits among those.
* **Its spatial index** skips a subtree whose box the segment misses. A hit that is robustly
  inside its edge (both end points clearly on either side of the segment, the fraction clearly
  inside (0, 1)) lies robustly inside the edge's box and every box above it, so the query
  visits that edge or has already found another hit: blocked either way. A robot whose only
  hits are not robust, or whose centre lies on a candidate edge (the query's point test
  answers a hit there first), is asked through pymunk instead.
* **Culling.** A segment from a point within h of a cell's centre c to the beacon B stays
  within h of the segment c→B, so per cell only the edges within h (+ margin) of c→B are
  candidates, among those the beacon's height filter selects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pymunk

from .batch_ir import CELL, chipmunk_fractions, left_packed, point_segment_distances, segment_table
from .world import World

_HALF_DIAGONAL = CELL * math.sqrt(0.5)
_MARGIN = 1e-6
# A cross product, fraction or centre-to-edge-line distance this near its boundary goes to pymunk:
# far above the rounding of coordinates below 10^3 (~10^-10), far below any real clearance.
_ROBUST = 1e-7
CHUNK = 256  # robots per array pass


class BatchLOS:
    """Which beacons each of many robots cannot see (walls in the way), in one world."""

    #: Fewer robots than this are better served by pymunk one by one (measured in a C4 lab with
    #: 4 beacons: even at 128 robots, 10 µs a robot either way).
    min_batch = 192

    def __init__(self, world: World) -> None:
        self.world = world
        segments = [s for s in world.space.shapes if isinstance(s, pymunk.Segment)]
        self._stacked = np.array(segment_table(segments))  # rows ax, ay, bx, by, nx, ny; NaN-padded
        ax, ay, bx, by = self._stacked[:4, :-1]
        xs, ys = np.concatenate([ax, bx]), np.concatenate([ay, by])
        self.x0, self.y0 = float(xs.min()), float(ys.min())
        self.nx = max(1, math.ceil((float(xs.max()) - self.x0) / CELL))
        self.ny = max(1, math.ceil((float(ys.max()) - self.y0) / CELL))
        cx = self.x0 + (np.arange(self.nx) + 0.5) * CELL
        cy = self.y0 + (np.arange(self.ny) + 0.5) * CELL
        gx, gy = np.meshgrid(cx, cy)  # row iy, column ix: cell index iy * nx + ix
        centres = np.stack([gx.reshape(-1), gy.reshape(-1)], axis=1)
        self.beacons = [(bx, by) for bx, by, _ in world.beacon_sights]
        self.filters = [flt for _, _, flt in world.beacon_sights]
        # Per beacon: per cell the candidate edges (left-packed, padded with the NaN edge) and their counts.
        self._tables: list[tuple[np.ndarray, np.ndarray] | None] = []
        for (bx_, by_), flt in zip(self.beacons, self.filters):
            if flt is None:  # no wall that high: never blocked
                self._tables.append(None)
                continue
            selected = np.array([(s.filter.categories & flt.mask) != 0 for s in segments])
            near = _segment_distances(centres, (bx_, by_), ax, ay, bx, by) <= _HALF_DIAGONAL + _MARGIN
            table = left_packed(near & selected[None, :], len(segments))
            self._tables.append((table, (table != len(segments)).sum(axis=1)))
        self.last_fallbacks = 0  # (robot, beacon) pairs of the last call asked through pymunk

    def blocked(self, points: Sequence[tuple[float, float]]) -> list[list[bool]]:
        """Per point (a robot's centre), per beacon: ``world.segment_blocked(point, beacon, filter)``
        with the beacon's height filter (``False`` where no wall is that high)."""
        n = len(points)
        out = np.zeros((n, len(self.beacons)), dtype=np.bool_)
        if n == 0:
            return []
        xy = np.array(points, dtype=float).reshape(n, 2)
        px, py = xy[:, 0], xy[:, 1]
        ix, iy = np.floor((px - self.x0) / CELL), np.floor((py - self.y0) / CELL)
        inside = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        cell = np.where(inside, iy * self.nx + ix, 0).astype(np.intp)
        slow: list[tuple[int, int]] = []
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN pads and non-finite points
            for b, tables in enumerate(self._tables):
                if tables is None:
                    continue
                table, counts = tables
                # Robots in cells with few candidates go together: each pass is only as wide as
                # its own cells' longest list (the tables are left-packed).
                order = np.argsort(counts[cell], kind="stable")
                for lo in range(0, n, CHUNK):
                    part = order[lo : lo + CHUNK]
                    cells = cell[part]
                    edges = table[cells, : max(1, int(counts[cells].max()))]
                    robust, unsure = self._hits(px[part], py[part], self.beacons[b], edges)
                    out[part, b] = robust
                    unsure |= ~inside[part]
                    slow += [(int(k), b) for k in part[unsure & ~robust]]
        world = self.world
        for k, b in slow:
            out[k, b] = world.segment_blocked(points[k], self.beacons[b], self.filters[b])
        self.last_fallbacks = len(slow)
        return out.tolist()

    def _hits(
        self, px: np.ndarray, py: np.ndarray, beacon: tuple[float, float], edges: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per robot: a robust hit among ``edges`` (blocked for sure), and a hit too near a
        boundary for the array test to decide or a centre (nearly) on an edge's line."""
        ax, ay, bx, by, nx, ny = self._stacked[:, edges]
        a_x, a_y = px[:, None], py[:, None]
        sax, say, sbx, sby = ax - a_x, ay - a_y, bx - a_x, by - a_y  # as Chipmunk offsets the edge
        d = sax * nx + say * ny
        dx, dy = beacon[0] - a_x, beacon[1] - a_y  # δ = b − a
        cross_a, cross_b = dx * say - dy * sax, dx * sby - dy * sbx
        t = chipmunk_fractions(cross_a, cross_b, nx, ny, d, dx, dy)
        clear = (np.abs(cross_a) > _ROBUST) & (np.abs(cross_b) > _ROBUST) & (t > _ROBUST) & (t < 1.0 - _ROBUST)
        unsure = (t < np.inf) & ~clear
        unsure |= np.abs(d) <= _ROBUST  # Chipmunk's point test answers a touch before the segment test
        return clear.any(axis=1), unsure.any(axis=1)


def _segment_distances(
    centres: np.ndarray, beacon: tuple[float, float], ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray
) -> np.ndarray:
    """(cells × edges): distance from each segment centre→beacon to each edge (0 if they cross)."""
    cx, cy = centres[:, 0:1], centres[:, 1:2]
    qx, qy = np.full_like(cx, beacon[0]), np.full_like(cy, beacon[1])
    ends = [
        point_segment_distances(cx, cy, ax, ay, bx, by),
        point_segment_distances(qx, qy, ax, ay, bx, by),
        point_segment_distances(ax, ay, cx, cy, qx, qy),
        point_segment_distances(bx, by, cx, cy, qx, qy),
    ]
    distance = np.minimum.reduce(np.broadcast_arrays(*ends))
    o1 = _orient(cx, cy, qx, qy, ax, ay) * _orient(cx, cy, qx, qy, bx, by)
    o2 = _orient(ax, ay, bx, by, cx, cy) * _orient(ax, ay, bx, by, qx, qy)
    return np.where((o1 <= 0) & (o2 <= 0), 0.0, distance)


def _orient(
    ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray, px: np.ndarray, py: np.ndarray
) -> np.ndarray:
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)
