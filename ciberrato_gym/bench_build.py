"""Benchmark of the largest labs the limits accept: parse + World build time (docs/limits.md).

``python -m ciberrato_gym.bench_build [--repeats N]`` builds each lab at the limits of
``constants.py`` (``MAX_WALLS`` walls from Rows or as free polygons, ``MAX_BEACONS`` beacons,
``MAX_TARGETS`` targets, a ``MAX_LAB_SIZE`` arena) N times and prints the min/median/max of
the parse and of the World build. The lab texts come from :func:`largest_labs`, which the
tests also use to check that each is accepted and that one element more is refused.
"""

from __future__ import annotations

import argparse
import functools
import math
import statistics
import time
from collections.abc import Callable

from .constants import (
    CELL_SIZE,
    MAX_BEACONS,
    MAX_LAB_SIZE,
    MAX_TARGETS,
    MAX_WALL_CORNERS,
    MAX_WALLS,
    MAX_XML_ELEMENTS,
)
from .formats.lab import Lab, parse_lab, row_pattern_limit
from .physics.world import World


def _markers(size: float) -> list[str]:
    """``MAX_BEACONS`` beacons and ``MAX_TARGETS`` targets spread over the arena."""
    step = size / 11
    spots = [(step * (1 + i % 10), step * (1 + i // 10)) for i in range(max(MAX_BEACONS, MAX_TARGETS))]
    lines = [f'<Beacon X="{x:.3f}" Y="{y:.3f}" Height="2"/>' for x, y in spots[:MAX_BEACONS]]
    lines += [f'<Target X="{x:.3f}" Y="{y:.3f}" Radius="1"/>' for x, y in spots[:MAX_TARGETS]]
    return lines


def rows_lab(walls: int = MAX_WALLS, size: float = MAX_LAB_SIZE) -> str:
    """A ``size``-square lab whose even Rows hold ``walls`` vertical walls (``|``) in all, each
    pattern of the official length for the arena."""
    rows = int(size // CELL_SIZE)  # even Pos 0, 2, ..., one per cell row
    per_row, extra = divmod(walls, rows)
    width = row_pattern_limit(size) - 3  # the official length, 3·columns − 1
    lines = []
    for k in range(rows):
        n = per_row + (k < extra)
        pattern = ("  |" * n).ljust(width)
        lines.append(f'<Row Pos="{2 * k}" Pattern="{pattern}"/>')
    return _lab("rows", size, lines)


def free_walls_lab(walls: int = MAX_WALLS, corners: int = 4, size: float = MAX_LAB_SIZE) -> str:
    """A ``size``-square lab of ``walls`` free polygons of ``corners`` corners each, on a grid."""
    side = int(walls**0.5) + 1
    pitch = size / side
    lines = []
    for k in range(walls):
        cx, cy = pitch * (k % side + 0.5), pitch * (k // side + 0.5)
        r = pitch / 4
        pts = [
            (cx + r * math.cos(2 * math.pi * i / corners), cy + r * math.sin(2 * math.pi * i / corners))
            for i in range(corners)
        ]
        lines.append('<Wall Height="3">' + "".join(f'<Corner X="{x!r}" Y="{y!r}"/>' for x, y in pts) + "</Wall>")
    return _lab("free walls", size, lines)


def many_elements_lab(size: float = MAX_LAB_SIZE) -> str:
    """A lab of ``MAX_XML_ELEMENTS`` elements: the limits' beacons and targets, then unknown ones."""
    markers = _markers(size)
    filler = ["<Note/>"] * (MAX_XML_ELEMENTS - 1 - len(markers))
    return _lab("many elements", size, [*markers, *filler], with_markers=False)


def _lab(name: str, size: float, lines: list[str], with_markers: bool = True) -> str:
    body = (_markers(size) if with_markers else []) + lines
    return f'<Lab Name="{name}" Width="{size:g}" Height="{size:g}">\n' + "\n".join(body) + "\n</Lab>\n"


def largest_labs() -> dict[str, str]:
    """The lab texts at the limits, by name (each accepted; one element more is refused)."""
    return {
        f"{MAX_WALLS} Row walls": rows_lab(),
        f"{MAX_WALLS} free walls": free_walls_lab(),
        f"{MAX_WALL_CORNERS // 100} walls of 100 corners": free_walls_lab(MAX_WALL_CORNERS // 100, 100),
        f"{MAX_XML_ELEMENTS} elements": many_elements_lab(),
    }


def _times(fn: Callable[[], object], repeats: int) -> list[float]:
    """Seconds per call; each result is freed after its clock stops (freeing is not building)."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        out.append(time.perf_counter() - t0)
        del result
    return out


def _world_with_outline(lab: Lab) -> World:
    """The World and its outline space, which a lab with lines builds at its first line reading."""
    world = World(lab)
    world.outline_distance(0.0, 0.0, 0.0)
    return world


def _summary(times: list[float]) -> str:
    return f"{min(times):.3f} / {statistics.median(times):.3f} / {max(times):.3f} s"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ciberrato_gym.bench_build", description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="builds per lab (default 5)")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")
    print("lab | bytes | walls | parse | World() | World() + outline (labs with lines); min / median / max")
    for name, text in largest_labs().items():
        lab = parse_lab(text, name)
        parse = _times(functools.partial(parse_lab, text, name), args.repeats)
        build = _times(functools.partial(World, lab), args.repeats)
        both = _times(functools.partial(_world_with_outline, lab), args.repeats)
        print(f"{name} | {len(text)} | {len(lab.walls)} | {_summary(parse)} | {_summary(build)} | {_summary(both)}")
    return 0


if __name__ == "__main__":
    from .errors import run_cli

    run_cli(main)
