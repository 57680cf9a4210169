"""The reference files the simulator writes at Time 0: ``mapping.out`` and ``planning.out`` (spec §8.2–8.3).

Procedure (§8.2): mark every wall between neighbouring cells and against the border with the
centre-to-centre ray test; flood-fill ``X`` from the start over the non-corner positions that are
still spaces; erase walls with no ``X`` on either side; write ``I`` at the start. planning.out
adds target digits, the shortest closed tour from target 0 and its length (§8.3).

Which mode writes which file is a row of :data:`.modes.MODES`; :func:`reference_file` reads it
(2 and 3 are written here, 5 and 6, the line years, in :mod:`.linemap`).

Defined behaviour where the original gives none:

* a target cell that is not reachable from target 0 is left out of the tour (its digit is still
  drawn); the tour visits every target reachable from target 0;
* no targets: the tour is ``[]`` with length 0 (planning.out's tour line is empty);
  one target: ``[0, 0]`` with length 0;
* targets ≥ 10 are drawn as ``chr(ord('0') + i)``, as a C++ ``'0' + i`` would.
"""

from __future__ import annotations

from collections import deque
from functools import cache

from ..constants import CELL_SIZE
from ..formats.grid import Grid
from ..formats.lab import Lab
from .cells import DIRECTIONS, Cell, CellGraph, cell_of
from .mapfile import EMPTY, OPEN, START, WALL_HORIZONTAL, WALL_VERTICAL, MapCanvas

MAX_TOUR_TARGETS = 12  # targets besides target 0; the exact tour search is O(2^n n^2)


def _offset(cell: Cell, start: Cell) -> Cell:
    return cell[0] - start[0], cell[1] - start[1]


def _mark_walls(canvas: MapCanvas, graph: CellGraph, start: Cell) -> None:
    """Step 1: a wall char at every separator of an arena cell the ray test finds closed."""
    for cell in graph.cells():
        for dx, dy in DIRECTIONS:
            other = (cell[0] + dx, cell[1] + dy)
            a, b = _offset(cell, start), _offset(other, start)
            position = canvas.separator_position(a, b)
            if canvas.contains(*position) and not graph.is_open(cell, other):
                canvas.mark_wall(a, b)


def _flood_open(canvas: MapCanvas) -> None:
    """Step 2: ``X`` over every non-corner space 4-connected to the start position."""
    origin = canvas.centre
    canvas.put(*origin, OPEN)
    queue = deque([origin])
    while queue:
        lx, ly = queue.popleft()
        for dx, dy in DIRECTIONS:
            nx, ny = lx + dx, ly + dy
            if canvas.contains(nx, ny) and not canvas.is_corner(nx, ny) and canvas.get(nx, ny) == EMPTY:
                canvas.put(nx, ny, OPEN)
                queue.append((nx, ny))


def _erase_lonely_walls(canvas: MapCanvas) -> None:
    """Step 3: walls with no ``X`` on either side are erased (unreachable areas stay blank)."""
    for ly in range(canvas.lines):
        for lx in range(canvas.columns):
            char = canvas.get(lx, ly)
            if char == WALL_VERTICAL:
                sides = (canvas.get(lx - 1, ly), canvas.get(lx + 1, ly))
            elif char == WALL_HORIZONTAL:
                sides = (canvas.get(lx, ly - 1), canvas.get(lx, ly + 1))
            else:
                continue
            if OPEN not in sides:
                canvas.put(lx, ly, EMPTY)


def _canvas(lab: Lab, start: tuple[float, float], graph: CellGraph, digits: bool) -> MapCanvas:
    start_cell = cell_of(*start)
    canvas = MapCanvas()
    _mark_walls(canvas, graph, start_cell)
    _flood_open(canvas)
    _erase_lonely_walls(canvas)
    canvas.mark_cell(0, 0, START)
    if digits:
        for i, target in enumerate(lab.targets):
            lx, ly = canvas.cell_position(*_offset(cell_of(target.x, target.y), start_cell))
            if canvas.contains(lx, ly):
                canvas.put(lx, ly, chr(ord("0") + i))
    return canvas


