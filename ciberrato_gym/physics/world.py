"""The arena as geometry: a pymunk Space of wall edges and the queries the sensors need.

Every wall polygon and the zero-thickness border become static pymunk ``Segment`` shapes of
radius 0, so pymunk's spatial index answers exactly the questions of spec §4–5: the distance
from a point to the nearest wall *edge* (collisions, no inside test), the first edge along a ray
(IR sensors, beacon line of sight filtered by wall height through collision categories) and the
polygon vertices (IR cones). Painted lines (height ≤ 0) are kept apart: only the line sensor
and the line scorers look at them. pymunk is used as a geometry engine only; nothing here is
stepped as a rigid body (CiberRato is kinematic).
"""

from __future__ import annotations

import math
from bisect import bisect_left

import numpy as np
import pymunk

from ..constants import BORDER_HEIGHT
from ..formats.lab import Lab, Point, Wall
from .polygon_index import PolygonIndex
from .vertex_index import shared_vertex_index

_ALL = pymunk.ShapeFilter.ALL_MASKS()
_MAX_CATEGORIES = 31  # pymunk has 32 category bits; one height class per bit
_START_MEMO = 4096  # start points whose facts World.start_facts keeps (a grid has a handful)


def _edges(corners: tuple[Point, ...]) -> list[tuple[Point, Point]]:
    return [(corners[i], corners[(i + 1) % len(corners)]) for i in range(len(corners))]


class _RawQueries:
    """pymunk's own query calls without the Python wrapper objects they build per call.

    ``Space.segment_query_first`` and ``point_query_nearest`` allocate a result struct, a shape
    lookup and two ``Vec2d`` per call; the sensors make ~20 such queries a cycle and only need
    the hit fraction or the distance, so this calls the same Chipmunk functions directly with
    one preallocated result struct. Falls back to the public API (``raw=False``, also chosen
    when pymunk's internals move); both paths give the same answers (tests/core/test_world.py).
    """

    def __init__(self, space: pymunk.Space, raw: bool = True) -> None:
        self.space = space
        self.raw = False
        if not raw:
            return
        try:
            from pymunk._chipmunk import ffi, lib

            self._lib, self._null, self._ptr, self._ffi = lib, ffi.NULL, space._space, ffi
            self._seg_info = ffi.new("cpSegmentQueryInfo *")
            self._pt_info = ffi.new("cpPointQueryInfo *")
            self._structs: dict[pymunk.ShapeFilter, tuple[object, object]] = {}
            self._no_filter = self._built(_NO_FILTER)
            self.raw = True
        except (ImportError, AttributeError):  # pragma: no cover - other pymunk layouts
            self.raw = False

    def _struct(self, flt: pymunk.ShapeFilter) -> object:
        """``flt`` as the C struct Chipmunk takes, built once per filter: cffi converts a
        ShapeFilter's three fields at every call otherwise (~0.4 µs of a 2 µs query). The same
        field values, so the same query."""
        return self._no_filter if flt is _NO_FILTER else self._built(flt)  # most queries: no hash

    def _built(self, flt: pymunk.ShapeFilter) -> object:
        found = self._structs.get(flt)
        if found is None:
            owner = self._ffi.new("cpShapeFilter *", tuple(flt))
            found = self._structs[flt] = (owner, owner[0])  # the owner keeps the struct's memory
        return found[1]

    def first_hit(self, a: Point, b: Point, flt: pymunk.ShapeFilter) -> float | None:
        """Fraction along a→b of the first edge hit, or ``None``."""
        if self.raw:
            hit = self._lib.cpSpaceSegmentQueryFirst(self._ptr, a, b, 0.0, self._struct(flt), self._seg_info)
            return None if hit == self._null else self._seg_info.alpha
        info = self.space.segment_query_first(a, b, 0.0, flt)
        return None if info is None else info.alpha

    def least_hit(self, a: Point, ends: tuple[Point, ...], flt: pymunk.ShapeFilter) -> float:
        """The least of :meth:`first_hit`'s fractions along a→b over the ``ends`` b, ``inf`` if
        no segment hits (an IR cone's three rays in one call: ~1 µs a sensor saved)."""
        best = math.inf
        if self.raw:
            query, space, info, null = self._lib.cpSpaceSegmentQueryFirst, self._ptr, self._seg_info, self._null
            c_flt = self._struct(flt)
            for b in ends:
                if query(space, a, b, 0.0, c_flt, info) != null:
                    alpha = info.alpha  # one read of the struct field (cffi builds a float per read)
                    if alpha < best:
                        best = alpha
            return best
        for b in ends:
            alpha = self.first_hit(a, b, flt)
            if alpha is not None and alpha < best:
                best = alpha
        return best

    def nearest(self, p: Point, max_distance: float, flt: pymunk.ShapeFilter) -> float:
        """Distance to the nearest edge within ``max_distance``, else ``inf``."""
        if self.raw:
            hit = self._lib.cpSpacePointQueryNearest(self._ptr, p, max_distance, self._struct(flt), self._pt_info)
            return math.inf if hit == self._null else self._pt_info.distance
        info = self.space.point_query_nearest(p, max_distance, flt)
        return math.inf if info is None else info.distance


