"""The compiled loops of :mod:`ciberrato_gym.physics.fast_ir` (numba ``njit``; imports numba).

Only :mod:`~ciberrato_gym.physics.fast_ir` imports this module, once :func:`~ciberrato_gym.physics.fast_ir.available`
says numba is there. ``njit`` keeps numba's default ``fastmath=False``: LLVM gets plain
``fmul``/``fadd`` without the ``contract`` flag, so it neither fuses ``a·b + c`` into an FMA nor
reorders a sum. Each line does BatchIR's IEEE operations in BatchIR's order
(:mod:`~ciberrato_gym.physics.batch_ir`), hence the same bits. The functions compile on first
call; ``cache=True`` keeps the machine code in ``__pycache__`` (or ``NUMBA_CACHE_DIR``) for the
next process.
"""

from __future__ import annotations

import math

import numba  # type: ignore[import-untyped,import-not-found,unused-ignore]
import numpy as np

from ..constants import IR_APERTURE, ROBOT_RADIUS
from .batch_ir import _TOUCH, CELL

# Indices into the kernel's float parameters (one array, so a call type-checks few arguments).
LENGTH, COS_APERTURE, LIMIT, X0, Y0 = range(5)


@numba.njit(cache=True)
def cone_distance(
    px: float,
    py: float,
    c: float,
    s: float,
    phi: float,
    geom: np.ndarray,
    edges: np.ndarray,
    vertices: np.ndarray,
    edge_table: np.ndarray,
    vertex_table: np.ndarray,
    counts: np.ndarray,
) -> tuple[float, bool]:
    """One sensor's cone distance, and whether it must take the per-sensor path instead.

    ``counts``: grid columns, rows, real edges, real vertices (candidate rows are padded with
    index ``n_edges`` / ``n_vertices`` at their ends, so a row stops at the first pad).
    """
    nx, ny, n_edges, n_vertices = counts[0], counts[1], counts[2], counts[3]
    q = (px - geom[X0]) / CELL
    r = (py - geom[Y0]) / CELL
    # floor(q) >= 0 ⇔ q >= 0 and floor(q) < nx ⇔ q < nx; NaN fails both, as in BatchIR._cells.
    if not (q >= 0.0 and q < nx and r >= 0.0 and r < ny):
        return math.inf, True
    cell = int(r) * nx + int(q)
    for j in edge_table[cell]:
        if j >= n_edges:
            break
        sax, say = edges[0, j] - px, edges[1, j] - py
        sbx, sby = edges[2, j] - px, edges[3, j] - py
        d = sax * edges[4, j] + say * edges[5, j]
        if abs(d) <= _TOUCH and sax * sbx + say * sby <= _TOUCH:
            return math.inf, True  # Chipmunk answers 0 before its ray test: the per-sensor path
    length = geom[LENGTH]
    best = math.inf
    for ray in range(3):
        if ray == 0:
            rc, rs = c, s
        else:
            ang = phi + IR_APERTURE if ray == 1 else phi - IR_APERTURE
            rc, rs = math.cos(ang), math.sin(ang)
        dx = (px + length * rc) - px  # δ = b − a, with b = a + L·(cos, sin) as the scalar code builds it
        dy = (py + length * rs) - py
        alpha = math.inf
        for j in edge_table[cell]:
            if j >= n_edges:
                break
            sax, say = edges[0, j] - px, edges[1, j] - py
            sbx, sby = edges[2, j] - px, edges[3, j] - py
            enx, eny = edges[4, j], edges[5, j]
            d = sax * enx + say * eny
            if (dx * say - dy * sax) * (dx * sby - dy * sbx) <= 0.0:
                ad = -d
                bd = (dx * enx + dy * eny) - d
                if ad * bd < 0.0:
                    t = ad / (ad - bd)
                    if t < 1.0 and t < alpha:
                        alpha = t
        hit = alpha * length
        if hit < best:
            best = hit
    nearest = math.inf
    cos_aperture = geom[COS_APERTURE]
    for j in vertex_table[cell]:
        if j >= n_vertices:
            break
        rx, ry = vertices[0, j] - px, vertices[1, j] - py
        dist = math.sqrt(rx * rx + ry * ry)
        if c * rx + s * ry >= dist * cos_aperture and dist < best and dist < nearest:
            nearest = dist
    best = min(best, nearest)
    return best, not (best < geom[LIMIT])


@numba.njit(cache=True)
def robots(
    poses: np.ndarray,
    angles: np.ndarray,
    geom: np.ndarray,
    edges: np.ndarray,
    vertices: np.ndarray,
    edge_table: np.ndarray,
    vertex_table: np.ndarray,
    counts: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distances of every sensor of every pose (row-major), which need the per-sensor path,
    and each sensor's (px, py, c, s, phi) for that path."""
    n_s = angles.shape[0]
    total = poses.shape[0] * n_s
    out = np.empty(total)
    slow = np.zeros(total, dtype=np.bool_)
    sensors = np.empty((total, 5))
    for i in range(poses.shape[0]):
        x, y, theta = poses[i, 0], poses[i, 1], poses[i, 2]
        for k in range(n_s):
            phi = theta + angles[k]
            c, s = math.cos(phi), math.sin(phi)
            px, py = x + ROBOT_RADIUS * c, y + ROBOT_RADIUS * s
            m = i * n_s + k
            sensors[m, 0], sensors[m, 1], sensors[m, 2], sensors[m, 3], sensors[m, 4] = px, py, c, s, phi
            out[m], slow[m] = cone_distance(px, py, c, s, phi, geom, edges, vertices, edge_table, vertex_table, counts)
    return out, slow, sensors
