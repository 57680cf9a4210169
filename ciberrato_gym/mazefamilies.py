"""Maze families: how each kind of generated maze carves its open passages (``mazegen.generate_lab(family=…)``).

A competition maze is a maze of unknown kind, so tuning on one generator's style overfits that
style. Every family below connects all 98 cells (a spanning structure from the start cell, then
only walls removed), so every target is reachable as in ``classic``:

* ``classic``: today's generator, a depth-first-search tree (``mazegen._spanning_tree``);
* ``braided``: the same tree with a share ``BRAID_SHARE`` of its dead ends opened into a
  neighbour (loops instead of dead ends);
* ``corridors``: a depth-first tree that runs straight on where it can with probability
  ``CORRIDOR_STRAIGHT`` (long straight runs);
* ``rooms``: recursive division of the open arena, one door per dividing wall, down to rooms
  of at most ``ROOM_CELLS`` cells (open rooms joined by doors);
* ``sparse``: the open arena with random walls added, each kept only if every cell stays
  reachable, up to ``SPARSE_WALL_DENSITY`` of the inner walls;
* ``official``: learned from the shipped C4 labs (``OFFICIAL_LABS``), measured on their files:
  maze ``seed`` follows lab ``seed mod 6``: a growing tree whose two shape parameters are fitted
  to that lab's statistics (``mazestats``), braided to its dead-end count and opened to its wall
  count, so the family's wall density, dead-end share and run lengths follow the labs'.

Every carver draws from the ``numpy`` generator it is given and nothing else.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from .mazegen import MAZE_COLUMNS, MAZE_ROWS, MAZE_START_CELL, Cell, Passage, _inner_passages, _neighbours
from .mazegen import _spanning_tree as classic_tree
from .mazestats import MazeStats, degrees, lab_stats, mean_stats, passage_stats, stats_distance

BRAID_SHARE = 0.6  # braided: share of the tree's dead ends opened
CORRIDOR_STRAIGHT = 0.9  # corridors: chance to run straight on where the next cell ahead is fresh
ROOM_CELLS = 9  # rooms: a region of at most this many cells is not divided further
SPARSE_WALL_DENSITY = 0.2  # sparse: closed share of the inner walls
OFFICIAL_LABS = ("rmi-2425-C4", "rmi-2122-C4", "seed-1", "seed-2", "seed-3", "seed-4")  # mazesets.NAMED_C4
# The grid the official family's tree shape is fitted on (share of "newest cell" steps, straight-on chance).
NEWEST_GRID = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
STRAIGHT_GRID = (0.0, 0.3, 0.6, 0.9)
CALIBRATION_SEEDS = range(3)  # mazes per shipped lab and grid point

Carver = Callable[[np.random.Generator, int], set[Passage]]  # (the maze's generator, its seed)


def _key(a: Cell, b: Cell) -> Passage:
    return (min(a, b), max(a, b))


def growing_tree(rng: np.random.Generator, newest: float, straight: float) -> set[Passage]:
    """A spanning tree from the start: each step grows the newest active cell (chance ``newest``,
    depth-first-like: long paths, few dead ends) or a random one (Prim-like: many short dead ends),
    running straight on with chance ``straight`` where the cell ahead is fresh."""
    opened: set[Passage] = set()
    seen = {MAZE_START_CELL}
    active = [MAZE_START_CELL]
    heading: dict[Cell, Cell] = {}
    while active:
        k = len(active) - 1 if rng.random() < newest else int(rng.integers(len(active)))
        cell = active[k]
        fresh = [n for n in _neighbours(cell) if n not in seen]
        if not fresh:
            active.pop(k)
            continue
        step = heading.get(cell)
        ahead = (cell[0] + step[0], cell[1] + step[1]) if step else None
        nxt = ahead if ahead in fresh and rng.random() < straight else fresh[int(rng.integers(len(fresh)))]
        opened.add(_key(cell, nxt))
        heading[nxt] = (nxt[0] - cell[0], nxt[1] - cell[1])
        seen.add(nxt)
        active.append(nxt)
    return opened


def braid(rng: np.random.Generator, opened: set[Passage], keep: int) -> set[Passage]:
    """Open a wall of random dead ends (into another dead end where there is one: one wall then
    removes two) until at most ``keep`` dead ends are left."""
    deg = degrees(opened, MAZE_COLUMNS, MAZE_ROWS)
    for k in rng.permutation(len(deg)).tolist():
        ends = [c for c, d in deg.items() if d == 1]
        if len(ends) <= keep:
            break
        cell = list(deg)[k]
        if deg[cell] != 1:
            continue
        closed = [n for n in _neighbours(cell) if _key(cell, n) not in opened]
        pair = [n for n in closed if deg[n] == 1] or closed
        other = pair[int(rng.integers(len(pair)))]
        opened.add(_key(cell, other))
        deg[cell] += 1
        deg[other] += 1
    return opened


def open_to(rng: np.random.Generator, opened: set[Passage], walls: int) -> set[Passage]:
    """Open random walls until ``walls`` are left, first those between cells that are no dead ends
    (so the dead-end count stays), then any."""
    deg = degrees(opened, MAZE_COLUMNS, MAZE_ROWS)
    closed = [p for p in _inner_passages() if p not in opened]
    order = [closed[k] for k in rng.permutation(len(closed)).tolist()]
    order.sort(key=lambda p: deg[p[0]] == 1 or deg[p[1]] == 1)  # stable: keeps the random order within
    for p in order[: max(0, len(closed) - walls)]:
        opened.add(p)
    return opened


def _braided(rng: np.random.Generator, seed: int) -> set[Passage]:
    opened = classic_tree(rng)
    ends = sum(d == 1 for d in degrees(opened, MAZE_COLUMNS, MAZE_ROWS).values())
    return braid(rng, opened, round((1 - BRAID_SHARE) * ends))


def _corridors(rng: np.random.Generator, seed: int) -> set[Passage]:
    return growing_tree(rng, 1.0, CORRIDOR_STRAIGHT)


def _rooms(rng: np.random.Generator, seed: int) -> set[Passage]:
    """Recursive division: split the longer side of a region by a wall with one door."""
    opened = set(_inner_passages())
    regions = [(0, 0, MAZE_COLUMNS, MAZE_ROWS)]  # x, y, width, height in cells
    while regions:
        x, y, w, h = regions.pop()
        if w * h <= ROOM_CELLS or (w == 1 and h == 1):
            continue
        across = w > h or (w == h and rng.random() < 0.5)  # a wall between two columns
        span = w if across else h
        cut = int(rng.integers(1, span))
        door = int(rng.integers(h if across else w))
        for k in range(h if across else w):
            if k == door:
                continue
            if across:
                opened.discard(((x + cut - 1, y + k), (x + cut, y + k)))
            else:
                opened.discard(((x + k, y + cut - 1), (x + k, y + cut)))
        regions += [(x, y, cut, h), (x + cut, y, w - cut, h)] if across else [(x, y, w, cut), (x, y + cut, w, h - cut)]
    return opened


def connected(opened: set[Passage]) -> bool:
    """Every cell reachable from the start through ``opened``."""
    seen = {MAZE_START_CELL}
    queue = deque(seen)
    while queue:
        cell = queue.popleft()
        for n in _neighbours(cell):
            if n not in seen and _key(cell, n) in opened:
                seen.add(n)
                queue.append(n)
    return len(seen) == MAZE_COLUMNS * MAZE_ROWS


def _sparse(rng: np.random.Generator, seed: int) -> set[Passage]:
    passages = _inner_passages()
    opened = set(passages)
    walls = round(SPARSE_WALL_DENSITY * len(passages))
    for k in rng.permutation(len(passages)).tolist():
        if len(passages) - len(opened) >= walls:
            break
        opened.discard(passages[k])
        if not connected(opened):  # this wall would cut cells off
            opened.add(passages[k])
    return opened


# --- official: learned from the shipped C4 labs ---------------------------------------------------------


def _shipped_stats() -> list[MazeStats]:
    from .formats import parse_lab
    from .mazegen import named_mazes

    names = named_mazes()
    return [lab_stats(parse_lab(names[name])) for name in OFFICIAL_LABS]


@lru_cache(maxsize=1)
def official_target() -> MazeStats:
    """The mean statistics of the shipped C4 labs (what the official family is fitted to)."""
    return mean_stats(_shipped_stats())


def _official_carve(rng: np.random.Generator, newest: float, straight: float, profile: tuple[int, int]) -> set[Passage]:
    walls, ends = profile
    return open_to(rng, braid(rng, growing_tree(rng, newest, straight), ends), walls)


def _fit(stats: MazeStats) -> tuple[float, float, int, int]:
    """The official family's recipe for one shipped lab: its wall and dead-end counts, and the
    (newest, straight) tree shape on a fixed grid whose mazes (fixed seeds) come closest to its
    statistics (``mazestats.stats_distance``)."""
    profile = (
        round(stats.wall_density * len(_inner_passages())),
        round(stats.dead_end_share * MAZE_COLUMNS * MAZE_ROWS),
    )

    def distance(shape: tuple[float, float]) -> float:
        made = [_official_carve(np.random.default_rng([seed, 99]), *shape, profile) for seed in CALIBRATION_SEEDS]
        return stats_distance(mean_stats([passage_stats(o, MAZE_COLUMNS, MAZE_ROWS) for o in made]), stats)

    newest, straight = min(((n, s) for n in NEWEST_GRID for s in STRAIGHT_GRID), key=distance)
    return newest, straight, *profile


@lru_cache(maxsize=1)
def official_recipes() -> tuple[tuple[float, float, int, int], ...]:
    """(newest, straight, walls, dead ends) fitted to every shipped C4 lab, learned from the files."""
    return tuple(_fit(s) for s in _shipped_stats())


def _official(rng: np.random.Generator, seed: int) -> set[Passage]:
    recipes = official_recipes()  # seed s follows shipped lab s mod 6: any 6 seeds in a row have the labs' mix
    newest, straight, walls, ends = recipes[seed % len(recipes)]
    return _official_carve(rng, newest, straight, (walls, ends))


FAMILIES: dict[str, Carver] = {
    "classic": lambda rng, seed: classic_tree(rng),
    "braided": _braided,
    "corridors": _corridors,
    "rooms": _rooms,
    "sparse": _sparse,
    "official": _official,
}


def carve(family: str, rng: np.random.Generator, seed: int) -> set[Passage]:
    """The open passages of maze ``seed`` of ``family``, drawn from ``rng`` (before ``generate_lab``'s ``loops``)."""
    if family not in FAMILIES:
        raise ValueError(f"unknown maze family {family!r}; expected one of {', '.join(FAMILIES)}")
    return FAMILIES[family](rng, seed)
