"""Random line-following labs (the 2022/23 and 2023/24 kind): a closed loop of painted lines.

The line network of those years lives on the even-coordinate nodes of the 28 × 14 arena (spec
§7.2): every Row has ``Height="0"``, ``-`` in an odd row paints a horizontal line between two
nodes, ``|`` in an even row a vertical one, ``/`` and ``\\`` a 45° diagonal across a 2 × 2
square. A generated lab is the outline of a random simply connected set of those squares
(grown square by square, rejecting any square that would pinch the outline or close a hole), so
the outline is one simple closed line; a fraction ``diagonals`` of its convex corners is then
cut by a 45° line, as in the 2023/24 loops. Mode 4 (2022/23) cannot follow diagonals
(§8.5.3): use ``diagonals=0`` for it.

The start is a node of the loop with a line going east (the loop walks of modes 4 and 7 take
their first step east, §8.5.3–§8.5.4), facing east; beacons and targets sit on other loop
nodes (beacon 0 = target 0 = the start, as in the line C3/C4 labs). Everything is drawn from
``numpy.random.default_rng(seed)``: the same seed gives the same lab.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from .constants import CELL_SIZE
from .formats.grid import Grid, Position
from .formats.lab import Beacon, Lab, Row, Target

LINE_HEIGHT = 0.0  # every Row of the line years (§7.2)
LINE_BEACON_HEIGHT = 4.0  # the beacons of the line labs
LINE_TARGET_RADIUS = 1.0
NODE_COLUMNS = range(1, 14)  # node x = 2i for i = 1..13 (x = 2 … 26), as in the official labs
NODE_ROWS = range(1, 7)  # node y = 2j for j = 1..6 (y = 2 … 12)
PATTERN_LENGTH = 41  # 14 columns × 3 − 1 (§7.2)
ROW_POSITIONS = 13  # Pos 0 … 12 for the 7 cell rows of a 14-high arena

Node = tuple[int, int]  # (i, j): the node at (2i, 2j)
Square = tuple[int, int]  # the 2 × 2 square with lower-left node (i, j)
Edge = tuple[Node, Node]  # sorted pair of nodes


def _edge(a: Node, b: Node) -> Edge:
    return (a, b) if a < b else (b, a)


def _square_edges(sq: Square) -> list[Edge]:
    i, j = sq
    return [_edge((i, j), (i + 1, j)), _edge((i, j + 1), (i + 1, j + 1)), _edge((i, j), (i, j + 1)),
            _edge((i + 1, j), (i + 1, j + 1))]  # fmt: skip


def _all_squares() -> list[Square]:
    return [(i, j) for j in NODE_ROWS[:-1] for i in NODE_COLUMNS[:-1]]


def outline(squares: set[Square]) -> set[Edge]:
    """The edges that bound exactly one square of the set."""
    count: dict[Edge, int] = defaultdict(int)
    for sq in squares:
        for e in _square_edges(sq):
            count[e] += 1
    return {e for e, n in count.items() if n == 1}


def is_simple_loop(edges: set[Edge]) -> bool:
    """True if the edges form exactly one closed path with every node of degree 2."""
    if not edges:
        return False
    links: dict[Node, list[Node]] = defaultdict(list)
    for a, b in edges:
        links[a].append(b)
        links[b].append(a)
    if any(len(v) != 2 for v in links.values()):
        return False
    start = next(iter(links))
    prev, node, steps = start, links[start][0], 1
    while node != start:
        a, b = links[node]
        prev, node = node, b if a == prev else a
        steps += 1
    return steps == len(edges)


def _grow(rng: np.random.Generator, size: int) -> set[Square]:
    """A random simply connected set of ``size`` squares whose outline is one simple loop."""
    squares = _all_squares()
    shape = {squares[int(rng.integers(len(squares)))]}
    while len(shape) < size:
        candidates = sorted(
            {(i + di, j + dj) for i, j in shape for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))} - shape
        )
        candidates = [sq for sq in candidates if sq in set(squares)]
        rng.shuffle(candidates)
        for sq in candidates:
            if is_simple_loop(outline(shape | {sq})):
                shape.add(sq)
                break
        else:
            break  # no square can be added without pinching: keep what we have
    return shape


def _links(edges: set[Edge]) -> dict[Node, list[Node]]:
    links: dict[Node, list[Node]] = defaultdict(list)
    for a, b in edges:
        links[a].append(b)
        links[b].append(a)
    return links


def _cut_corners(rng: np.random.Generator, edges: set[Edge], shape: set[Square], fraction: float) -> set[Edge]:
    """Replace a fraction of the convex corners by 45° lines (at most one per square, never two
    corners that share an edge, so no two diagonals cross or touch)."""
    links = _links(edges)
    corners = []
    for node, (a, b) in sorted(links.items()):
        if a[0] != b[0] and a[1] != b[1]:  # one horizontal and one vertical edge: a corner
            square = (min(a[0], b[0], node[0]), min(a[1], b[1], node[1]))
            if square in shape:  # the square inside the corner belongs to the shape: convex
                corners.append((node, a, b, square))
    rng.shuffle(corners)
    cut: set[Square] = set()
    used: set[Node] = set()
    result = set(edges)
    for node, a, b, square in corners[: round(fraction * len(corners))]:
        if square in cut or {node, a, b} & used:
            continue
        result -= {_edge(node, a), _edge(node, b)}
        result.add(_edge(a, b))
        cut.add(square)
        used |= {node, a, b}
    return result


def _rows(edges: set[Edge]) -> list[Row]:
    """The Row patterns painting ``edges`` (§7.2), top row (Pos 12) first as in the official files."""
    chars = [[" "] * PATTERN_LENGTH for _ in range(ROW_POSITIONS)]
    for (i0, j0), (i1, j1) in edges:
        if j0 == j1:  # horizontal, at y = 2j: odd Pos 2j − 1, column 3·i0 covers x ∈ [2i0, 2i0 + 2]
            chars[2 * j0 - 1][3 * i0] = chars[2 * j0 - 1][3 * i0 + 1] = "-"
        elif i0 == i1:  # vertical, at x = 2i: even Pos 2j0, the separator column 3(i − 1) + 2
            chars[2 * j0][3 * i0 - 1] = "|"
        else:  # diagonal across the square with lower-left node (i0, min(j)): even Pos 2·min(j), column 3·i0
            chars[2 * min(j0, j1)][3 * i0] = "/" if j1 > j0 else "\\"
    for pos in range(1, ROW_POSITIONS, 2):  # '+' marks the nodes in the odd rows, as the official files do
        for i in range(1, 14):
            if chars[pos][3 * i - 1] == " ":
                chars[pos][3 * i - 1] = "+"
    return [Row(pos, "".join(chars[pos]), LINE_HEIGHT) for pos in reversed(range(ROW_POSITIONS))]


def _loop_nodes(edges: set[Edge]) -> list[Node]:
    return sorted(_links(edges))


def _start_node(edges: set[Edge]) -> Node:
    """The top-left loop node with a line going east (the official loops start in the upper
    left, e.g. at (4, 10))."""
    east = [a for a, b in edges if a[1] == b[1]]
    return min(east, key=lambda n: (-n[1], n[0]))


def generate_line_lab(seed: int, beacons: int = 3, squares: int = 20, diagonals: float = 0.5) -> tuple[Lab, Grid]:
    """A random line-following lab: a closed line of about ``squares`` 2×2 squares' outline, a
    fraction ``diagonals`` of its convex corners cut at 45°, ``beacons`` beacons/targets on its
    nodes (the first at the start), and its one-slot grid."""
    if not 1 <= beacons <= 10:
        raise ValueError(f"beacons must be 1..10 (planning.out marks targets by one digit), got {beacons}")
    if not 1 <= squares <= len(_all_squares()):
        raise ValueError(f"squares must be 1..{len(_all_squares())}, got {squares}")
    if not 0.0 <= diagonals <= 1.0:
        raise ValueError(f"diagonals is a fraction of corners to cut, 0..1, got {diagonals}")
    rng = np.random.default_rng(seed)
    shape = _grow(rng, squares)
    edges = _cut_corners(rng, outline(shape), shape, diagonals)
    start = _start_node(edges)
    others = [n for n in _loop_nodes(edges) if n != start]
    if beacons - 1 > len(others):
        raise ValueError(f"the loop has only {len(others) + 1} nodes, fewer than {beacons} beacons")
    picks = sorted(rng.choice(len(others), size=beacons - 1, replace=False).tolist())
    nodes = [start] + [others[k] for k in picks]
    points = [(CELL_SIZE * i, CELL_SIZE * j) for i, j in nodes]
    lab = Lab(
        name=f"ciberrato-gym line lab seed {seed} ({squares} squares, diagonals {diagonals:g})",
        width=28.0,
        height=14.0,
        beacons=tuple(Beacon(x, y, LINE_BEACON_HEIGHT) for x, y in points),
        targets=tuple(Target(x, y, LINE_TARGET_RADIUS) for x, y in points),
        layout=tuple(_rows(edges)),
    )
    return lab, Grid((Position(points[0][0], points[0][1], 0.0),))
