"""The return graph of the competitive score (spec §8.6.1): the distance from a robot's start to
its position, as the official simulator measures it for the return term of modes 0, 2 and 3.

The construction is the spec's, step by step:

* the walls are those of Height > 0 and the outer border; a corner is *convex* when the signed
  turn from the edge to the previous corner to the edge to the next one is negative
  (:func:`convex_corners`);
* a segment is *free* for the robot (``reachableRobot``, :meth:`ReturnGraph.reachable`) when
  both ends keep 0.999·R from every wall and neither it nor its two copies shifted sideways by
  ±0.999·R hits a wall before its end;
* the *base graph* joins every ordered pair of convex corners by the free ones of their two
  parallel and two crossing tangents (circles of radius R around the corners); nodes are exact
  (x, y) points tagged with their corner, and the nodes of one corner are joined both ways by
  arcs of radius R around it (:func:`arc_length`);
* every grid position is a *start point*, linked to the free tangent points of every convex
  corner;
* the robot's current point is linked the same way (tangent point → point, and start → point
  when that segment is free), in the cycle it is needed only;
* the distance is Dijkstra's from the start node (0 at the start itself, ``FLT_MAX`` without a
  path).

The base graph and the start points are built once, on the first query (only a robot that
starts a return needs them), and one Dijkstra per start gives every node's distance. A cycle's
query then adds nothing to the graph: the current point's distance is the smallest, over its
tangent points t, of (the best distance to a node of t's corner plus the arc from it to t) plus
|t − p|. Arcs around one corner measure along the circle cut at the edge to the previous
corner, so an arc through a third node of the corner is never shorter: that minimum is exactly
what Dijkstra finds once t and p are inserted. Only the candidates that could beat the best so
far are tested for freedom, cheapest first.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..constants import REACHABLE_ROBOT_CLEARANCE, ROBOT_RADIUS
from ..physics.world import World

Point = tuple[float, float]
R = ROBOT_RADIUS
CLEARANCE = REACHABLE_ROBOT_CLEARANCE * ROBOT_RADIUS
FLT_MAX = float(np.finfo(np.float32).max)  # C's MAXFLOAT: the distance when there is no path
_TWO_PI = 2.0 * math.pi
_START = -1  # the corner tag of a start point


@dataclass(frozen=True)
class Corner:
    """A convex wall corner and ``gamma``, the angle of its edge to the previous corner."""

    x: float
    y: float
    gamma: float


def _wrap(angle: float) -> float:
    """Into (−π, π] by one ±2π correction."""
    if angle > math.pi:
        return angle - _TWO_PI
    if angle <= -math.pi:
        return angle + _TWO_PI
    return angle


def convex_corners(polygons: Iterable[Sequence[Point]]) -> list[Corner]:
    """The convex corners, polygon by polygon in the order given (§8.6.1's signed-turn rule)."""
    out = []
    for corners in polygons:
        n = len(corners)
        for k, (x, y) in enumerate(corners):
            (px, py), (nx, ny) = corners[k - 1], corners[(k + 1) % n]
            gamma = math.atan2(py - y, px - x)
            if _wrap(math.atan2(ny - y, nx - x) - gamma) < 0:
                out.append(Corner(x, y, gamma))
    return out


def arc_length(alpha: float, beta: float, gamma: float) -> float:
    """The arc of radius R between the angles α and β around a corner that avoids γ (§8.6.1)."""
    diff = abs(alpha - beta)
    arc = R * (_TWO_PI - diff) if min(alpha, beta) < gamma < max(alpha, beta) else R * diff
    return max(arc, 0.0)


def _arcs(alpha: np.ndarray | float, beta: np.ndarray, gamma: np.ndarray | float) -> np.ndarray:
    """:func:`arc_length` elementwise."""
    diff = np.abs(alpha - beta)
    between = (np.minimum(alpha, beta) < gamma) & (gamma < np.maximum(alpha, beta))
    return np.maximum(np.where(between, R * (_TWO_PI - diff), R * diff), 0.0)


def _rot(ux: float, uy: float, angle: float) -> Point:
    c, s = math.cos(angle), math.sin(angle)
    return ux * c - uy * s, ux * s + uy * c


def tangent_candidates(ci: Point, cf: Point) -> list[tuple[Point, Point]]:
    """The base graph's candidate segments from corner ci to corner cf: the two parallel
    tangents, then (when the circles are apart, R < |cf − ci|/2) the two crossing ones."""
    dx, dy = cf[0] - ci[0], cf[1] - ci[1]
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    out = []
    for nx, ny in ((-uy, ux), (uy, -ux)):  # u rotated by +90° and −90°
        out.append(((ci[0] + R * nx, ci[1] + R * ny), (cf[0] + R * nx, cf[1] + R * ny)))
    if R < length / 2:
        a = math.acos(R / (length / 2))
        for angle in (a, -a):
            rx, ry = _rot(ux, uy, angle)
            out.append(((ci[0] + R * rx, ci[1] + R * ry), (cf[0] - R * rx, cf[1] - R * ry)))
    return out


def tangent_points(p: Point, c: Point) -> list[Point]:
    """The two points where the lines from p touch the circle of radius R around corner c."""
    dx, dy = p[0] - c[0], p[1] - c[1]
    length = math.hypot(dx, dy)
    if length < R:  # p inside the circle: no tangent (a robot never is, §4)
        return []
    a = math.acos(R / length)
    ux, uy = dx / length, dy / length
    return [(c[0] + R * rx, c[1] + R * ry) for rx, ry in (_rot(ux, uy, a), _rot(ux, uy, -a))]


@dataclass
class _Field:
    """Dijkstra's distances from one start, per corner: the reached nodes' angles and distances."""

    corners: np.ndarray  # indices of the corners with a reached node
    cx: np.ndarray
    cy: np.ndarray
    gamma: np.ndarray
    segment: np.ndarray  # where each of those corners' nodes begin in the flat arrays
    owner: np.ndarray  # per node: its position in ``corners``
    angle: np.ndarray
    dist: np.ndarray


class ReturnGraph:
    """§8.6.1's graph over one lab, with the given start points (the grid positions)."""

    def __init__(self, world: World, starts: Iterable[Point] = ()) -> None:
        self.world = world
        polygons = (world.lab.border, *(wall.corners for wall in world.solid_walls))
        self.corners = convex_corners(polygons)
        self._starts: dict[Point, int] = {}  # start point → its node
        self._pending = list(dict.fromkeys(starts))
        self._built = False
        self._xy: list[Point] = []
        self._tag: list[int] = []  # the node's corner, or _START
        self._index: dict[Point, int] = {}
        self._links: list[list[tuple[int, float]]] = []
        self._clear: dict[Point, bool] = {}
        self._groups: list[tuple[np.ndarray, np.ndarray]] | None = None
        self._fields: dict[Point, _Field] = {}

    # --- reachableRobot ---------------------------------------------------------------------

    def _clear_of_walls(self, p: Point) -> bool:
        ok = self._clear.get(p)
        if ok is None:
            ok = self._clear[p] = self.world.edge_distance(p[0], p[1], CLEARANCE) >= CLEARANCE
        return ok

    def reachable(self, i: Point, f: Point) -> bool:
        """``reachableRobot(i, f)``: both ends clear of the walls and three free rays (§8.6.1)."""
        if not (self._clear_of_walls(i) and self._clear_of_walls(f)):
            return False
        blocked = self.world.segment_blocked
        if blocked(i, f):
            return False
        dx, dy = f[0] - i[0], f[1] - i[1]
        length = math.hypot(dx, dy)
        sx, sy = -dy / length * CLEARANCE, dx / length * CLEARANCE
        return not (
            blocked((i[0] + sx, i[1] + sy), (f[0] + sx, f[1] + sy))
            or blocked((i[0] - sx, i[1] - sy), (f[0] - sx, f[1] - sy))
        )

    # --- building ---------------------------------------------------------------------------

    def _node(self, p: Point, tag: int) -> int:
        """The node at exactly p, created with ``tag`` if new (the first tag stays)."""
        node = self._index.get(p)
        if node is None:
            node = self._index[p] = len(self._xy)
            self._xy.append(p)
            self._tag.append(tag)
            self._links.append([])
            self._groups = None
        return node

    def _build(self) -> None:
        """The base graph. A candidate of (cf, ci) is the reverse of one of (ci, cf), with the
        same nodes, so each unordered pair is tested once and linked both ways."""
        corners = [(c.x, c.y) for c in self.corners]
        for i, ci in enumerate(corners):
            for j in range(i + 1, len(corners)):
                cf = corners[j]
                if ci == cf:  # two walls sharing a corner: no direction between them
                    continue
                for a, b in tangent_candidates(ci, cf):
                    if self.reachable(a, b):
                        na, nb = self._node(a, i), self._node(b, j)
                        w = math.dist(a, b)
                        self._links[na].append((nb, w))
                        self._links[nb].append((na, w))
        self._built = True

    def _add_start(self, p: Point) -> int:
        start = self._node(p, _START)
        self._starts[p] = start
        for k, c in enumerate(self.corners):
            for t in tangent_points(p, (c.x, c.y)):
                if self.reachable(p, t):
                    self._links[start].append((self._node(t, k), math.dist(t, p)))
        return start

    def _start_node(self, p: Point) -> int:
        if not self._built:
            self._build()
            for q in self._pending:
                self._add_start(q)
        node = self._starts.get(p)
        return self._add_start(p) if node is None else node

    def _corner_groups(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per corner: its nodes and their angles seen from it."""
        if self._groups is None:
            members: list[list[int]] = [[] for _ in self.corners]
            for node, tag in enumerate(self._tag):
                if tag != _START:
                    members[tag].append(node)
            groups = []
            for c, nodes in zip(self.corners, members):
                angles = [math.atan2(self._xy[n][1] - c.y, self._xy[n][0] - c.x) for n in nodes]
                groups.append((np.array(nodes, dtype=np.intp), np.array(angles, dtype=float)))
            self._groups = groups
        return self._groups

    # --- distances --------------------------------------------------------------------------

    def _dijkstra(self, source: int) -> np.ndarray:
        """Distances from ``source`` over the links and the arcs of every corner."""
        groups = self._corner_groups()
        angle = np.zeros(len(self._xy))
        for nodes, angles in groups:
            angle[nodes] = angles
        dist = np.full(len(self._xy), math.inf)
        dist[source] = 0.0
        done = np.zeros(len(self._xy), dtype=bool)
        heap = [(0.0, source)]
        while heap:
            d, v = heapq.heappop(heap)
            if done[v]:
                continue
            done[v] = True
            for w, length in self._links[v]:
                nd = d + length
                if nd < dist[w]:
                    dist[w] = nd
                    heapq.heappush(heap, (nd, w))
            tag = self._tag[v]
            if tag == _START:
                continue
            nodes, angles = groups[tag]
            nd_arr = d + _arcs(angle[v], angles, self.corners[tag].gamma)
            better = nd_arr < dist[nodes]
            for w, nd in zip(nodes[better].tolist(), nd_arr[better].tolist()):
                dist[w] = nd
                heapq.heappush(heap, (nd, w))
        return dist

    def _field(self, start: Point) -> _Field:
        field = self._fields.get(start)
        if field is not None:
            return field
        dist = self._dijkstra(self._start_node(start))
        kept, angles, dists, owner, segment = [], [], [], [], []
        count = 0
        for k, (nodes, node_angles) in enumerate(self._corner_groups()):
            reached = np.isfinite(dist[nodes])
            if not reached.any():
                continue
            segment.append(count)
            count += int(reached.sum())
            owner.append(np.full(int(reached.sum()), len(kept)))
            kept.append(k)
            angles.append(node_angles[reached])
            dists.append(dist[nodes][reached])
        cs = [self.corners[k] for k in kept]
        field = _Field(
            corners=np.array(kept, dtype=np.intp),
            cx=np.array([c.x for c in cs]),
            cy=np.array([c.y for c in cs]),
            gamma=np.array([c.gamma for c in cs]),
            segment=np.array(segment, dtype=np.intp),
            owner=np.concatenate(owner) if owner else np.zeros(0, dtype=np.intp),
            angle=np.concatenate(angles) if angles else np.zeros(0),
            dist=np.concatenate(dists) if dists else np.zeros(0),
        )
        self._fields[start] = field
        return field

    def distance(self, start: Point, p: Point) -> float:
        """The graph distance from ``start`` to ``p`` (double); ``FLT_MAX`` when there is no path."""
        if p == start:
            return 0.0
        best = math.dist(start, p) if self.reachable(start, p) else math.inf
        field = self._field(start)
        for total, t in self._candidates(field, p):
            if total >= best:
                break
            if self.reachable(t, p):
                best = total
                break
        return FLT_MAX if math.isinf(best) else best

    def _candidates(self, field: _Field, p: Point) -> list[tuple[float, Point]]:
        """(distance through t, t) for p's tangent points t at every reached corner, cheapest first."""
        if len(field.corners) == 0:
            return []
        px, py = p
        dx, dy = px - field.cx, py - field.cy
        length = np.hypot(dx, dy)
        inside = length < R
        with np.errstate(invalid="ignore", divide="ignore"):
            a = np.arccos(R / length)
            ux, uy = dx / length, dy / length
        out: list[tuple[float, Point]] = []
        for sign in (1.0, -1.0):
            c, s = np.cos(sign * a), np.sin(sign * a)
            tx = field.cx + R * (ux * c - uy * s)
            ty = field.cy + R * (ux * s + uy * c)
            theta = np.arctan2(ty - field.cy, tx - field.cx)
            via = field.dist + _arcs(field.angle, theta[field.owner], field.gamma[field.owner])
            total = np.minimum.reduceat(via, field.segment) + np.hypot(px - tx, py - ty)
            total[inside] = math.inf
            out.extend(zip(total.tolist(), zip(tx.tolist(), ty.tolist())))
        out.sort(key=lambda item: item[0])
        return out
