"""A test agent that is perfect without driving: it finishes at once in its start cell and hands in
the reference itself. It reads the ``planning.out`` that the server writes next to its output at the
Start (spec §8.3), writes its map as ``BASE.map`` and, as ``BASE.path``, the best tour found by a
breadth-first search over the map (a step between neighbouring cells needs an ``X`` between them).
A grader must therefore score it finished at the start, full map, path 1, no collision.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

from contract import arguments, connect, wait_for_start

Node = tuple[int, int]


def parse(text: str) -> tuple[list[str], list[int]]:
    lines = text.split("\n")
    rows = [line.ljust(55) for line in lines[:27]]
    return rows, [int(t) for t in lines[27].split()]


def at(rows: list[str], x: int, y: int) -> str:
    """The map character at (x, y) units from the start (y up; the start is the centre)."""
    line, column = len(rows) // 2 - y, len(rows[0]) // 2 + x
    return rows[line][column] if 0 <= line < len(rows) and 0 <= column < len(rows[0]) else " "


def targets(rows: list[str]) -> dict[int, Node]:
    found = {}
    for line, text in enumerate(rows):
        for column, char in enumerate(text):
            if char.isdigit():
                found[int(char)] = (column - len(text) // 2, len(rows) // 2 - line)
    return found


def route(rows: list[str], a: Node, b: Node) -> list[Node]:
    """The shortest way from a to b, both excluded a, included b."""
    came: dict[Node, Node | None] = {a: None}
    queue = deque([a])
    while queue:
        node = queue.popleft()
        if node == b:
            break
        for dx, dy in ((2, 0), (-2, 0), (0, 2), (0, -2)):
            nxt = (node[0] + dx, node[1] + dy)
            if nxt not in came and at(rows, node[0] + dx // 2, node[1] + dy // 2) == "X":
                came[nxt] = node
                queue.append(nxt)
    steps = []
    node: Node | None = b
    while node is not None and node != a:
        steps.append(node)
        node = came[node]
    return steps[::-1]


def hand_in(base: Path) -> None:
    """Write ``base.map`` (the reference map) and ``base.path`` (the best tour, cell by cell)
    from the ``planning.out`` the server wrote beside them."""
    rows, tour = parse((base.parent / "planning.out").read_text())
    where = targets(rows)
    path = [(0, 0)]
    for a, b in zip(tour, tour[1:]):
        path += route(rows, where[a], where[b])
    Path(f"{base}.map").write_text("\n".join(rows[:27]) + "\n")
    Path(f"{base}.path").write_text("".join(f"{x} {y}\n" for x, y in path))


def main() -> None:
    args = arguments()
    link = connect(args)
    wait_for_start(link)
    hand_in(Path(args.base))
    link.finish()
    print(f"finished at cycle {link.readSensors().time}", flush=True)
    link.close()


if __name__ == "__main__":
    main()
