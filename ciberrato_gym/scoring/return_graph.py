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

Most candidate points of the base graph and of the start points lie within 0.999·R of the very
wall whose corner they surround; numpy rules those out (the distance to the corner's own two
edges) before the exact test with pymunk's queries (:class:`~ciberrato_gym.physics.world.World`),
where the build spends its time.

What the official logs settle: with this construction every reference log replays exactly;
without the two shifted rays, 318 of the 601 cycles of ``pc-c2-2122-m0`` differ. Some details
change no logged cycle (the ends' clearance, the γ rule of the arcs, the crossing tangents):
those follow the spec's text.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..constants import REACHABLE_ROBOT_CLEARANCE, ROBOT_RADIUS
from ..physics.world import World

Point = tuple[float, float]
Array = np.ndarray
R = ROBOT_RADIUS
CLEARANCE = REACHABLE_ROBOT_CLEARANCE * ROBOT_RADIUS
FLT_MAX = float(np.finfo(np.float32).max)  # C's MAXFLOAT: the distance when there is no path
_TWO_PI = 2.0 * math.pi
_START = -1  # the corner tag of a start point
PAIRS_PER_BLOCK = 100_000  # corner pairs whose candidates numpy filters at once


@dataclass(frozen=True)
class Corner:
    """A convex wall corner, its neighbours in the polygon, and ``gamma``, the angle of its edge
    to the previous corner."""

    x: float
    y: float
    gamma: float
    prev: Point
    next: Point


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
            prev, nxt = corners[k - 1], corners[(k + 1) % n]
            gamma = math.atan2(prev[1] - y, prev[0] - x)
            if _wrap(math.atan2(nxt[1] - y, nxt[0] - x) - gamma) < 0:
                out.append(Corner(x, y, gamma, prev, nxt))
    return out


def arc_length(alpha: float, beta: float, gamma: float) -> float:
    """The arc of radius R between the angles α and β around a corner that avoids γ (§8.6.1)."""
    return float(_arcs(alpha, np.array(beta), gamma))


def _arcs(alpha: Array | float, beta: Array, gamma: Array | float) -> Array:
    """R·|α − β|, or R·(2π − |α − β|) when γ lies strictly between α and β; at least 0."""
    diff = np.abs(alpha - beta)
    between = (np.minimum(alpha, beta) < gamma) & (gamma < np.maximum(alpha, beta))
    return np.maximum(np.where(between, R * (_TWO_PI - diff), R * diff), 0.0)


def tangent_candidates(ci: tuple[Array, Array], cf: tuple[Array, Array]) -> list[tuple[Array, ...]]:
    """The base graph's four candidate segments from corners ci to corners cf (arrays):
    ``(ax, ay, bx, by, exists)`` for the parallel tangents ci + R·n± → cf + R·n±, then the
    crossing ones ci + R·rot(u, ±a) → cf − R·rot(u, ±a), which exist where R < |cf − ci|/2."""
    (ix, iy), (fx, fy) = ci, cf
    dx, dy = fx - ix, fy - iy
    length = np.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    out: list[tuple[Array, ...]] = []
    always = np.ones(len(ix), dtype=bool)
    for nx, ny in ((-uy, ux), (uy, -ux)):  # u rotated by +90° and −90°
        out.append((ix + R * nx, iy + R * ny, fx + R * nx, fy + R * ny, always))
    apart = length / 2 > R
    with np.errstate(invalid="ignore"):
        a = np.arccos(R / (length / 2))
    for angle in (a, -a):
        rx, ry = ux * np.cos(angle) - uy * np.sin(angle), ux * np.sin(angle) + uy * np.cos(angle)
        out.append((ix + R * rx, iy + R * ry, fx - R * rx, fy - R * ry, apart))
    return out


def tangent_points(p: Point, cx: Array, cy: Array) -> list[tuple[Array, Array]]:
    """The points c + R·rot(unit(p − c), ±a), a = acos(R/|p − c|), where the lines from p touch
    the circles of radius R around the corners (cx, cy); NaN where p is inside a circle."""
    dx, dy = p[0] - cx, p[1] - cy
    length = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.arccos(R / length)
        ux, uy = dx / length, dy / length
    out = []
    for angle in (a, -a):
        c, s = np.cos(angle), np.sin(angle)
        out.append((cx + R * (ux * c - uy * s), cy + R * (ux * s + uy * c)))
    return out


def _segment_distance(qx: Array, qy: Array, ax: Array, ay: Array, bx: Array, by: Array) -> Array:
    """Distance from the points q to the segments a–b."""
    ex, ey = bx - ax, by - ay
    t = np.clip(((qx - ax) * ex + (qy - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    return np.hypot(qx - ax - t * ex, qy - ay - t * ey)


def _pair_blocks(n: int) -> Iterator[tuple[Array, Array]]:
    """The pairs (i, j), i < j < n, in order, in blocks of about ``PAIRS_PER_BLOCK`` (whole rows
    of i), so that a lab of thousands of corners does not need gigabytes at once."""
    i = 0
    while i < n - 1:
        rows = [i]
        count = n - i - 1
        while rows[-1] + 1 < n - 1 and count + n - rows[-1] - 2 <= PAIRS_PER_BLOCK:
            rows.append(rows[-1] + 1)
            count += n - rows[-1] - 1
        first = np.repeat(np.array(rows), [n - k - 1 for k in rows])
        second = np.concatenate([np.arange(k + 1, n) for k in rows])
        yield first, second
        i = rows[-1] + 1


class _CornerArrays:
    """The corners as arrays, for the numpy prefilter."""

    def __init__(self, corners: Sequence[Corner]) -> None:
        self.x = np.array([c.x for c in corners])
        self.y = np.array([c.y for c in corners])
        self.gamma = np.array([c.gamma for c in corners])
        self.prev = np.array([c.prev for c in corners]).reshape(-1, 2).T
        self.next = np.array([c.next for c in corners]).reshape(-1, 2).T

    def clear_of_own_edges(self, qx: Array, qy: Array, idx: Array | slice) -> Array:
        """Whether the points keep 0.999·R from the two edges of their corner (``idx``): a
        necessary condition of reachableRobot's ends, NaN points failing it."""
        x, y = self.x[idx], self.y[idx]
        near = np.minimum(
            _segment_distance(qx, qy, x, y, self.prev[0][idx], self.prev[1][idx]),
            _segment_distance(qx, qy, x, y, self.next[0][idx], self.next[1][idx]),
        )
        return near >= CLEARANCE


@dataclass
class _Field:
    """Dijkstra's distances from one start, for the corners with a reached node: flat arrays of
    those nodes (angle seen from the corner, distance), grouped by corner."""

    cx: Array  # the corners' positions
    cy: Array
    segment: Array  # where each corner's nodes begin in the flat arrays
    owner: Array  # per node: its corner's position in ``cx``, ``cy``
    gamma: Array  # per node: its corner's γ
    angle: Array
    dist: Array


class ReturnGraph:
    """§8.6.1's graph over one lab, with the given start points (the grid positions)."""

    def __init__(self, world: World, starts: Iterable[Point] = ()) -> None:
        self.world = world
        polygons = (world.lab.border, *(wall.corners for wall in world.solid_walls))
        self.corners = convex_corners(polygons)
        self._arrays = _CornerArrays(self.corners)
        self._pending = list(dict.fromkeys(starts))
        self._built = False
        self._starts: dict[Point, int] = {}  # start point → its node
        self._xy: list[Point] = []
        self._tag: list[int] = []  # the node's corner, or _START
        self._index: dict[Point, int] = {}
        self._links: list[list[tuple[int, float]]] = []
        self._groups: list[tuple[Array, Array]] | None = None
        self._fields: dict[Point, _Field] = {}
        self._last: tuple[Point, Point, float] | None = None  # a robot at rest asks the same again

    @property
    def size(self) -> tuple[int, int]:
        """(nodes, directed links) of the graph built so far, arcs not counted."""
        return len(self._xy), sum(len(links) for links in self._links)

    # --- reachableRobot ---------------------------------------------------------------------

    def _clear(self, p: Point) -> bool:
        return self.world.edge_distance(p[0], p[1], CLEARANCE) >= CLEARANCE

    def reachable(self, i: Point, f: Point) -> bool:
        """``reachableRobot(i, f)``: both ends clear of the walls and three free rays (§8.6.1)."""
        return self._clear(i) and self._clear(f) and self._rays_free(i, f)

    def _rays_free(self, i: Point, f: Point) -> bool:
        """The segment and its copies shifted sideways by ±0.999·R hit no wall before their end."""
        blocked = self.world.segment_blocked
        if blocked(i, f):
            return False
        dx, dy = f[0] - i[0], f[1] - i[1]
        length = math.hypot(dx, dy)
        if length == 0:  # a point: nothing to cross
            return True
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
        same nodes, so each unordered pair is tested once and linked both ways; the pairs are
        visited in the order of the ordered ones, so that each node gets its first corner."""
        for first, second, table in self._candidate_tables():
            for pair, _, ax, ay, bx, by in table.T.tolist():
                a, b = (ax, ay), (bx, by)
                if self.reachable(a, b):
                    na, nb = self._node(a, int(first[int(pair)])), self._node(b, int(second[int(pair)]))
                    length = math.dist(a, b)
                    self._links[na].append((nb, length))
                    self._links[nb].append((na, length))
        self._built = True

    def _candidate_tables(self) -> Iterator[tuple[Array, Array, Array]]:
        """Per block of corner pairs (i < j, in order): the pairs' two corners and the table of
        their candidates that pass the numpy prefilter, rows (pair, candidate, ax, ay, bx, by)."""
        cs = self._arrays
        for first, second in _pair_blocks(len(self.corners)):
            distinct = (cs.x[first] != cs.x[second]) | (cs.y[first] != cs.y[second])  # walls can share corners
            first, second = first[distinct], second[distinct]
            rows = []
            candidates = tangent_candidates((cs.x[first], cs.y[first]), (cs.x[second], cs.y[second]))
            for k, (ax, ay, bx, by, exists) in enumerate(candidates):
                ok = exists & cs.clear_of_own_edges(ax, ay, first) & cs.clear_of_own_edges(bx, by, second)
                pairs = np.flatnonzero(ok)
                rows.append(np.stack([pairs, np.full(len(pairs), k), ax[ok], ay[ok], bx[ok], by[ok]]))
            table = np.concatenate(rows, axis=1)
            yield first, second, table[:, np.lexsort((table[1], table[0]))]

    def _add_start(self, p: Point) -> int:
        """A start point: links p → t to its free tangent points t, tagged with their corner."""
        start = self._node(p, _START)
        self._starts[p] = start
        cs = self._arrays
        for tx, ty in tangent_points(p, cs.x, cs.y):
            for k in np.flatnonzero(cs.clear_of_own_edges(tx, ty, slice(None))).tolist():
                t = (float(tx[k]), float(ty[k]))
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

    def _corner_groups(self) -> list[tuple[Array, Array]]:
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

    def _dijkstra(self, source: int) -> Array:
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
                if d + length < dist[w]:
                    dist[w] = d + length
                    heapq.heappush(heap, (d + length, w))
            tag = self._tag[v]
            if tag == _START:
                continue
            nodes, angles = groups[tag]
            via = d + _arcs(angle[v], angles, self.corners[tag].gamma)
            better = via < dist[nodes]
            for w, nd in zip(nodes[better].tolist(), via[better].tolist()):
                dist[w] = nd
                heapq.heappush(heap, (nd, w))
        return dist

    def _field(self, start: Point) -> _Field:
        field = self._fields.get(start)
        if field is None:
            field = self._fields[start] = self._make_field(self._dijkstra(self._start_node(start)))
        return field

    def _make_field(self, dist: Array) -> _Field:
        kept: list[int] = []
        segment: list[int] = []
        owner: list[Array] = []
        angles: list[Array] = []
        dists: list[Array] = []
        count = 0
        for k, (nodes, node_angles) in enumerate(self._corner_groups()):
            reached = np.isfinite(dist[nodes])
            n = int(reached.sum())
            if n:
                segment.append(count)
                owner.append(np.full(n, len(kept)))
                kept.append(k)
                angles.append(node_angles[reached])
                dists.append(dist[nodes][reached])
                count += n
        if not kept:  # the start sees no corner
            return _Field(*(np.zeros(0) for _ in range(7)))
        cs, owners = self._arrays, np.concatenate(owner)
        return _Field(
            cs.x[kept], cs.y[kept], np.array(segment), owners, cs.gamma[kept][owners],
            np.concatenate(angles), np.concatenate(dists),
        )  # fmt: skip

    def distance(self, start: Point, p: Point) -> float:
        """The graph distance from ``start`` to ``p`` (double); ``FLT_MAX`` when there is no path."""
        if p == start:
            return 0.0
        if self._last is not None and self._last[:2] == (start, p):
            return self._last[2]
        best = self._shortest(start, p) if self._clear(p) else math.inf  # every link ends at p
        result = FLT_MAX if math.isinf(best) else best
        self._last = (start, p, result)
        return result

    def _shortest(self, start: Point, p: Point) -> float:
        """Dijkstra's answer for a clear p: the direct link if free, else the cheapest tangent
        point t whose link t → p is free (tested cheapest first, while one can still win)."""
        best = math.dist(start, p) if self._clear(start) and self._rays_free(start, p) else math.inf
        field = self._field(start)
        totals, tx, ty = self._through_tangents(field, p) if len(field.cx) else ([], [], [])
        for k in sorted(range(len(totals)), key=totals.__getitem__):
            if not totals[k] < best:
                break
            t = (tx[k], ty[k])
            if self._clear(t) and self._rays_free(t, p):
                return totals[k]
        return best

    def _through_tangents(self, field: _Field, p: Point) -> tuple[list[float], list[float], list[float]]:
        """For each of p's tangent points t at the reached corners: the distance to p through t
        (the best node of t's corner, its arc to t, then |t − p|), and t."""
        (tx0, ty0), (tx1, ty1) = tangent_points(p, field.cx, field.cy)
        tx, ty = np.stack([tx0, tx1]), np.stack([ty0, ty1])  # the +a and −a tangents as rows
        theta = np.arctan2(ty - field.cy, tx - field.cx)
        via = field.dist + _arcs(field.angle, theta[:, field.owner], field.gamma)
        total = np.minimum.reduceat(via, field.segment, axis=1) + np.hypot(p[0] - tx, p[1] - ty)
        total[np.isnan(total)] = math.inf  # p within R of a corner (to rounding): no tangent there
        return total.ravel().tolist(), tx.ravel().tolist(), ty.ravel().tolist()
