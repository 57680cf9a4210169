"""One object per lab, shared by the many World objects of that lab (the sensing kernels).

Every simulator builds its own :class:`~ciberrato_gym.physics.world.World`, a pure function of
its lab, so a kernel built for one world serves every world of an equal lab: the vector env's
sub-envs and the compiled IR kernel (:data:`ciberrato_gym.physics.fast_ir.fast_ir`) share theirs
this way.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

from ..formats.lab import Lab
from .world import World

K = TypeVar("K")


class PerLab(Generic[K]):
    """``build(world)`` once per lab: N sub-envs' own World objects of one lab share one result.

    Looked up by the world object's id (its entry goes with it: ``weakref.finalize``; a dict of ids
    is faster than a ``WeakKeyDictionary``, which builds a weak reference per lookup), then, for a
    world not seen yet, by its lab's value (worlds of equal labs answer alike); the last
    ``size`` labs are kept.
    """

    def __init__(self, build: Callable[[World], K], size: int = 32) -> None:
        self._build, self._size = build, size
        self._by_world: dict[int, K] = {}
        self._by_lab: OrderedDict[Lab, K] = OrderedDict()

    def __call__(self, world: World) -> K:
        by_world = self._by_world
        key = id(world)
        if key in by_world:  # not .get(): a build may give None (e.g. no kernel for this lab)
            return by_world[key]
        by_lab = self._by_lab
        found = by_lab.pop(world.lab) if world.lab in by_lab else self._build(world)
        by_lab[world.lab] = found  # now the most recent
        while len(by_lab) > self._size:
            by_lab.popitem(last=False)
        by_world[key] = found
        weakref.finalize(world, by_world.pop, key, None)
        return found
