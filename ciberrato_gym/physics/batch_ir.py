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
REACH = 2.5  # candidates within this of a cell; a sensor whose rays find nothing nearer falls back
_MARGIN = 1e-6  # far more than any rounding of the distances and cell lookups involved
_TOUCH = 1e-9  # a sensor this near an edge's line, between its ends, goes the per-sensor way
_HALF_DIAGONAL = CELL * math.sqrt(0.5)
CHUNK = 64  # sensors per array pass: the (sensors × 3 rays × edges) temporaries stay in cache


class BatchIR:
    """IR cone distances of lone robots (no other robot in their simulator) in one world."""

    def __init__(self, world: World, reach: float = REACH) -> None:
        self.world = world
        self.reach = reach
        self.length = world.ray_length
        self.cos_aperture = world.vertex_index.cos_aperture
        segments = [s for s in world.space.shapes if isinstance(s, pymunk.Segment)]
        # One NaN edge and vertex pad the candidate lists: every comparison with NaN is False.
        nan = [math.nan]
        self._ax = np.array([s.a.x for s in segments] + nan)
        self._ay = np.array([s.a.y for s in segments] + nan)
        self._bx = np.array([s.b.x for s in segments] + nan)
        self._by = np.array([s.b.y for s in segments] + nan)
        self._nx = np.array([s.normal.x for s in segments] + nan)
        self._ny = np.array([s.normal.y for s in segments] + nan)
        vertices = np.asarray(world.vertices, dtype=float).reshape(-1, 2)
        self._vx = np.append(vertices[:, 0], math.nan)
        self._vy = np.append(vertices[:, 1], math.nan)
        xs = np.concatenate([self._ax[:-1], self._bx[:-1]])
        ys = np.concatenate([self._ay[:-1], self._by[:-1]])
        self.x0, self.y0 = float(xs.min()), float(ys.min())
        self.nx = max(1, math.ceil((float(xs.max()) - self.x0) / CELL))
        self.ny = max(1, math.ceil((float(ys.max()) - self.y0) / CELL))
        self._edges, self._vertices = self._candidates(len(segments), vertices)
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
        ex, ey = bx - ax, by - ay
        t = np.clip(((px - ax) * ex + (py - ay) * ey) / np.maximum(ex * ex + ey * ey, 1e-300), 0.0, 1.0)
        edge_near = np.hypot(px - (ax + t * ex), py - (ay + t * ey)) <= limit
        vertex_near = np.hypot(px - vertices[None, :, 0], py - vertices[None, :, 1]) <= limit
        return _padded(edge_near, n_edges), _padded(vertex_near, len(vertices))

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
        px, py, c, s = geo[:, 0], geo[:, 1], geo[:, 2], geo[:, 3]
        dirs = np.array(rays).reshape(-1, 3, 2)
        result: list[float] = []
        fallbacks = []
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN pads and non-finite poses
            for lo in range(0, len(sensors), CHUNK):
                part = slice(lo, lo + CHUNK)
                cell, outside = self._cells(px[part], py[part])
                best, touching = self._ray_distances(px[part], py[part], dirs[part], self._edges[cell])
                best = self._vertex_rule(px[part], py[part], c[part], s[part], best, self._vertices[cell])
                fallbacks.append(outside | touching | ~(best < self.reach - _MARGIN))
                result += best.tolist()
        fallback = np.concatenate(fallbacks)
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
        straddles = (dx * say - dy * sax) * (dx * sby - dy * sbx) <= 0.0
        ad = -d
        bd = (dx * nx + dy * ny) - d
        crosses = straddles & (ad * bd < 0.0)
        t = ad / (ad - bd)
        alpha = np.where(crosses & (t < 1.0), t, np.inf).min(axis=2)  # (S, 3)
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


def _padded(near: np.ndarray, pad: int) -> np.ndarray:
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
