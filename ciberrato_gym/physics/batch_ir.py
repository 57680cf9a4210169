"""The IR cone distances of many lone robots in one lab at once, in numpy (spec §5.2).

:func:`~ciberrato_gym.physics.sensors.ir_distances` casts each sensor's three cone rays through
pymunk (Chipmunk's segment query, one call per ray) and walks the vertex index in Python; for N
robots of a vector env that is 12·N pymunk calls a cycle. :class:`BatchIR` computes the same
distances for all the sensors of all the robots with a handful of array operations, bit for bit:

* **Rays.** Each wall edge is a radius-0 Chipmunk segment; a ray a→b hits it at fraction
  ``t = ad / (ad − bd)`` when the edge's end points lie on both sides of the ray
  (``cross(δ, A)·cross(δ, B) ≤ 0``) and the ray's ends on both sides of the edge's line
  (``ad·bd < 0``), with ``A``, ``B`` the end points relative to ``a``, ``δ = b − a``, ``n`` the
  edge's unit normal as Chipmunk stores it, ``d = A·n``, ``ad = −d``, ``bd = δ·n − d``; the
  query keeps the least ``t < 1``. The array code does these IEEE operations in Chipmunk's
  order (additions, products, one division: no rounding differs), so each fraction is
  Chipmunk's. The ray's end is ``a + L·(cos φ, sin φ)`` with the cosines of Python's ``math``
  (numpy's may differ in the last bit), L the world's ray length.
* **Vertices.** The vertex rule is the all-vertex rule the vertex index reproduces
  (``tests/test_speed_exact.py``): the nearest vertex with ``c·rx + s·ry ≥ d·cos 30°`` and
  ``d = √(rx² + ry²)`` below the rays' distance.
* **Culling.** A sensor in a unit cell tests only the edges and vertices within ``reach`` of
  the cell's square. That is exact as long as the rays found something nearer than ``reach``:
  a left-out edge or vertex is farther than that from every point of the cell. A sensor whose
  rays found nothing that near (an open hall), that is outside the grid, or that touches an
  edge (Chipmunk's query answers 0 there before its ray test) is computed by ``ir_distances``'
  own per-sensor path instead.

One caveat, from Chipmunk itself: its bounding-box tree skips a subtree whose box the ray
enters after the best fraction so far, and a box entry is computed by other operations than
the fraction; a ray that hits two edges within an ulp of each other (at a shared corner) can
thus get the larger fraction from pymunk, a distance one ulp apart (which the 0.1 rounding of
the IR value hides unless it falls on a rounding boundary). The exactness tests have never met one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
import pymunk

from ..constants import IR_APERTURE, ROBOT_RADIUS
from .world import World

CELL = 1.0  # arena units: a corridor is 2 wide
REACH = (
    4.0  # candidates within this of a cell; sensors whose rays find nothing nearer fall back (2.5: 1 in 7 in a C4 run)
)
_MARGIN = 1e-6  # far more than any rounding of the distances and cell lookups involved
_TOUCH = 1e-9  # a sensor this near an edge's line, between its ends, goes the per-sensor way
_HALF_DIAGONAL = CELL * math.sqrt(0.5)
CHUNK = 128  # sensors per array pass: the (sensors × 3 rays × edges) temporaries stay in cache


class BatchIR:
    """IR cone distances of lone robots (no other robot in their simulator) in one world."""

    #: Fewer robots than this are better served by ``ir_distances`` one by one (measured: the
    #: array passes' fixed cost equals 12 robots' scalar rays and vertex walks).
    min_batch = 16

    def __init__(self, world: World, reach: float = REACH) -> None:
        self.world = world
        self.reach = reach
        self.length = world.ray_length
        self.cos_aperture = world.vertex_index.cos_aperture
        segments = [s for s in world.space.shapes if isinstance(s, pymunk.Segment)]
        self._ax, self._ay, self._bx, self._by, self._nx, self._ny = segment_table(segments)
        vertices = np.asarray(world.vertices, dtype=float).reshape(-1, 2)
        self._vx = np.append(vertices[:, 0], math.nan)
        self._vy = np.append(vertices[:, 1], math.nan)
        xs = np.concatenate([self._ax[:-1], self._bx[:-1]])
        ys = np.concatenate([self._ay[:-1], self._by[:-1]])
        self.x0, self.y0 = float(xs.min()), float(ys.min())
        self.nx = max(1, math.ceil((float(xs.max()) - self.x0) / CELL))
        self.ny = max(1, math.ceil((float(ys.max()) - self.y0) / CELL))
        self._edges, self._vertices = self._candidates(len(segments), vertices)
        self._edge_counts = (self._edges != len(segments)).sum(axis=1)  # real entries per cell
        self._vertex_counts = (self._vertices != len(vertices)).sum(axis=1)
        self.last_fallbacks = 0  # sensors of the last call computed the per-sensor way

    def _candidates(self, n_edges: int, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per cell, the edges and vertices within reach of its square (padded with the NaN one).

        Conservative: within reach + half a diagonal (+ margin) of the cell's centre.
        """
        cx = self.x0 + (np.arange(self.nx) + 0.5) * CELL
        cy = self.y0 + (np.arange(self.ny) + 0.5) * CELL
        px, py = np.meshgrid(cx, cy)  # row iy, column ix: cell index iy * nx + ix
        px, py = px.reshape(-1, 1), py.reshape(-1, 1)
        limit = self.reach + _HALF_DIAGONAL + _MARGIN
        ax, ay, bx, by = (v[None, :n_edges] for v in (self._ax, self._ay, self._bx, self._by))
        edge_near = point_segment_distances(px, py, ax, ay, bx, by) <= limit
        vertex_near = np.hypot(px - vertices[None, :, 0], py - vertices[None, :, 1]) <= limit
        return left_packed(edge_near, n_edges), left_packed(vertex_near, len(vertices))

    def distances(self, poses: Sequence[tuple[float, float, float]], angles: Sequence[float]) -> list[list[float]]:
        """The cone distance of each sensor (mounted at ``angles``, radians) of each robot pose
        ``(x, y, theta)``: what ``ir_distances(world, x, y, theta, angles)`` returns."""
        n_s = len(angles)
        sensors = []  # (px, py, c, s, phi) per sensor, robot by robot
        rays = []  # (cos, sin) of the three rays per sensor
        cos, sin = math.cos, math.sin
        for x, y, theta in poses:
            for alpha in angles:
                phi = theta + alpha
                c, s = cos(phi), sin(phi)
                sensors.append((x + ROBOT_RADIUS * c, y + ROBOT_RADIUS * s, c, s, phi))
                right, left = phi + IR_APERTURE, phi - IR_APERTURE
                rays.append((c, s, cos(right), sin(right), cos(left), sin(left)))
        if not sensors:
            return [[] for _ in poses]
        geo = np.array(sensors)
        px, py, cos_phi, sin_phi = geo[:, 0], geo[:, 1], geo[:, 2], geo[:, 3]
        dirs = np.array(rays).reshape(-1, 3, 2)
        n = len(sensors)
        best = np.empty(n)
        fallback = np.empty(n, dtype=np.bool_)
        cell, outside = self._cells(px, py)
        # Sensors in cells with few candidates go together: each pass is as wide as its own
        # cells' longest list (the tables are left-packed), not the lab's.
        order = np.argsort(self._edge_counts[cell], kind="stable")
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN pads and non-finite poses
            for lo in range(0, n, CHUNK):
                part = order[lo : lo + CHUNK]
                cells = cell[part]
                edges = self._edges[cells, : max(1, int(self._edge_counts[cells].max()))]
                vertices = self._vertices[cells, : max(1, int(self._vertex_counts[cells].max()))]
                ppx, ppy = px[part], py[part]
                rays_best, touching = self._ray_distances(ppx, ppy, dirs[part], edges)
                found = self._vertex_rule(ppx, ppy, cos_phi[part], sin_phi[part], rays_best, vertices)
                best[part] = found
                fallback[part] = outside[part] | touching | ~(found < self.reach - _MARGIN)
        result: list[float] = best.tolist()
        slow = np.flatnonzero(fallback).tolist()
        for k in slow:
            result[k] = self._one_sensor(*sensors[k])
        self.last_fallbacks = len(slow)
        return [result[i : i + n_s] for i in range(0, len(result), n_s)]

    def _cells(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each sensor's cell index, and whether it lies outside the grid (or is not finite)."""
        ix = np.floor((px - self.x0) / CELL)
        iy = np.floor((py - self.y0) / CELL)
        inside = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        cell = np.where(inside, iy * self.nx + ix, 0).astype(np.intp)
        return cell, ~inside

    def _ray_distances(
        self, px: np.ndarray, py: np.ndarray, dirs: np.ndarray, edges: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Min over each sensor's three rays of (first-hit fraction × L), and which sensors touch an edge."""
        a_x, a_y = px[:, None], py[:, None]
        sax, say = self._ax[edges] - a_x, self._ay[edges] - a_y  # the edge's ends relative to a
        sbx, sby = self._bx[edges] - a_x, self._by[edges] - a_y
        nx, ny = self._nx[edges], self._ny[edges]
        d = sax * nx + say * ny
        touching = ((np.abs(d) <= _TOUCH) & (sax * sbx + say * sby <= _TOUCH)).any(axis=1)
        length = self.length
        end_x = a_x + length * dirs[:, :, 0]  # (S, 3): a + L·(cos, sin), as the scalar code builds b
        end_y = a_y + length * dirs[:, :, 1]
        dx, dy = (end_x - a_x)[:, :, None], (end_y - a_y)[:, :, None]  # δ = b − a
        sax, say, sbx, sby = sax[:, None], say[:, None], sbx[:, None], sby[:, None]
        nx, ny, d = nx[:, None], ny[:, None], d[:, None]
        crosses = dx * say - dy * sax, dx * sby - dy * sbx
        alpha = chipmunk_fractions(*crosses, nx, ny, d, dx, dy).min(axis=2)  # (S, 3)
        return (alpha * length).min(axis=1), touching

    def _vertex_rule(
        self, px: np.ndarray, py: np.ndarray, c: np.ndarray, s: np.ndarray, best: np.ndarray, vertices: np.ndarray
    ) -> np.ndarray:
        """min(best, the nearest candidate vertex inside each sensor's cone)."""
        rx, ry = self._vx[vertices] - px[:, None], self._vy[vertices] - py[:, None]
        dist = np.sqrt(rx * rx + ry * ry)
        inside = c[:, None] * rx + s[:, None] * ry >= dist * self.cos_aperture
        nearest = np.where(inside & (dist < best[:, None]), dist, np.inf).min(axis=1)
        return np.minimum(best, nearest)

    def _one_sensor(self, px: float, py: float, c: float, s: float, phi: float) -> float:
        """The scalar path of ``ir_distances`` for one sensor (rays through pymunk, vertex index)."""
        world = self.world
        return world.vertex_index.nearest_in_cone(px, py, c, s, world.cone_ray_distance(px, py, phi, IR_APERTURE))


def point_segment_distances(
    px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray
) -> np.ndarray:
    """Euclidean distance from points p to segments a–b, broadcast (not Chipmunk's operations:
    for culling and for decisions with a margin)."""
    ex, ey = bx - ax, by - ay
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / np.maximum(ex * ex + ey * ey, 1e-300), 0.0, 1.0)
    return np.hypot(px - (ax + t * ex), py - (ay + t * ey))


def segment_table(segments: Sequence[pymunk.Segment]) -> tuple[np.ndarray, ...]:
    """Each edge's ends a, b and unit normal n as Chipmunk stores them: six arrays ``ax, ay, bx,
    by, nx, ny`` with one NaN edge appended, which pads candidate lists (every comparison with
    NaN is False)."""
    nan = [math.nan]
    return tuple(
        np.array([value for s in segments for value in (getattr(s, end).x, getattr(s, end).y)][axis::2] + nan)
        for end in ("a", "b", "normal")
        for axis in (0, 1)
    )


def chipmunk_fractions(
    cross_a: np.ndarray,
    cross_b: np.ndarray,
    nx: np.ndarray,
    ny: np.ndarray,
    d: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
) -> np.ndarray:
    """Chipmunk's radius-0 segment-vs-edge test in its own IEEE operations: the fraction ``t``
    along a→b (δ = b − a) where it crosses the edge with ends ``A``, ``B`` relative to a,
    normal n and ``d = A·n``, else ``inf`` (no crossing, or ``t`` not below 1). ``cross_a`` is
    ``δx·Ay − δy·Ax``, ``cross_b`` the same of B (the ends on both sides of the segment)."""
    straddles = cross_a * cross_b <= 0.0
    ad = -d
    bd = (dx * nx + dy * ny) - d
    t = ad / (ad - bd)
    return np.where(straddles & (ad * bd < 0.0) & (t < 1.0), t, np.inf)


def left_packed(near: np.ndarray, pad: int) -> np.ndarray:
    """Row k: the column indices where ``near[k]`` is True, padded with ``pad`` to one width."""
    counts = near.sum(axis=1)
    width = max(1, int(counts.max()) if len(counts) else 1)
    table = np.full((near.shape[0], width), pad, dtype=np.intp)
    for k, row in enumerate(near):
        found = np.flatnonzero(row)
        table[k, : len(found)] = found
    return table


@lru_cache(maxsize=32)
def _shared(world: World) -> BatchIR:
    return BatchIR(world)


def batch_ir(world: World) -> BatchIR:
    """The kernel of ``world``, built once per world (N sub-envs of a vector env share it)."""
    return _shared(world)
