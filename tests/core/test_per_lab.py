"""``PerLab``: one object per lab, shared by every World of that lab (the vector env's kernels
and the compiled IR kernel keep theirs this way), built on first use, gone with its worlds."""

from __future__ import annotations

import gc

from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics.per_lab import PerLab
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import labs_dir

C4 = "rmi-2122/C4-lab.xml"
C1 = "rmi-2122/C1-lab.xml"


def test_worlds_of_one_lab_share_one_build() -> None:
    built: list[World] = []

    def build(world: World) -> object:
        built.append(world)
        return object()

    per_lab = PerLab(build)
    first, second = World(parse_lab(labs_dir() / C4)), World(parse_lab(labs_dir() / C4))
    other = World(parse_lab(labs_dir() / C1))
    assert per_lab(first) is per_lab(second) is per_lab(first)
    assert per_lab(other) is not per_lab(first)
    assert built == [first, other]
    key = id(second)
    del second
    gc.collect()
    assert key not in per_lab._by_world  # a collected world's entry goes with it


def test_a_build_of_none_is_kept_too() -> None:
    calls: list[World] = []
    per_lab: PerLab[None] = PerLab(lambda world: calls.append(world))
    world = World(parse_lab(labs_dir() / C4))
    assert per_lab(world) is None and per_lab(world) is None
    assert len(calls) == 1


def test_only_the_last_labs_are_kept_by_value() -> None:
    per_lab = PerLab(lambda world: object(), size=1)
    c4, c1 = World(parse_lab(labs_dir() / C4)), World(parse_lab(labs_dir() / C1))
    kernel = per_lab(c4)
    per_lab(c1)  # evicts the C4 lab's entry by value; c4's own entry stays
    assert per_lab(c4) is kernel
    assert per_lab(World(parse_lab(labs_dir() / C4))) is not kernel  # a new C4 world: built again
