"""Planning: the shortest closed tour from target 0 through every found target, over BFS distances
on the explored map, expanded into the cell-by-cell path of the official ``.path`` file.

The tour search itself is the exact Held–Karp shared with the reference scorer
(``ciberrato_gym.scoring.reference.shortest_closed_tour``), so agent and grader agree on ties.
Unreachable targets are left out; with no other target the path is just the start.
"""

from __future__ import annotations

from .exploration import bfs, depths, route_to
from .mapping import Cell, MazeMap


def tour_path(m: MazeMap, start: Cell = (0, 0), targets: dict[int, Cell] | None = None) -> list[Cell]:
    """Cells of the best closed tour start → targets → start, both ends included.

    ``targets`` (id → cell) defaults to the ones the ground sensor found.
    """
    from ciberrato_gym.scoring import shortest_closed_tour

    chosen = m.targets if targets is None else targets
    cells = [c for k, c in sorted(chosen.items()) if k != 0 and c != start]
    nodes = [start, *dict.fromkeys(cells)]  # de-duplicated, order kept
    reach, _ = bfs(m, start)
    nodes = [c for c in nodes if c in reach]  # drop what the explored map cannot reach
    parents = [bfs(m, c)[0] for c in nodes]
    dist = [[steps[b] for b in nodes] for steps in map(depths, parents)]
    order, _ = shortest_closed_tour(dist)
    path = [start]
    for a, b in zip(order, order[1:]):
        path.extend(route_to(parents[a], nodes[b]))
    return path


def path_text(cells: list[Cell]) -> str:
    from ciberrato_gym.scoring import format_path

    return format_path(cells)
