"""Exploration: a breadth-first search to the nearest cell that still has something to learn.

A cell is worth going to if one of its sides is still unknown, or, while targets are missing, if
it was never visited (the ground sensor only sees a target from inside its cell). Cells whose
sides are all known from IR are skipped once every target is found — the student agent wasted
time visiting them. Neighbours are expanded straight-ahead first, so ties favour not turning.
With a ``turn_cost`` > 0 the search is a Dijkstra over (cell, heading) instead, where every change
of direction costs that many cells more: it trades a longer route for fewer stops and rotations.
With a ``home_weight`` w ≠ 0 the goal is the worthwhile cell with the least route cost plus w times
its distance from the start: w < 0 explores far cells first so that exploration ends near home and
the way back is short; w > 0 keeps exploration close to home. With ``endgame`` k > 0, once at most
k cells are left worth visiting the agent takes them in the order whose walk through all of them
and back home is shortest (all orders tried; later discoveries can still change the plan).
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Callable
from itertools import count, permutations

from .mapping import DIRS, OPEN, Cell, MazeMap


def bfs(
    m: MazeMap, start: Cell, heading: int = 0, goal: Callable[[Cell], bool] | None = None
) -> tuple[dict[Cell, Cell | None], Cell | None]:
    """Parents of the cells reachable from ``start`` over known-open sides (``start`` → None).

    With ``goal``, the search stops at the first (nearest) other cell satisfying it, returned second.
    """
    parent: dict[Cell, Cell | None] = {start: None}
    todo = deque([start])
    steps = [(d, DIRS[d]) for d in (heading % 4, (heading + 1) % 4, (heading + 3) % 4, (heading + 2) % 4)]
    sides = m.sides  # bound once: the planners run this search several times a replan
    while todo:
        c = todo.popleft()
        if goal is not None and c != start and goal(c):
            return parent, c
        states = sides(c)
        for d, (dx, dy) in steps:
            if states[d] != OPEN:
                continue
            n = (c[0] + dx, c[1] + dy)
            if n not in parent:
                parent[n] = c
                todo.append(n)
    return parent, None


def route_to(parent: dict[Cell, Cell | None], goal: Cell) -> list[Cell]:
    """The cells after the start up to ``goal``, from a ``bfs`` parent map."""
    path = []
    c: Cell | None = goal
    while c is not None and parent[c] is not None:
        path.append(c)
        c = parent[c]
    return path[::-1]


def depths(parent: dict[Cell, Cell | None]) -> dict[Cell, int]:
    """Each cell of a ``bfs`` parent map → its number of steps from the search's start."""
    steps: dict[Cell, int] = {}
    for c, p in parent.items():  # breadth-first order: a parent comes before its children
        steps[c] = 0 if p is None else steps[p] + 1
    return steps


def distances(m: MazeMap, source: Cell) -> dict[Cell, int]:
    """Cells reachable from ``source`` over known-open sides → their number of steps from it."""
    return depths(bfs(m, source)[0])


def shortest_route(m: MazeMap, start: Cell, goal: Cell, heading: int = 0) -> list[Cell] | None:
    # The search may stop at the goal: a parent, once set, never changes, so the route is the
    # one the whole search gives.
    parent, _ = bfs(m, start, heading, goal.__eq__)
    return route_to(parent, goal) if goal in parent else None


def worth_visiting(m: MazeMap, cell: Cell, need_visits: bool, extra: frozenset[Cell] = frozenset()) -> bool:
    """A side still unknown, or never visited while targets are missing (or a target is expected there)."""
    return not m.complete(cell) or (cell not in m.visited and (need_visits or cell in extra))


def cheapest_route(
    m: MazeMap, start: Cell, heading: int, goal: Callable[[Cell], bool], turn_cost: float
) -> list[Cell] | None:
    """Route to the cheapest other cell satisfying ``goal``: 1 per cell, ``turn_cost`` more per change of direction.

    A Dijkstra over (cell, heading), neighbours in ``bfs``'s straight-first order; None if no cell qualifies.
    """
    reached, parent = cheapest_states(m, start, heading, turn_cost)
    for c, (_, state) in reached.items():  # in order of cost
        if c != start and goal(c):
            return state_route(parent, state)
    return None


State = tuple[Cell, int]  # (cell, heading)


