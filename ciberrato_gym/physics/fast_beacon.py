"""Beacon line of sight compiled with numba (the ``fast`` extra), the same answers as pymunk (§5.5).

A beacon of height h is hidden when the segment from the robot's centre to it crosses a wall at
least h high (``World.segment_blocked`` with ``World.blocking_filter(h)``, as ``Robot`` asks).
:class:`FastSight` keeps, per beacon, the edges that filter selects and answers every beacon of
a pose in one compiled call (:func:`~ciberrato_gym.physics.fast_kernels.sight`): Chipmunk's
ray–edge test, so a clear answer is exact; a crossing within ``SURE`` of an end, or a robot
centre touching an edge, is left to pymunk's own query. Needs numba, like
:mod:`~ciberrato_gym.physics.fast_ir`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pymunk

from .batch_ir import _TOUCH
from .fast_ir import FastIR, PerLab, fast_ir, require
from .world import World


class FastSight:
    """Which beacons of a world a robot centre cannot see, pymunk's answers through the kernel."""

    def __init__(self, world: World) -> None:
        require()
        from . import fast_kernels

        self._kernels = fast_kernels
        self.world = world
        beacons = world.lab.beacons
        self._filters = [flt for _, _, flt in world.beacon_sights]
        segments = [s for s in world.space.shapes if isinstance(s, pymunk.Segment)]
        rows = [
            [(s.a.x, s.a.y, s.b.x, s.b.y, s.normal.x, s.normal.y) for s in segments if s.filter.categories & f.mask]
            if f is not None
            else []
            for f in self._filters
        ]
        width = max([1] + [len(r) for r in rows])
        self._edges = np.full((len(beacons), width, fast_kernels.EDGE_COLUMNS), np.nan)
        for b, r in enumerate(rows):
            if r:
                self._edges[b, : len(r)] = r
        self._counts = np.array([len(r) for r in rows], dtype=np.intp)
        self._beacons = np.array([(b.x, b.y) for b in beacons], dtype=float).reshape(-1, 2)
        # The row :meth:`hidden` writes and reads back at once (an np.empty saved per call), bytes
        # so that without an ASK (answers CLEAR = 0 or BLOCKED = 1 only) its bool view is the answer.
        assert (fast_kernels.CLEAR, fast_kernels.BLOCKED) == (0, 1)
        self._row = np.empty((1, len(beacons)), dtype=np.uint8)
        self._flags = self._row[0].view(np.bool_)

    def hidden(self, x: float, y: float) -> list[bool]:
        """Per beacon: ``World.segment_blocked((x, y), beacon, blocking filter)`` (False: no filter)."""
        out, kernels = self._row, self._kernels
        asks = kernels.sight(float(x), float(y), self._beacons, self._edges, self._counts, _TOUCH, out, 0)
        if asks:
            return self._resolved(out, asks, ((x, y),))[0]
        return self._flags.tolist()  # type: ignore[no-any-return]  # no ASK: 0/1 as bools (~0.4 µs less)

    def blocked(self, points: Sequence[tuple[float, float]]) -> list[list[bool]]:
        """:meth:`hidden` of each point (a robot's centre): ``BatchLOS.blocked``'s interface."""
        if not len(points):
            return []
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.empty((len(xy), len(self._beacons)), dtype=np.intp)
        asks = self._kernels.sights(xy, self._beacons, self._edges, self._counts, _TOUCH, out)
        return self._resolved(out, asks, points)

    def _resolved(self, out: np.ndarray, asks: int, points: Sequence[tuple[float, float]]) -> list[list[bool]]:
        """The kernel's answers as booleans, the ``asks`` ASK ones by pymunk's own query."""
        blocked = self._kernels.BLOCKED
        rows = [[a == blocked for a in row] for row in out.tolist()]
        for i, b in zip(*np.nonzero(out == self._kernels.ASK)) if asks else ():
            flt = self._filters[b]
            (x, y), (bx, by) = points[i], self._beacons[b].tolist()
            rows[i][b] = flt is not None and self.world.segment_blocked((float(x), float(y)), (bx, by), flt)
        return rows


fast_sight: PerLab[FastSight] = PerLab(FastSight)
fast_sight.__doc__ = (
    "The compiled line of sight of a world's lab, built once per lab; ImportError without the fast extra."
)


class FastLone:
    """The compiled kernels as a simulator's ``lone`` sensing (``Simulator(lone=FastLone())``,
    the env's ``fast=True``): IR distances by ``fast_ir``, beacon sight by ``fast_sight``."""

    def __init__(self) -> None:
        require()
        # The kernels of the last world asked about (a simulator keeps its world): two PerLab
        # lookups saved per cycle, ~0.8 µs. Not pickled: found again on first use.
        self._world: World | None = None
        self._ir: FastIR | None = None
        self._sight: FastSight | None = None

    def __getstate__(self) -> dict[str, object]:
        return {"bound": False}  # not empty: every pickle protocol then calls __setstate__

    def __setstate__(self, state: dict[str, object]) -> None:
        self._world = self._ir = self._sight = None

    def ir_distances(self, world: World, x: float, y: float, theta: float, angles: Sequence[float]) -> list[float]:
        kernel = self._ir
        if kernel is None or world is not self._world:
            kernel = self._bind(world)[0]
        return kernel.robot(x, y, theta, angles)

    def hidden_beacons(self, world: World, x: float, y: float) -> list[bool]:
        sight = self._sight
        if sight is None or world is not self._world:
            sight = self._bind(world)[1]
        return sight.hidden(x, y)

    def _bind(self, world: World) -> tuple[FastIR, FastSight]:
        self._world, self._ir, self._sight = world, fast_ir(world), fast_sight(world)
        return self._ir, self._sight
