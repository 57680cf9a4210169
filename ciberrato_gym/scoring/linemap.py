"""The line years' reference files: ``mapping.out`` (``--scoring 5``) and ``planning.out`` (6) (spec §8.5.6).

* **Size**: (⌊W⌋/2 − 2)·4 + 1 characters × (⌊H⌋/2 − 2)·4 + 1 lines (49 × 21 for the 28 × 14 arena), one
  character per unit, centred on the even node at or below-left of the start: node (2cx, 2cy) sits at
  (2(cx − ⌊x0/2⌋) + 24, 2(cy − ⌊y0/2⌋) + 10), line 0 being the bottom one.
* **Content**: four passes over the nodes, each probe being "inside a line" (the line sensor's test):
  ``|`` above a node, ``-`` right of it, ``/`` up-right, ``\\`` down-right, in this order (so a square
  crossed by both diagonals shows ``\\``); then ``I`` at the centre; in mode 6 the digit i at target i's
  node. No flood fill, no reachability: every line of the lab is drawn.
* **Tour** (mode 6, at least 2 beacons): nodes at even points, links of length 2 along the axes and 2√2
  along the diagonals where the lines run; beacon distances are shortest paths; every order of beacons
  1 … n−1 in lexicographic order, the first strictly shorter than the best so far (initially 2147483647)
  kept; ids written `` i``, the length ``%f``. A beacon on a separate piece of line is FLT_MAX away, so no
  tour beats 2147483647: the tour line is empty and the length ``2147483647.000000``.

**Agents** write their line map with the same class: :meth:`LineMap.blank` is an empty 49 × 21 map whose
nodes are given relative to the start node, in units (even numbers, nodes are 2 apart);
:meth:`LineMap.mark_line` draws the line between two neighbouring nodes (``-`` ``|`` ``/`` ``\\`` half-way),
:meth:`LineMap.mark_start` the ``I`` and :meth:`LineMap.mark_target` a digit. Line paths are
:func:`~ciberrato_gym.scoring.mapfile.format_path` with ``scale=1`` (points already in units).

Where the simulator has undefined behaviour this module chooses:

* a beacon that is not a node (no line touches it) aborts the simulator after the map lines
  (``cbgraph::dist could not find node``); here it raises :class:`ValueError` naming the beacon;
* a character that would fall outside the map (the simulator has no bounds check) is not drawn;
* digits are drawn for i < min(beacons, targets).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Iterator

from ..constants import LINE_MAP_COLUMNS, LINE_MAP_LINES
from ..formats.lab import Lab
from ..physics.polygon_index import PolygonIndex
from ..physics.world import point_in_polygon

LINE_START = "I"
LINE_VERTICAL, LINE_HORIZONTAL, LINE_RISING, LINE_FALLING = "|", "-", "/", "\\"
PROBE_OFFSET = 0.5  # the probes sit half a unit from the node
NODE_STEP = 2  # line nodes are every 2 units
STRAIGHT_LENGTH = 2.0
DIAGONAL_LENGTH = 2 * math.sqrt(2)
NO_TOUR_LENGTH = 2147483647.0  # the best length a tour must beat (INT_MAX); unconnected beacons are FLT_MAX apart
MAX_TOUR_BEACONS = 10  # beacons 1 … 9: 9! orders, the most the brute force tries here

Node = tuple[int, int]


class LineNetwork:
    """Point-in-line queries over a lab's walls (every polygon but the border, as the line sensor sees them)."""

    def __init__(self, lab: Lab) -> None:
        self.lab = lab
        self._index = PolygonIndex([w.corners for w in lab.walls], point_in_polygon)

    def inside(self, x: float, y: float) -> bool:
        """Inside any line polygon (even-odd rule per polygon)."""
        return self._index.inside_any(x, y)


