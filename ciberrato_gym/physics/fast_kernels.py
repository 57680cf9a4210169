"""The compiled loops of the ``fast`` extra (numba ``njit``; this module imports numba).

:mod:`~ciberrato_gym.physics.fast_ir` (IR cone distances) and
:mod:`~ciberrato_gym.physics.fast_beacon` (beacon line of sight) import it once
:func:`~ciberrato_gym.physics.fast_ir.require` has found numba. ``njit`` keeps numba's default
``fastmath=False``: LLVM gets plain ``fmul``/``fadd`` without the ``contract`` flag, so it neither
fuses ``a·b + c`` into an FMA nor reorders a sum. Each line does the IEEE operations of the rule
it replaces (BatchIR's, Chipmunk's segment query) in their order, hence the same bits. The
functions compile on first call; ``cache=True`` keeps the machine code in ``__pycache__`` (or
``NUMBA_CACHE_DIR``) for the next process, which is why no constant of another module is read
here as a global (the cache is invalidated only by a change of this file).
"""

from __future__ import annotations

import math

import numba  # type: ignore[import-untyped,import-not-found,unused-ignore]
import numpy as np

# Indices into the kernel's float parameters (one array, so a call type-checks few arguments).
# Every constant comes in through it: numba's cache would keep a global of another module frozen
# in the machine code when that module changes (it checks only this file).
LENGTH, COS_APERTURE, LIMIT, X0, Y0, CELL, TOUCH, APERTURE, RADIUS = range(9)
# FastIR's tables: float parameters (the indices above), grid (columns, rows), per-cell edge rows,
# per-cell vertices, per-cell counts of both, every edge row, every vertex.
Tables = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# Columns of an edge row: its ends a and b, and its unit normal as Chipmunk stores it.
EDGE_COLUMNS = 6
SLOW = -1.0  # written for a sensor that needs the per-sensor path (a distance is never negative)


@numba.njit(cache=True)
def cone_rays(
    px: float, py: float, c: float, s: float, phi: float, geom: np.ndarray, edges: np.ndarray, count: int
) -> tuple[float, bool]:
    """min over the three cone rays of (first-hit fraction × L) over the first ``count`` edge rows,
    and whether the sensor touches one of them (Chipmunk answers 0 there before its ray test).

    One pass over the edges: each edge's terms (its ends relative to a, d) are the same for the
    three rays, as BatchIR computes them once per edge too.
    """
    length, aperture, touch = geom[LENGTH], geom[APERTURE], geom[TOUCH]
    cl, sl = math.cos(phi + aperture), math.sin(phi + aperture)
    cr, sr = math.cos(phi - aperture), math.sin(phi - aperture)
    # δ = b − a, with b = a + L·(cos, sin) as the scalar code builds the ray's end
    dx0, dy0 = (px + length * c) - px, (py + length * s) - py
    dx1, dy1 = (px + length * cl) - px, (py + length * sl) - py
    dx2, dy2 = (px + length * cr) - px, (py + length * sr) - py
    t0 = t1 = t2 = math.inf
    touching = False
    for j in range(count):
        edge = edges[j]
        sax, say = edge[0] - px, edge[1] - py
        sbx, sby = edge[2] - px, edge[3] - py
        enx, eny = edge[4], edge[5]
        d = sax * enx + say * eny
        if abs(d) <= touch and sax * sbx + say * sby <= touch:
            touching = True
        ad = -d
        t0 = _first_hit(dx0, dy0, sax, say, sbx, sby, enx, eny, d, ad, t0)
        t1 = _first_hit(dx1, dy1, sax, say, sbx, sby, enx, eny, d, ad, t1)
        t2 = _first_hit(dx2, dy2, sax, say, sbx, sby, enx, eny, d, ad, t2)
    return min(t0 * length, t1 * length, t2 * length), touching