_NO_FILTER = pymunk.ShapeFilter()
# World.edge_within: how far beyond the asked distance its query looks for clear room, and the
# margin kept from it (far above a distance's rounding error, ~1e-14 in a lab of 30 units).
_CLEAR_REACH = 1.0
_CLEAR_MARGIN = 1e-9


class World:
    """Geometry queries over one lab. Immutable once built; shared by every robot.

    Pickling and deep-copying keep only the lab (plain data) and rebuild the pymunk spaces,
    whose cffi handles cannot be copied; ``raw_queries=False`` uses pymunk's public query API.
    """

    def __init__(self, lab: Lab, raw_queries: bool = True) -> None:
        self._build(lab, raw_queries)

    def __getstate__(self) -> dict[str, object]:
        return {"lab": self.lab, "raw_queries": self.raw_queries}

    def __setstate__(self, state: dict[str, object]) -> None:
        lab, raw = state["lab"], state["raw_queries"]
        assert isinstance(lab, Lab)
        self._build(lab, bool(raw))

    def _build(self, lab: Lab, raw_queries: bool) -> None:
        self.lab = lab
        self.raw_queries = raw_queries
        self.solid_walls: tuple[Wall, ...] = tuple(w for w in lab.walls if not w.is_line)
        # One collision category per distinct height, so a beacon of height h is blocked by
        # a filter that selects exactly the walls with height >= h (spec §5.5).
        self._heights = sorted({w.height for w in self.solid_walls} | {BORDER_HEIGHT})
        if len(self._heights) > _MAX_CATEGORIES:
            raise ValueError(f"{lab.name}: more than {_MAX_CATEGORIES} distinct wall heights")
        self.space = pymunk.Space()
        self._add_polygons(
            self.space, [(lab.border, BORDER_HEIGHT)] + [(w.corners, w.height) for w in self.solid_walls]
        )
        corners = [c for w in self.solid_walls for c in w.corners] + list(lab.border)
        # Coincident corners of touching walls are one vertex for the IR cone rule (§5.2).
        self.vertices = np.unique(np.array(corners, dtype=float).reshape(-1, 2), axis=0)
        self.vertex_rows = np.ascontiguousarray(self.vertices.T)  # 2×n, for broadcasting
        self.vertex_index = shared_vertex_index(self.vertices)
        # Every polygon but the border (lines included), for the line sensor's inside test.
        self.polygons: tuple[Wall, ...] = lab.walls
        self.polygon_index = PolygonIndex([w.corners for w in self.polygons], point_in_polygon)
        self.ray_length = math.hypot(lab.width, lab.height) + 1.0
        self._solid = _RawQueries(self.space, raw_queries)
        self._outline: _RawQueries | None = None  # built on first use: only the line sensor needs it
        self.has_lines = any(w.is_line for w in lab.walls)
        self._filters: dict[float, pymunk.ShapeFilter | None] = {}
        # Per beacon: its position and the filter of the walls that can hide it (None: none can).
        self.beacon_sights: tuple[tuple[float, float, pymunk.ShapeFilter | None], ...] = tuple(
            (b.x, b.y, self.blocking_filter(b.height)) for b in lab.beacons
        )
        self.target_discs: tuple[tuple[float, float, float], ...] = tuple((t.x, t.y, t.radius) for t in lab.targets)
        self._start_facts: dict[tuple[float, float], tuple[bool, tuple[bool, ...]]] = {}
        self._clear = (0.0, 0.0, 0.0, -1.0)  # edge_within's last clear disc: x, y, distance, room²

    @property
    def outline_space(self) -> pymunk.Space:
        """Every polygon's edges but the border's (lines included), built on first use.

        Only the line sensor asks for it, so a lab without lines never pays for a second copy
        of its edges (half the build time of a large lab).
        """
        return self._outline_queries().space

    def _outline_queries(self) -> _RawQueries:
        if self._outline is None:
            space = pymunk.Space()
            self._add_polygons(space, [(w.corners, w.height) for w in self.polygons])
            self._outline = _RawQueries(space, self.raw_queries)
        return self._outline

    def _category(self, height: float) -> int:
        return 1 << bisect_left(self._heights, height)

    def _add_polygons(self, space: pymunk.Space, polygons: list[tuple[tuple[Point, ...], float]]) -> None:
        """Every polygon's edges as static segments, inserted in a balanced order (see below)."""
        filters: dict[float, pymunk.ShapeFilter] = {}
        edges: list[tuple[Point, Point, pymunk.ShapeFilter]] = []
        for corners, height in polygons:
            flt = filters.get(height)
            if flt is None:
                flt = filters[height] = pymunk.ShapeFilter(categories=self._category(height) if height > 0 else 1)
            edges += [(a, b, flt) for a, b in _edges(corners)]
        body = space.static_body
        segments = []
        for i in balanced_order(np.array([(a[0] + b[0], a[1] + b[1]) for a, b, _ in edges], dtype=float)):
            a, b, flt = edges[i]
            seg = pymunk.Segment(body, a, b, 0.0)
            seg.filter = flt
            segments.append(seg)
        space.add(*segments)

    def blocking_filter(self, height: float) -> pymunk.ShapeFilter | None:
        """A filter selecting walls with height >= ``height``; ``None`` if no wall is that high."""
        # Memoized: every robot asks for one per beacon at its construction (each reset), and a
        # ShapeFilter costs a few µs to build; filters are immutable, so one can be shared.
        try:
            return self._filters[height]
        except KeyError:
            pass
        mask = 0
        for i, h in enumerate(self._heights):
            if h >= height:
                mask |= 1 << i
        flt = self._filters[height] = pymunk.ShapeFilter(mask=mask) if mask else None
        return flt

    # --- queries ----------------------------------------------------------------------------

    def edge_distance(self, x: float, y: float, max_distance: float) -> float:
        """Distance from (x, y) to the nearest solid wall edge, ``inf`` beyond ``max_distance``."""
        return self._solid.nearest((x, y), max_distance, _NO_FILTER)

    def edge_within(self, x: float, y: float, distance: float) -> bool:
        """Whether a solid wall edge lies nearer than ``distance``: ``edge_distance(x, y, distance)
        < distance`` (the bumper's test, §4), without pymunk inside the last clear disc.

        A query that finds the nearest edge at ``d >= distance`` (looking ``_CLEAR_REACH`` further)
        proves every point within ``d - distance`` of it clear; the next point asked (a robot
        moves at most 0.15 a cycle) usually lies there. The margin keeps the answer the query's
        own, bit for bit: pymunk's distance at those points exceeds ``distance`` by far more
        than its rounding (tests/core/test_world.py). ~0.2 µs instead of ~1.5 (cold: ~7).
        """
        cx, cy, cd, room = self._clear
        dx, dy = x - cx, y - cy
        if cd == distance and dx * dx + dy * dy < room:
            return False
        reach = distance + _CLEAR_REACH
        d = self._solid.nearest((x, y), reach, _NO_FILTER)
        if d < distance:
            return True
        r = min(d, reach) - distance - _CLEAR_MARGIN
        self._clear = (x, y, distance, r * r if r > 0.0 else -1.0)
        return False

    def ray_distance(self, x: float, y: float, angle: float, flt: pymunk.ShapeFilter | None = None) -> float:
        """Distance along the ray from (x, y) at ``angle`` to the first solid wall edge."""
        length = self.ray_length
        end = (x + length * math.cos(angle), y + length * math.sin(angle))
        alpha = self._solid.first_hit((x, y), end, flt or _NO_FILTER)
        return math.inf if alpha is None else alpha * length

    def cone_ray_distance(self, x: float, y: float, angle: float, half_aperture: float) -> float:
        """Nearest edge hit along the three rays at ``angle`` and ``angle ± half_aperture``."""
        length, cos, sin = self.ray_length, math.cos, math.sin
        left, right = angle + half_aperture, angle - half_aperture
        ends = (
            (x + length * cos(angle), y + length * sin(angle)),
            (x + length * cos(left), y + length * sin(left)),
            (x + length * cos(right), y + length * sin(right)),
        )
        # min over the rays of alpha·L is (min alpha)·L: a product by L > 0 keeps the order.
        return self._solid.least_hit((x, y), ends, _NO_FILTER) * length

    def segment_blocked(self, a: Point, b: Point, flt: pymunk.ShapeFilter | None = None) -> bool:
        """Whether the segment a→b crosses a solid wall edge (selected by ``flt``)."""
        return self._solid.first_hit(a, b, flt or _NO_FILTER) is not None

    def beacons_hidden(self, x: float, y: float) -> tuple[bool, ...]:
        """Per beacon, whether walls high enough hide it from (x, y) (§5.5): ``segment_blocked``
        with the beacon's ``blocking_filter``, False when no wall is that high."""
        # A plain loop: asked every cycle a robot moves, and a generator or a comprehension
        # (a function of its own before Python 3.12) costs more than the loop.
        hidden = []
        point = (x, y)
        for bx, by, flt in self.beacon_sights:
            hidden.append(flt is not None and self.segment_blocked(point, (bx, by), flt))
        return tuple(hidden)

    def start_facts(self, x: float, y: float) -> tuple[bool, tuple[bool, ...]]:
        """``inside_any_polygon`` and ``beacons_hidden`` at a robot's start point, memoized.

        Every reset builds a robot on one of the grid's few slots and senses there twice (the
        registration and the STOPPED cycle); both answers are pure functions of the walls and the
        point, so each slot pays for them once per world. The memo is bounded: a caller placing
        robots anywhere (a replay, a test) only ever holds its last few thousand points.
        """
        key = (x, y)
        facts = self._start_facts.get(key)
        if facts is None:
            if len(self._start_facts) >= _START_MEMO:
                self._start_facts.clear()
            facts = self._start_facts[key] = (self.inside_any_polygon(x, y), self.beacons_hidden(x, y))
        return facts

    def reachable(self, a: Point, b: Point) -> bool:
        """The simulator's ``reachable``: no wall edge between two points (cell centres)."""
        return not self.segment_blocked(a, b)

    def outline_distance(self, x: float, y: float, max_distance: float) -> float:
        """Distance to the nearest edge of any polygon but the border (lines included)."""
        return self._outline_queries().nearest((x, y), max_distance, _NO_FILTER)

    def inside_any_polygon(self, x: float, y: float) -> bool:
        """Even-odd point-in-polygon over every wall but the border (the line sensor's test)."""
        return self.polygon_index.inside_any(x, y)


