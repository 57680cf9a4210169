"""The IR cone distances compiled with numba (the ``fast`` extra), bit for bit as ``ir_distances`` (§5.2).

:class:`FastIR` runs :class:`~ciberrato_gym.physics.batch_ir.BatchIR`'s computation, on its
tables (edges, vertices, the per-cell candidate lists), as one compiled loop over the sensors
(:mod:`~ciberrato_gym.physics.fast_kernels`) instead of array passes: the same IEEE operations
in the same order, so the same bits.

* **No fast-math.** numba's default ``fastmath=False``: no FMA contraction, no reordering.
* **Transcendentals.** ``math.cos``/``math.sin`` in numba call the C library, as Python's
  ``math`` does; LLVM turns a sin and a cos of one angle into one ``sincos`` call (glibc's shares
  sin's and cos's code). :func:`require` checks once a process that the compiled pair gives
  ``math``'s bits on ~5000 angles, and refuses the kernel otherwise, or when numba would use
  Intel's SVML vector maths. ``sqrt`` is correctly rounded everywhere.
* **Culling and fallbacks** are BatchIR's: a sensor outside the grid, touching an edge, or whose
  distance is not below the cull reach gets BatchIR's per-sensor path (pymunk rays, vertex index).

Without numba this module imports all the same: :func:`available` says whether the kernel can run
and :func:`fast_ir` raises an ``ImportError`` that ``errors.describe`` turns into one line naming
the ``fast`` extra. numba is imported on first use (about a second); the first call of a process
then compiles the kernel, or loads it from numba's cache (``cache=True``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from types import ModuleType

import numpy as np

from ..constants import IR_APERTURE, ROBOT_RADIUS
from .batch_ir import _MARGIN, _TOUCH, CELL, BatchIR
from .per_lab import PerLab
from .sensors import ir_distances
from .world import World

Pose = tuple[float, float, float]
Point = tuple[float, float]
# BatchIR's cull reach for the kernel's per-cell candidates (beyond it: every edge and vertex).
# 3.0, not 2.5: in the C2-C4 labs a sensor then sweeps every edge half as often; a lone robot's
# kernel call took 2.6 µs instead of 5.1 (random actions, resets included), C1's 2.6 instead of 2.2.
REACH = 3.0
TRIG_HINT = "numba's compiled sin/cos differ from Python's math on this platform: the fast kernel would not be exact"
SVML_HINT = "numba uses Intel SVML here (its vector maths may differ from libm): set NUMBA_DISABLE_INTEL_SVML=1"


def _numba() -> ModuleType | None:
    try:
        import numba  # type: ignore[import-untyped,import-not-found,unused-ignore]
    except ImportError:  # the fast extra is not installed
        return None
    return numba


def available() -> bool:
    """Whether the compiled kernel can run here: what :func:`require` checks (imports numba)."""
    try:
        require()
    except ImportError:
        return False
    return True


def require() -> None:
    """Raise the ImportError that names the ``fast`` extra (``errors.describe``) unless :func:`available`,
    or one saying why the kernel is refused here (its sin/cos not Python's)."""
    numba = _numba()
    if numba is None:
        raise ImportError("No module named 'numba'", name="numba")
    if numba.config.USING_SVML:
        raise ImportError(SVML_HINT)
    if not _trig_agrees():
        raise ImportError(TRIG_HINT)


@lru_cache(maxsize=1)
def _trig_agrees() -> bool:
    """Whether the compiled cos/sin (maybe one ``sincos`` call) give ``math.cos``/``math.sin``'s bits
    on a spread of angles: small, large, and near multiples of π/2 (compiled once; ~1 ms)."""
    from . import fast_kernels

    rng = np.random.default_rng(23)
    quarter_turns = np.arange(-64, 65) * (math.pi / 2)
    angles = np.concatenate([rng.uniform(-50.0, 50.0, 2000), 10.0 ** rng.uniform(-8, 22, 500), quarter_turns])
    angles = np.concatenate([angles, -angles, np.nextafter(quarter_turns, np.inf)])
    out = np.empty((len(angles), 2))
    fast_kernels.cos_sin(angles, out)
    want = [(math.cos(a), math.sin(a)) for a in angles.tolist()]
    return bool(out.tolist() == [list(pair) for pair in want])


class FastIR(BatchIR):
    """BatchIR's tables, computed by the compiled kernel; the same answers as ``ir_distances``."""

    def __init__(self, world: World, reach: float = REACH) -> None:
        require()
        from . import fast_kernels

        super().__init__(world, reach)
        self._kernels = fast_kernels
        limit = self.reach - _MARGIN
        parameters = [self.length, self.cos_aperture, limit, self.x0, self.y0, CELL, _TOUCH, IR_APERTURE, ROBOT_RADIUS]
        self._geom = np.array(parameters)  # in the order of fast_kernels' indices LENGTH … RADIUS
        self._grid = np.array([self.nx, self.ny], dtype=np.intp)
        # Row per edge (its last one the NaN pad): each cell's candidates gathered, contiguous.
        edges = np.stack([self._ax, self._ay, self._bx, self._by, self._nx, self._ny], axis=1)
        vertices = np.stack([self._vx, self._vy], axis=1)
        self._cell_edges = np.ascontiguousarray(edges[self._edges])
        self._cell_vertices = np.ascontiguousarray(vertices[self._vertices])
        # Candidate rows end with their pads (index of the NaN row): the real ones are counted.
        counts = [(self._edges < len(edges) - 1).sum(axis=1), (self._vertices < len(vertices) - 1).sum(axis=1)]
        self._cell_counts = np.ascontiguousarray(np.stack(counts, axis=1), dtype=np.intp)
        self._all_edges = np.ascontiguousarray(edges[:-1])
        self._all_vertices = np.ascontiguousarray(vertices[:-1])
        self._angle_arrays: dict[tuple[float, ...], np.ndarray] = {}
        # Per mounting, the angles and the output row :meth:`robot` reuses (it copies the row out
        # at once): an np.empty and a tuple() saved per call, ~0.5 µs of a lone robot's step.
        self._lone_rows: dict[tuple[float, ...], tuple[np.ndarray, np.ndarray]] = {}
        # The mounting last asked about, compared by identity (a robot passes its one ir_angles
        # tuple every cycle: the dict's hash of it saved, ~0.2 µs), and its row (a placeholder before).
        self._lone_key: tuple[float, ...] | None = None
        self._lone_row: tuple[np.ndarray, np.ndarray] = (self._geom, self._geom)
        self._tables = (
            self._geom,
            self._grid,
            self._cell_edges,
            self._cell_vertices,
            self._cell_counts,
            self._all_edges,
            self._all_vertices,
        )

    def _angles(self, angles: Sequence[float]) -> np.ndarray:
        key = tuple(angles)
        found = self._angle_arrays.get(key)
        if found is None:
            found = self._angle_arrays[key] = np.array(key, dtype=float)
        return found

    def _finish(
        self, out: np.ndarray, slow: int, poses: np.ndarray | Sequence[Pose], angles: np.ndarray
    ) -> list[float]:
        """``out`` as floats, the sensors the kernel flagged computed by the per-sensor path."""
        result: list[float] = out.tolist()
        self.last_fallbacks = slow
        if slow:
            n_s, sensor, radius = len(angles), self._kernels.sensor, ROBOT_RADIUS
            for m in np.flatnonzero(out == self._kernels.SLOW).tolist():
                x, y, theta = poses[m // n_s]
                result[m] = self._one_sensor(*sensor(float(x), float(y), float(theta), angles[m % n_s], radius))
        return result

    def distances(self, poses: Sequence[tuple[float, float, float]], angles: Sequence[float]) -> list[list[float]]:
        """What :meth:`BatchIR.distances` returns: ``ir_distances`` of each pose, row by row."""
        n_s = len(angles)
        if not len(poses) or not n_s:
            return [[] for _ in poses]
        rows, mounts = np.asarray(poses, dtype=float).reshape(-1, 3), self._angles(angles)
        out = np.empty(len(rows) * n_s)
        slow = self._kernels.robots(rows, mounts, self._tables, out)
        result = self._finish(out, slow, rows, mounts)
        return [result[i : i + n_s] for i in range(0, len(result), n_s)]

    def robot(self, x: float, y: float, theta: float, angles: Sequence[float]) -> list[float]:
        """One lone robot's distances: ``ir_distances(world, x, y, theta, angles)``."""
        if angles is not self._lone_key:
            key = angles if type(angles) is tuple else tuple(angles)
            row = self._lone_rows.get(key)
            if row is None:
                mounts = self._angles(key)
                row = self._lone_rows[key] = (mounts, np.empty(len(mounts)))
            self._lone_key, self._lone_row = key, row  # a list's tuple is new: never the same object again
        mounts, out = self._lone_row
        slow = self._kernels.robot(float(x), float(y), float(theta), mounts, *self._tables, out, 0)
        if slow:
            return self._finish(out, slow, ((x, y, theta),), mounts)
        self.last_fallbacks = 0
        return out.tolist()  # type: ignore[no-any-return]


fast_ir: PerLab[FastIR] = PerLab(FastIR)  # FastIR checks require() as it is built
fast_ir.__doc__ = "The compiled IR kernel of a world's lab, built once per lab; ImportError without the fast extra."


def fast_ir_distances(
    world: World, x: float, y: float, theta: float, angles: Sequence[float], others: Sequence[Point] = ()
) -> list[float]:
    """``ir_distances`` through the compiled kernel (a drop-in for the scalar env's call).

    With other robots in the simulator the discs' rule stays ``ir_distances``' own.
    """
    if others:
        return ir_distances(world, x, y, theta, angles, others)
    return fast_ir(world).robot(x, y, theta, angles)