@numba.njit(cache=True, inline="always")
def _first_hit(
    dx: float,
    dy: float,
    sax: float,
    say: float,
    sbx: float,
    sby: float,
    enx: float,
    eny: float,
    d: float,
    ad: float,
    best: float,
) -> float:
    """min(best, the fraction at which the ray δ crosses the edge, if it does and below 1)."""
    if (dx * say - dy * sax) * (dx * sby - dy * sbx) <= 0.0:
        bd = (dx * enx + dy * eny) - d
        if ad * bd < 0.0:
            t = ad / (ad - bd)
            if t < 1.0 and t < best:
                return t
    return best


@numba.njit(cache=True)
def vertex_rule(
    px: float, py: float, c: float, s: float, best: float, cos_aperture: float, vertices: np.ndarray, count: int
) -> float:
    """min(best, the nearest of the first ``count`` vertices inside the cone at (px, py), (c, s))."""
    nearest = math.inf
    for j in range(count):
        rx, ry = vertices[j, 0] - px, vertices[j, 1] - py
        dist = math.sqrt(rx * rx + ry * ry)
        if c * rx + s * ry >= dist * cos_aperture and dist < best and dist < nearest:
            nearest = dist
    return min(best, nearest)


@numba.njit(cache=True)
def cone_distance(
    px: float,
    py: float,
    c: float,
    s: float,
    phi: float,
    tables: Tables,
) -> tuple[float, bool]:
    """One sensor's cone distance, and whether it must take the per-sensor (pymunk) path instead.

    The sensor's cell's candidates first (``grid``: columns, rows); when they find nothing nearer
    than the cull reach, every edge and vertex (the distance is then the unculled rule's).
    """
    geom, grid, cell_edges, cell_vertices, cell_counts, all_edges, all_vertices = tables
    q = (px - geom[X0]) / geom[CELL]
    r = (py - geom[Y0]) / geom[CELL]
    # floor(q) >= 0 ⇔ q >= 0 and floor(q) < nx ⇔ q < nx; NaN fails both, as in BatchIR._cells.
    if not (q >= 0.0 and q < grid[0] and r >= 0.0 and r < grid[1]):
        return math.inf, True
    cell = int(r) * grid[0] + int(q)
    cos_aperture = geom[COS_APERTURE]
    best, touching = cone_rays(px, py, c, s, phi, geom, cell_edges[cell], cell_counts[cell, 0])
    if touching:
        return math.inf, True
    best = vertex_rule(px, py, c, s, best, cos_aperture, cell_vertices[cell], cell_counts[cell, 1])
    if best < geom[LIMIT]:
        return best, False
    best, touching = cone_rays(px, py, c, s, phi, geom, all_edges, all_edges.shape[0])
    return vertex_rule(px, py, c, s, best, cos_aperture, all_vertices, all_vertices.shape[0]), touching


@numba.njit(cache=True)
def sensor(x: float, y: float, theta: float, alpha: float, radius: float) -> tuple[float, float, float, float, float]:
    """The sensor mounted at ``alpha`` on a robot of ``radius`` at (x, y, theta): (px, py, cos φ,
    sin φ, φ), as ``ir_distances`` computes them."""
    phi = theta + alpha
    c, s = math.cos(phi), math.sin(phi)
    return x + radius * c, y + radius * s, c, s, phi


@numba.njit(cache=True)
def robot(
    x: float,
    y: float,
    theta: float,
    angles: np.ndarray,
    geom: np.ndarray,
    grid: np.ndarray,
    cell_edges: np.ndarray,
    cell_vertices: np.ndarray,
    cell_counts: np.ndarray,
    all_edges: np.ndarray,
    all_vertices: np.ndarray,
    out: np.ndarray,
    offset: int,
) -> int:
    """Writes the distance of each sensor of a robot at (x, y, theta) into ``out[offset:]``,
    ``SLOW`` for a sensor that needs the per-sensor path; returns how many do. The tables come
    one by one, not as one :data:`Tables` tuple: numba types a tuple argument at each call from
    Python more slowly than its arrays (~0.4 µs a lone robot's call)."""
    tables = (geom, grid, cell_edges, cell_vertices, cell_counts, all_edges, all_vertices)
    slow = 0
    radius = geom[RADIUS]
    for k in range(angles.shape[0]):
        px, py, c, s, phi = sensor(x, y, theta, angles[k], radius)
        d, fallback = cone_distance(px, py, c, s, phi, tables)
        if fallback:
            d = SLOW
            slow += 1
        out[offset + k] = d
    return slow