def reference_map(lab: Lab, start: tuple[float, float]) -> list[str]:
    """The 27 lines (55 characters, no newline) of ``mapping.out`` for a robot starting at ``start``."""
    return mapping_out(lab, start).splitlines()


def mapping_out(lab: Lab, start: tuple[float, float]) -> str:
    """The full text of ``mapping.out`` (``--scoring 2``)."""
    return _canvas(lab, start, CellGraph(lab), digits=False).to_text()


def _target_steps(lab: Lab, graph: CellGraph) -> list[dict[Cell, int]]:
    return [graph.steps_from(cell_of(t.x, t.y)) for t in lab.targets]


def _tour(lab: Lab, graph: CellGraph) -> tuple[list[int], float]:
    if not lab.targets:
        return [], 0.0
    steps = _target_steps(lab, graph)
    cells = [cell_of(t.x, t.y) for t in lab.targets]
    others = [i for i in range(1, len(cells)) if cells[i] in steps[0]]
    if len(others) > MAX_TOUR_TARGETS:
        raise ValueError(f"{lab.name}: {len(others) + 1} targets are too many for the exact tour search")
    nodes = [0, *others]
    dist = [[steps[a][cells[b]] for b in nodes] for a in nodes]
    order, total = shortest_closed_tour(dist)
    return [nodes[k] for k in order], CELL_SIZE * total  # one cell step is CELL_SIZE units (§8.3)


def shortest_closed_tour(dist: list[list[int]]) -> tuple[list[int], int]:
    """Exact shortest tour 0 → all nodes → 0 over a distance matrix, and its length.

    Held-Karp over the *remaining* set, so the tour can be rebuilt choosing, at each step, the
    smallest next node that still achieves the optimum: the result is the lexicographically first
    optimal tour, i.e. what a brute force over permutations in lexicographic order keeping the
    first strict minimum returns (the reference files choose ``0 1 3 2 0`` over its reverse).
    """
    n = len(dist)
    if n == 0:
        return [], 0
    full = (1 << n) - 1

    @cache
    def rest(visited: int, last: int) -> int:
        if visited == full:
            return dist[last][0]
        return min(dist[last][k] + rest(visited | 1 << k, k) for k in range(n) if not visited >> k & 1)

    total = rest(1, 0)
    order, visited, last = [0], 1, 0
    while visited != full:
        target = rest(visited, last)
        last = next(k for k in range(n) if not visited >> k & 1 and dist[last][k] + rest(visited | 1 << k, k) == target)
        visited |= 1 << last
        order.append(last)
    order.append(0)
    return order, total


def best_tour(lab: Lab, start: tuple[float, float]) -> tuple[list[int], float]:
    """Target ids of the shortest closed tour from target 0 (``[0, …, 0]``) and its length in units.

    ``start`` is accepted for symmetry with the map functions; the tour only depends on the targets.
    """
    del start  # the tour starts at target 0, wherever the robot starts
    return _tour(lab, CellGraph(lab))


def planning_out(lab: Lab, start: tuple[float, float]) -> str:
    """The full text of ``planning.out`` (``--scoring 3``): digit map, tour line, length line."""
    graph = CellGraph(lab)
    order, length = _tour(lab, graph)
    tour_line = "".join(f" {i}" for i in order)
    return _canvas(lab, start, graph, digits=True).to_text() + f"{tour_line}\n{length:f}\n"


def reference_file(mode: int, lab: Lab, start: tuple[float, float] | Grid) -> tuple[str, str] | None:
    """(file name, text) of the reference file ``--scoring mode`` writes at Time 0, or ``None``:
    :func:`.modes.reference_file`, the row of the mode in the table of modes."""
    from .modes import reference_file as from_table  # the table imports this module's writers

    return from_table(mode, lab, start)
