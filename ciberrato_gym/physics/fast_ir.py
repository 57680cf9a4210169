"""The IR cone distances compiled with numba (the ``fast`` extra), bit for bit as ``ir_distances`` (§5.2).

:class:`FastIR` runs :class:`~ciberrato_gym.physics.batch_ir.BatchIR`'s computation, on its
tables (edges, vertices, the per-cell candidate lists), as one compiled loop over the sensors
(:mod:`~ciberrato_gym.physics.fast_kernels`) instead of array passes: the same IEEE operations
in the same order, so the same bits.

* **No fast-math.** numba's default ``fastmath=False``: no FMA contraction, no reordering.
* **Transcendentals.** ``math.cos``/``math.sin`` in numba call the C library's ``cos``/``sin``,
  the functions Python's ``math`` calls. numba's SVML vector maths, which could differ, is used
  only with Intel's SVML installed: :func:`available` refuses the kernel then. ``sqrt`` is
  correctly rounded everywhere.
* **Culling and fallbacks** are BatchIR's: a sensor outside the grid, touching an edge, or whose
  distance is not below the cull reach gets BatchIR's per-sensor path (pymunk rays, vertex index).

Without numba this module imports all the same: :func:`available` says whether the kernel can run
and :func:`fast_ir` raises an ``ImportError`` that ``errors.describe`` turns into one line naming
the ``fast`` extra. numba is imported on first use (about a second); the first call of a process
then compiles the kernel, or loads it from numba's cache (``cache=True``).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from types import ModuleType

import numpy as np

from .batch_ir import _MARGIN, BatchIR
from .sensors import ir_distances
from .world import World

SVML_HINT = "numba uses Intel SVML here (its vector maths may differ from libm): set NUMBA_DISABLE_INTEL_SVML=1"


def _numba() -> ModuleType | None:
    try:
        import numba  # type: ignore[import-untyped,import-not-found,unused-ignore]
    except ImportError:  # the fast extra is not installed
        return None
    return numba


def available() -> bool:
    """Whether the compiled kernel can run: numba installed, without Intel SVML (see above)."""
    numba = _numba()
    return numba is not None and not numba.config.USING_SVML


def require() -> None:
    """Raise the ImportError that names the ``fast`` extra (``errors.describe``) unless :func:`available`."""
    numba = _numba()
    if numba is None:
        raise ImportError("No module named 'numba'", name="numba")
    if numba.config.USING_SVML:
        raise ImportError(SVML_HINT)


class FastIR(BatchIR):
    """BatchIR's tables, computed by the compiled kernel; the same answers as ``ir_distances``."""

    def __init__(self, world: World) -> None:
        super().__init__(world)
        self._geom = np.array([self.length, self.cos_aperture, self.reach - _MARGIN, self.x0, self.y0])
        self._edge_rows = np.ascontiguousarray(np.stack([self._ax, self._ay, self._bx, self._by, self._nx, self._ny]))
        self._vertex_rows = np.ascontiguousarray(np.stack([self._vx, self._vy]))
        n_edges, n_vertices = len(self._ax) - 1, len(self._vx) - 1  # the last one is the NaN pad
        self._counts = np.array([self.nx, self.ny, n_edges, n_vertices], dtype=np.intp)
        self._edge_table = np.ascontiguousarray(self._edges)
        self._vertex_table = np.ascontiguousarray(self._vertices)
        self._angle_arrays: dict[tuple[float, ...], np.ndarray] = {}
        require()
        from . import fast_kernels

        self._kernels = fast_kernels

    def _angles(self, angles: Sequence[float]) -> np.ndarray:
        key = tuple(angles)
        found = self._angle_arrays.get(key)
        if found is None:
            found = self._angle_arrays[key] = np.array(key, dtype=float)
        return found

    def _sensors(self, poses: np.ndarray, angles: Sequence[float]) -> list[float]:
        """Every sensor's distance, robot by robot; the flagged ones by the per-sensor path."""
        out, slow, sensors = self._kernels.robots(
            poses,
            self._angles(angles),
            self._geom,
            self._edge_rows,
            self._vertex_rows,
            self._edge_table,
            self._vertex_table,
            self._counts,
        )
        result: list[float] = out.tolist()
        flagged = np.flatnonzero(slow).tolist()
        for m in flagged:
            result[m] = self._one_sensor(*sensors[m].tolist())
        self.last_fallbacks = len(flagged)
        return result

    def distances(self, poses: Sequence[tuple[float, float, float]], angles: Sequence[float]) -> list[list[float]]:
        """What :meth:`BatchIR.distances` returns: ``ir_distances`` of each pose, row by row."""
        n_s = len(angles)
        if not len(poses) or not n_s:
            return [[] for _ in poses]
        result = self._sensors(np.asarray(poses, dtype=float).reshape(-1, 3), angles)
        return [result[i : i + n_s] for i in range(0, len(result), n_s)]

    def robot(self, x: float, y: float, theta: float, angles: Sequence[float]) -> list[float]:
        """One lone robot's distances: ``ir_distances(world, x, y, theta, angles)``."""
        if not len(angles):
            return []
        return self._sensors(np.array(((x, y, theta),), dtype=float), angles)


@lru_cache(maxsize=32)
def fast_ir(world: World) -> FastIR:
    """The compiled kernel of ``world``, built once per world; ImportError without the fast extra."""
    require()
    return FastIR(world)


def fast_ir_distances(
    world: World,
    x: float,
    y: float,
    theta: float,
    angles: Sequence[float],
    others: Sequence[tuple[float, float]] = (),
) -> list[float]:
    """``ir_distances`` through the compiled kernel (a drop-in for the scalar env's call).

    With other robots in the simulator the discs' rule stays ``ir_distances``' own.
    """
    if others:
        return ir_distances(world, x, y, theta, angles, others)
    return fast_ir(world).robot(x, y, theta, angles)
