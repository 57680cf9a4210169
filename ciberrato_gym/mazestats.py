"""What kind of maze a lab is: wall density, dead-end share, loops and straight-run lengths of its cell graph.

The numbers that tell maze families apart (``mazegen``'s ``family=``) and that the ``official``
family learns from the shipped C4 labs. A maze is taken as its set of open passages between
4-neighbouring cells: :func:`lab_passages` reads them from any lab with the simulator's own ray
test (``scoring.cells.CellGraph``), so the statistics of a generated maze are measured on its
file exactly as those of an official one.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass

from .formats.lab import Lab
from .scoring.cells import CellGraph

Cell = tuple[int, int]
Passage = tuple[Cell, Cell]  # (cell, its east or north neighbour)


def inner_passages(columns: int, rows: int) -> list[Passage]:
    """Every pair of 4-neighbouring cells, in a fixed order (east pairs, then north pairs)."""
    east = [((i, j), (i + 1, j)) for j in range(rows) for i in range(columns - 1)]
    north = [((i, j), (i, j + 1)) for j in range(rows - 1) for i in range(columns)]
    return east + north


def lab_passages(lab: Lab) -> set[Passage]:
    """The open inner passages of a lab, by the simulator's ray test between cell centres."""
    graph = CellGraph(lab)
    return {(a, b) for a, b in inner_passages(lab.columns, lab.cell_rows) if graph.is_open(a, b)}


def degrees(opened: Iterable[Passage], columns: int, rows: int) -> dict[Cell, int]:
    """Open passages per cell."""
    count = {(i, j): 0 for i in range(columns) for j in range(rows)}
    for a, b in opened:
        count[a] += 1
        count[b] += 1
    return count


def run_lengths(opened: set[Passage], columns: int, rows: int) -> list[int]:
    """Lengths (in passages) of the maximal straight open runs along every row and every column."""
    runs: list[int] = []
    lines = [[((i, j), (i + 1, j)) for i in range(columns - 1)] for j in range(rows)]
    lines += [[((i, j), (i, j + 1)) for j in range(rows - 1)] for i in range(columns)]
    for line in lines:
        length = 0
        for passage in line + [None]:  # the sentinel closes the last run
            if passage is not None and passage in opened:
                length += 1
            elif length:
                runs.append(length)
                length = 0
    return runs


@dataclass(frozen=True)
class MazeStats:
    """The family-telling statistics of one maze (or the mean of several)."""

    wall_density: float  # closed inner passages / all inner passages
    dead_end_share: float  # cells with exactly one open side / cells
    loops: float  # independent cycles: open passages − cells + components (0 for a tree)
    mean_run: float  # mean straight run length, weighted by passage (a passage's run)
    run_histogram: tuple[float, ...]  # share of open passages in runs of length 1, 2, …, RUN_BINS (last: ≥)


RUN_BINS = 8  # runs of 8 passages or more share the last bin (a row has 13, a column 6)


def _components(opened: set[Passage], cells: Iterable[Cell]) -> int:
    parent = {c: c for c in cells}

    def root(c: Cell) -> Cell:
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    for a, b in opened:
        parent[root(a)] = root(b)
    return len({root(c) for c in parent})


def passage_stats(opened: set[Passage], columns: int, rows: int) -> MazeStats:
    """The statistics of a maze given as its open passages."""
    cells = columns * rows
    runs = run_lengths(opened, columns, rows)
    in_runs = Counter(min(r, RUN_BINS) for r in runs for _ in range(r))  # one count per passage
    total = sum(in_runs.values()) or 1
    deg = degrees(opened, columns, rows)
    return MazeStats(
        wall_density=1 - len(opened) / len(inner_passages(columns, rows)),
        dead_end_share=sum(d == 1 for d in deg.values()) / cells,
        loops=len(opened) - cells + _components(opened, deg),
        mean_run=sum(r * r for r in runs) / total,
        run_histogram=tuple(in_runs[k] / total for k in range(1, RUN_BINS + 1)),
    )


def open_blocks(opened: set[Passage], columns: int, rows: int) -> int:
    """2 × 2 blocks of cells with all four passages between them open (rooms have them, trees never)."""
    return sum(
        {((i, j), (i + 1, j)), ((i, j + 1), (i + 1, j + 1)), ((i, j), (i, j + 1)), ((i + 1, j), (i + 1, j + 1))}
        <= opened
        for i in range(columns - 1)
        for j in range(rows - 1)
    )


def lab_stats(lab: Lab) -> MazeStats:
    """The statistics of a lab, measured on its walls."""
    return passage_stats(lab_passages(lab), lab.columns, lab.cell_rows)


def mean_stats(many: list[MazeStats]) -> MazeStats:
    """Field-by-field mean (the histogram bin by bin)."""
    n = len(many)
    return MazeStats(
        wall_density=sum(s.wall_density for s in many) / n,
        dead_end_share=sum(s.dead_end_share for s in many) / n,
        loops=sum(s.loops for s in many) / n,
        mean_run=sum(s.mean_run for s in many) / n,
        run_histogram=tuple(sum(s.run_histogram[k] for s in many) / n for k in range(RUN_BINS)),
    )


def stats_distance(a: MazeStats, b: MazeStats) -> float:
    """How unlike two (mean) statistics are: |Δ wall density| + |Δ dead-end share| + the total
    variation distance of the run-length histograms (each term in [0, 1])."""
    tv = sum(abs(x - y) for x, y in zip(a.run_histogram, b.run_histogram)) / 2
    return abs(a.wall_density - b.wall_density) + abs(a.dead_end_share - b.dead_end_share) + tv