def point_in_polygon(x: float, y: float, corners: tuple[Point, ...]) -> bool:
    """Even-odd rule (crossing number)."""
    inside = False
    n = len(corners)
    j = n - 1
    for i in range(n):
        xi, yi = corners[i]
        xj, yj = corners[j]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
        j = i
    return inside


def balanced_order(points: np.ndarray) -> list[int]:
    """An insertion order of n points (an n×2 array) that keeps Chipmunk's static BB tree balanced.

    Chipmunk inserts each static shape greedily down its bounding-box tree and never rebalances
    it, so edges added in the Row decoder's spatial order (left to right along a row) grow one
    long spine: every insert walks it, and the build is quadratic in walls (a row of 4,000 walls
    took 7 s). Sorting the edges along a Z-order curve and inserting the median first, then the
    medians of each half, breadth first, builds a balanced tree: O(n log n) instead.

    The order changes no answer: every query takes the minimum fraction or distance over the
    edges it reaches, and each edge's own value does not depend on the tree (tests/core/test_world.py).
    """
    if len(points) == 0:
        return []
    low = points.min(axis=0)
    scale = 65535.0 / max(float((points.max(axis=0) - low).max()), 1e-9)
    cells = ((points - low) * scale).astype(np.uint64)
    keys = _spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << np.uint64(1))
    by_key = np.argsort(keys, kind="stable").tolist()
    order: list[int] = []
    spans = [(0, len(by_key))]
    while spans:
        next_spans: list[tuple[int, int]] = []
        for lo, hi in spans:
            if lo < hi:
                mid = (lo + hi) // 2
                order.append(by_key[mid])
                next_spans += [(lo, mid), (mid + 1, hi)]
        spans = next_spans
    return order


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """The 16 low bits of each value moved to the even bit positions (half a Morton code)."""
    v = v & np.uint64(0xFFFF)
    for shift, mask in ((8, 0x00FF00FF), (4, 0x0F0F0F0F), (2, 0x33333333), (1, 0x55555555)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v