def map_size(lab: Lab) -> tuple[int, int]:
    """(characters, lines) of the line map: (⌊W⌋/2 − 2)·4 + 1 by (⌊H⌋/2 − 2)·4 + 1."""
    return (int(lab.width) // 2 - 2) * 4 + 1, (int(lab.height) // 2 - 2) * 4 + 1


class LineMap:
    """The character grid of a line map, (lx, ly) with ly = 0 at the bottom, centred on the start's node.

    ``origin`` (ix, iy) is the start's node in node steps: node (2cx, 2cy) is drawn at
    (2(cx − ix) + 24, 2(cy − iy) + 10). :meth:`for_lab` places a lab's reference map; :meth:`blank`
    (origin (0, 0)) is an agent's map, whose nodes are relative to the start node.
    """

    def __init__(self, columns: int = LINE_MAP_COLUMNS, lines: int = LINE_MAP_LINES, origin: Node = (0, 0)) -> None:
        self.columns, self.lines = columns, lines
        self.centre = (self.columns // 2, self.lines // 2)
        self.origin = origin
        self._chars = [[" "] * self.columns for _ in range(self.lines)]

    @classmethod
    def for_lab(cls, lab: Lab, start: tuple[float, float]) -> LineMap:
        """The empty map of ``lab``'s size, centred on the node at or below-left of ``start`` (§8.5.6)."""
        columns, lines = map_size(lab)
        return cls(columns, lines, (math.floor(start[0] / NODE_STEP), math.floor(start[1] / NODE_STEP)))

    @classmethod
    def blank(cls, columns: int = LINE_MAP_COLUMNS, lines: int = LINE_MAP_LINES) -> LineMap:
        """An agent's empty map (49 × 21): nodes are given in units relative to the start node."""
        return cls(columns, lines)

    def position(self, cx: int, cy: int) -> tuple[int, int]:
        """(lx, ly) of the node (2cx, 2cy)."""
        return 2 * (cx - self.origin[0]) + self.centre[0], 2 * (cy - self.origin[1]) + self.centre[1]

    def put(self, lx: int, ly: int, char: str) -> None:
        if 0 <= lx < self.columns and 0 <= ly < self.lines:  # the simulator writes outside its array
            self._chars[ly][lx] = char

    # --- an agent's map: nodes in units relative to the start node -------------------------------

    def _node(self, node: tuple[int, int]) -> tuple[int, int]:
        """(lx, ly) of a node given in units relative to the start node (both even)."""
        if node[0] % NODE_STEP or node[1] % NODE_STEP:
            raise ValueError(f"line node {node} is not a node: nodes are every {NODE_STEP} units (even x and y)")
        return self.centre[0] + node[0], self.centre[1] + node[1]

    def mark_line(self, a: tuple[int, int], b: tuple[int, int]) -> None:
        """The line from node ``a`` to its neighbour ``b`` (2 units apart on an axis or a 45° diagonal)."""
        (ax, ay), (bx, by) = self._node(a), self._node(b)
        dx, dy = bx - ax, by - ay
        if (dx, dy) == (0, 0) or abs(dx) not in (0, NODE_STEP) or abs(dy) not in (0, NODE_STEP):
            raise ValueError(f"line nodes {a} and {b} are not neighbours (2 units apart, straight or at 45°)")
        char = LINE_VERTICAL if dx == 0 else LINE_HORIZONTAL if dy == 0 else LINE_RISING if dx == dy else LINE_FALLING
        self.put((ax + bx) // 2, (ay + by) // 2, char)

    def mark_start(self) -> None:
        """The ``I`` at the start node."""
        self.put(*self.centre, LINE_START)

    def mark_target(self, target: int, node: tuple[int, int]) -> None:
        """Target ``target``'s digit at a node (units relative to the start node); target 0 replaces the ``I``."""
        self.put(*self._node(node), chr(48 + target))

    def to_text(self) -> str:
        return "".join("".join(self._chars[ly]) + "\n" for ly in reversed(range(self.lines)))


def _draw_lines(grid: LineMap, network: LineNetwork, lab: Lab) -> None:
    """The four passes, in the simulator's order and with its loop bounds (§8.5.6)."""
    half_w, half_h = int(lab.width) // 2, int(lab.height) // 2
    wide = range(1, grid.columns - 1)  # cx = 1 … 47: the map width, not the arena's
    h = PROBE_OFFSET
    passes = [  # (char, cx range, cy range, probe offset from the node, char offset from the node)
        (LINE_VERTICAL, range(1, half_w), range(1, half_h - 1), (0.0, h), (0, 1)),
        (LINE_HORIZONTAL, wide, range(1, half_h), (h, 0.0), (1, 0)),
        (LINE_RISING, wide, range(1, half_h - 1), (h, h), (1, 1)),
        (LINE_FALLING, wide, range(2, half_h), (h, -h), (1, -1)),
    ]
    for char, xs, ys, (px, py), (ox, oy) in passes:
        for cx in xs:
            for cy in ys:
                if network.inside(NODE_STEP * cx + px, NODE_STEP * cy + py):
                    lx, ly = grid.position(cx, cy)
                    grid.put(lx + ox, ly + oy, char)


def line_map(lab: Lab, start: tuple[float, float], digits: bool, network: LineNetwork | None = None) -> str:
    """The map lines (with a newline each) of mapping.out (``digits=False``) or planning.out."""
    network = network or LineNetwork(lab)
    grid = LineMap.for_lab(lab, start)
    _draw_lines(grid, network, lab)
    grid.put(*grid.centre, LINE_START)
    if digits:
        for i, target in enumerate(lab.targets[: len(lab.beacons)]):
            grid.put(*grid.position(math.floor(target.x / NODE_STEP), math.floor(target.y / NODE_STEP)), chr(48 + i))
    return grid.to_text()


# --- the tour --------------------------------------------------------------------------------------------


Steps = tuple[int, int]  # (straight links, diagonal links) of a path: its length is 2·s + 2√2·d


def _length(steps: Steps) -> float:
    """One formula for every length, so that equal step counts give bit-equal lengths (exact ties)."""
    return STRAIGHT_LENGTH * steps[0] + DIAGONAL_LENGTH * steps[1]


def _links(lab: Lab, network: LineNetwork) -> Iterator[tuple[Node, Node, Steps]]:
    """The graph's links (§8.5.6), with the simulator's ranges for the 28 × 14 arena generalised by size."""
    w, hgt = int(lab.width), int(lab.height)
    h = PROBE_OFFSET
    kinds = [  # (x range, y range, probe offset, other end, steps)
        (range(2, w - 3, 2), range(2, hgt - 1, 2), (h, 0.0), (2, 0), (1, 0)),
        (range(2, w - 1, 2), range(2, hgt - 3, 2), (0.0, h), (0, 2), (1, 0)),
        (range(2, w - 3, 2), range(2, hgt - 3, 2), (h, h), (2, 2), (0, 1)),
        (range(2, w - 3, 2), range(4, hgt - 1, 2), (h, -h), (2, -2), (0, 1)),
    ]
    for xs, ys, (px, py), (dx, dy), steps in kinds:
        for x in xs:
            for y in ys:
                if network.inside(x + px, y + py):
                    yield (x, y), (x + dx, y + dy), steps


def _graph(lab: Lab, network: LineNetwork) -> dict[Node, list[tuple[Node, Steps]]]:
    graph: dict[Node, list[tuple[Node, Steps]]] = {}
    for a, b, steps in _links(lab, network):
        graph.setdefault(a, []).append((b, steps))
        graph.setdefault(b, []).append((a, steps))
    return graph


def _distances(graph: dict[Node, list[tuple[Node, Steps]]], source: Node) -> dict[Node, Steps]:
    """Dijkstra from ``source``: the step counts of a shortest path to every node it reaches.

    Lengths 2s + 2√2d of different counts differ by far more than rounding (√2 is irrational), so the
    float key orders them rightly and equal lengths always have equal counts.
    """
    best: dict[Node, Steps] = {source: (0, 0)}
    heap: list[tuple[float, Steps, Node]] = [(0.0, (0, 0), source)]
    while heap:
        length, steps, node = heapq.heappop(heap)
        if steps != best[node]:
            continue
        for other, (s, d) in graph[node]:
            reached = (steps[0] + s, steps[1] + d)
            if other not in best or _length(reached) < _length(best[other]):
                best[other] = reached
                heapq.heappush(heap, (_length(reached), reached, other))
    return best


def _beacon_nodes(lab: Lab, graph: dict[Node, list[tuple[Node, Steps]]]) -> list[Node]:
    nodes = []
    for i, beacon in enumerate(lab.beacons):
        node = (int(beacon.x), int(beacon.y))
        if node != (beacon.x, beacon.y) or node not in graph:
            raise ValueError(
                f"{lab.name}: beacon {i} at ({beacon.x:g}, {beacon.y:g}) is not a node of the line network "
                "(no line touches it); the official simulator aborts there (cbgraph::dist could not find node)"
            )
        nodes.append(node)
    return nodes


def line_tour(lab: Lab, network: LineNetwork | None = None) -> tuple[list[int], float]:
    """The best closed tour over the beacons (ids, from 0 back to 0) and its length; ``([], 2147483647.0)``
    when no tour is shorter than 2147483647 (a beacon on a separate piece of line).

    Ties go to the lexicographically first order: a tour and its reverse are equally long (the
    simulator's file for rmi-2324 C3 keeps ``0 1 2 0`` over ``0 2 1 0``).
    """
    graph = _graph(lab, network or LineNetwork(lab))
    nodes = _beacon_nodes(lab, graph)
    if len(nodes) > MAX_TOUR_BEACONS:
        raise ValueError(f"{lab.name}: {len(nodes)} beacons are too many for the brute-force tour (at most "
                         f"{MAX_TOUR_BEACONS})")  # fmt: skip
    reach = [_distances(graph, node) for node in nodes]
    steps = [[reach[a].get(b) for b in nodes] for a in range(len(nodes))]  # None: FLT_MAX, never in a best tour
    best, best_order = NO_TOUR_LENGTH, None
    for order in itertools.permutations(range(1, len(nodes))):
        tour = (0, *order, 0)
        legs = [steps[a][b] for a, b in zip(tour, tour[1:])]
        if None in legs:
            continue
        length = _length((sum(leg[0] for leg in legs), sum(leg[1] for leg in legs)))  # type: ignore[index, misc]
        if length < best:
            best, best_order = length, tour
    return (list(best_order) if best_order else []), best


def line_mapping_out(lab: Lab, start: tuple[float, float]) -> str:
    """The full text of mapping.out in ``--scoring 5``."""
    return line_map(lab, start, digits=False)


def line_planning_out(lab: Lab, start: tuple[float, float]) -> str:
    """The full text of planning.out in ``--scoring 6``: the map with digits, then the tour if ≥ 2 beacons."""
    network = LineNetwork(lab)
    text = line_map(lab, start, digits=True, network=network)
    if len(lab.beacons) < 2:
        return text
    order, length = line_tour(lab, network)
    return text + "".join(f" {i}" for i in order) + f"\n{length:f}\n"