def cheapest_states(
    m: MazeMap, start: Cell, heading: int, turn_cost: float
) -> tuple[dict[Cell, tuple[float, State]], dict[State, State | None]]:
    """The Dijkstra of ``route_costs``: every reachable cell's cheapest (cost, state), in order of
    cost, and the parent of every state reached (``state_route`` turns one into its route)."""
    first = (start, heading % 4)
    tie = count()
    todo = [(0.0, next(tie), first)]
    best: dict[State, float] = {first: 0.0}
    parent: dict[State, State | None] = {first: None}
    reached: dict[Cell, tuple[float, State]] = {}
    while todo:
        cost, _, state = heapq.heappop(todo)
        if cost > best[state]:
            continue
        c, d = state
        if c not in reached:
            reached[c] = (cost, state)
        states = m.sides(c)
        for nd in (d, (d + 1) % 4, (d + 3) % 4, (d + 2) % 4):
            if states[nd] != OPEN:
                continue
            nxt = ((c[0] + DIRS[nd][0], c[1] + DIRS[nd][1]), nd)
            new = cost + 1.0 + (turn_cost if nd != d else 0.0)
            if new < best.get(nxt, float("inf")):
                best[nxt], parent[nxt] = new, state
                heapq.heappush(todo, (new, next(tie), nxt))
    return reached, parent


def state_route(parent: dict[State, State | None], state: State) -> list[Cell]:
    """The cells after the start up to ``state``'s cell, from a ``cheapest_states`` parent map."""
    path: list[Cell] = []
    at: State | None = state
    while at is not None and parent[at] is not None:
        path.append(at[0])
        at = parent[at]
    return path[::-1]


def route_costs(m: MazeMap, start: Cell, heading: int, turn_cost: float) -> dict[Cell, tuple[float, list[Cell]]]:
    """Every reachable cell's cheapest (cost, route) from ``start``: 1 per cell, ``turn_cost`` more
    per change of direction (a Dijkstra over (cell, heading), ``bfs``'s straight-first order on ties)."""
    reached, parent = cheapest_states(m, start, heading, turn_cost)
    return {c: (cost, state_route(parent, state)) for c, (cost, state) in reached.items()}


def home_weighted_route(
    m: MazeMap,
    start: Cell,
    heading: int,
    goal: Callable[[Cell], bool],
    turn_cost: float,
    home_weight: float,
    home: Cell,
) -> list[Cell] | None:
    """Route to the goal cell with the least route cost + ``home_weight`` × its distance from ``home``."""
    home_distance = distances(m, home)
    best: tuple[float, State] | None = None
    reached, parent = cheapest_states(m, start, heading, turn_cost)
    for c, (cost, state) in reached.items():  # in order of cost
        if c == start or not goal(c):
            continue
        score = cost + home_weight * home_distance.get(c, 0)
        if best is None or score < best[0]:
            best = (score, state)
    return None if best is None else state_route(parent, best[1])


def endgame_route(m: MazeMap, start: Cell, goal: Callable[[Cell], bool], home: Cell, k: int) -> list[Cell] | None:
    """With 1 … k cells worth visiting left: the route to the first cell of the shortest tour
    start → all of them → ``home`` (known-open sides only); None when there are more (or none)."""
    parent, _ = bfs(m, start)
    goals = [c for c in parent if c != start and goal(c)]
    if not goals or len(goals) > k:
        return None
    steps = {start: depths(parent), **{c: distances(m, c) for c in goals}}
    unreachable = 10**6  # home cut off from a goal: that order never wins

    def walk(order: tuple[Cell, ...]) -> int:
        legs = zip((start, *order), (*order, home))
        return sum(steps[a].get(b, unreachable) for a, b in legs)

    return route_to(parent, min(permutations(goals), key=walk)[0])


def next_route(
    m: MazeMap,
    start: Cell,
    heading: int,
    need_visits: bool,
    extra: frozenset[Cell] = frozenset(),
    turn_cost: float = 0.0,
    home_weight: float = 0.0,
    home: Cell = (0, 0),
    endgame: int = 0,
) -> list[Cell] | None:
    """Route to the nearest cell other than ``start`` still worth exploring; None when exploration is over.

    ``extra``: further cells to visit (e.g. targets located by beacons, not yet confirmed on the ground);
    ``turn_cost`` > 0: the cheapest such cell counting each change of direction as that many cells;
    ``home_weight`` ≠ 0: count the cell's distance from ``home`` too, that many times;
    ``endgame`` k > 0: with at most k such cells left, the first of the shortest tour home through all.
    """
    goal = lambda cell: worth_visiting(m, cell, need_visits, extra)  # noqa: E731
    if endgame > 0:
        route = endgame_route(m, start, goal, home, endgame)
        if route is not None:
            return route
    if home_weight != 0:
        return home_weighted_route(m, start, heading, goal, turn_cost, home_weight, home)
    if turn_cost > 0:
        return cheapest_route(m, start, heading, goal, turn_cost)
    parent, found = bfs(m, start, heading, goal)
    return None if found is None else route_to(parent, found)