@numba.njit(cache=True)
def robots(poses: np.ndarray, angles: np.ndarray, tables: Tables, out: np.ndarray) -> int:
    """:func:`robot` for each row (x, y, theta) of ``poses``, into ``out`` row-major."""
    geom, grid, edges, vertices, counts, all_edges, all_vertices = tables
    slow = 0
    for i in range(poses.shape[0]):
        x, y, theta, offset = poses[i, 0], poses[i, 1], poses[i, 2], i * angles.shape[0]
        slow += robot(x, y, theta, angles, geom, grid, edges, vertices, counts, all_edges, all_vertices, out, offset)
    return slow


CLEAR, BLOCKED, ASK = 0, 1, 2  # a line of sight's answer; ASK: too near a rounding case, ask pymunk
SURE = 1e-9  # a crossing this far (in fractions) from either segment's ends is found by pymunk too


@numba.njit(cache=True)
def sight(
    x: float,
    y: float,
    beacons: np.ndarray,
    edges: np.ndarray,
    counts: np.ndarray,
    touch: float,
    out: np.ndarray,
    row: int,
) -> int:
    """For each beacon b (row of ``beacons``), whether the segment (x, y) → b crosses one of the
    first ``counts[b]`` edge rows of ``edges[b]`` (the walls that block that beacon), into
    ``out[row, b]``; returns how many are ASK.

    The ray–edge test is Chipmunk's, so CLEAR is exact: pymunk's query finds a hit only where this
    test does (its bounding-box tree can only leave edges out) or at a touching start, sent to
    pymunk. A hit is sure (BLOCKED) when the crossing is more than ``SURE`` from both segments'
    ends, so no box test rounding can leave its edge out; one nearer, with no sure one, is ASK.
    """
    asks = 0
    for b in range(beacons.shape[0]):
        dx, dy = beacons[b, 0] - x, beacons[b, 1] - y  # δ = b − a
        answer = CLEAR
        for j in range(counts[b]):
            edge = edges[b, j]
            sax, say = edge[0] - x, edge[1] - y
            sbx, sby = edge[2] - x, edge[3] - y
            enx, eny = edge[4], edge[5]
            d = sax * enx + say * eny
            if abs(d) <= touch and sax * sbx + say * sby <= touch:
                answer = ASK  # pymunk's point query may answer a hit at fraction 0
                continue
            ca, cb = dx * say - dy * sax, dx * sby - dy * sbx
            if ca * cb <= 0.0:
                ad = -d
                bd = (dx * enx + dy * eny) - d
                if ad * bd < 0.0:
                    t = ad / (ad - bd)
                    if t < 1.0:
                        u = ca / (ca - cb) if ca != cb else 0.0  # where along the edge
                        if SURE < t < 1.0 - SURE and SURE < u < 1.0 - SURE:
                            answer = BLOCKED
                            break
                        answer = ASK
        out[row, b] = answer
        asks += answer == ASK
    return asks


@numba.njit(cache=True)
def sights(
    points: np.ndarray, beacons: np.ndarray, edges: np.ndarray, counts: np.ndarray, touch: float, out: np.ndarray
) -> int:
    """:func:`sight` for each row (x, y) of ``points``, into the same row of ``out``; the ASK count."""
    asks = 0
    for i in range(points.shape[0]):
        asks += sight(points[i, 0], points[i, 1], beacons, edges, counts, touch, out, i)
    return asks


@numba.njit(cache=True)
def cos_sin(angles: np.ndarray, out: np.ndarray) -> None:
    """``out[i] = (cos, sin)`` of ``angles[i]``, the way the kernels take them: LLVM may turn a sin
    and a cos of one angle into one call of the C library's ``sincos``, which
    :func:`~ciberrato_gym.physics.fast_ir.require` checks against Python's ``math`` once a process."""
    for i in range(angles.shape[0]):
        c, s = math.cos(angles[i]), math.sin(angles[i])
        out[i, 0], out[i, 1] = c, s
