"""The agent-side file formats of spec §8.2–8.3: the 27×55 ``.map`` canvas and the ``.path`` list.

The map is centred on the start cell. In character coordinates (lx, ly), ly = 0 being the
*bottom* line (files are written top line first), cell (dx, dy) relative to the start sits at
(27 + 2dx, 13 + 2dy); the separator between two neighbouring cells sits half-way between them
(``|``/``-`` for a wall, ``X`` for an open gap), and (even, even) positions are corners that
stay spaces. The reference maps (:mod:`.reference`) are drawn on this same canvas.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..constants import MAP_COLUMNS, MAP_LINES

Offset = tuple[int, int]

WALL_VERTICAL = "|"  # between horizontal neighbours
WALL_HORIZONTAL = "-"  # between vertical neighbours
OPEN = "X"
START = "I"
EMPTY = " "


class MapCanvas:
    """A blank map centred on the start cell; mark cells and separators, then ``to_text()``."""

    def __init__(self, columns: int = MAP_COLUMNS, lines: int = MAP_LINES) -> None:
        self.columns, self.lines = columns, lines
        self.centre = (columns // 2, lines // 2)  # (27, 13): the start cell
        self._chars = [[EMPTY] * columns for _ in range(lines)]  # indexed [ly][lx], ly = 0 at the bottom

    # --- positions ----------------------------------------------------------------------------

    def contains(self, lx: int, ly: int) -> bool:
        return 0 <= lx < self.columns and 0 <= ly < self.lines

    def cell_position(self, dx: int, dy: int) -> tuple[int, int]:
        """(lx, ly) of the cell at relative cell offset (dx, dy)."""
        return self.centre[0] + 2 * dx, self.centre[1] + 2 * dy

    def separator_position(self, a: Offset, b: Offset) -> tuple[int, int]:
        """(lx, ly) of the separator between two 4-neighbouring cells."""
        if abs(a[0] - b[0]) + abs(a[1] - b[1]) != 1:
            raise ValueError(f"cells {a} and {b} are not 4-neighbours")
        (ax, ay), (bx, by) = self.cell_position(*a), self.cell_position(*b)
        return (ax + bx) // 2, (ay + by) // 2

    @staticmethod
    def is_corner(lx: int, ly: int) -> bool:
        """(even, even) positions lie between four cells and are always spaces."""
        return lx % 2 == 0 and ly % 2 == 0

    # --- reading and writing characters --------------------------------------------------------

    def get(self, lx: int, ly: int) -> str:
        return self._chars[ly][lx] if self.contains(lx, ly) else EMPTY

    def put(self, lx: int, ly: int, char: str) -> None:
        if len(char) != 1:
            raise ValueError(f"a map position holds one character, got {char!r}")
        if not self.contains(lx, ly):
            raise IndexError(f"map position ({lx}, {ly}) is outside the {self.columns}x{self.lines} map")
        self._chars[ly][lx] = char

    def mark_cell(self, dx: int, dy: int, char: str = OPEN) -> None:
        """Write ``char`` (``X``, ``I``, a target digit) at the cell (dx, dy) from the start."""
        self.put(*self.cell_position(dx, dy), char)

    def mark_wall(self, a: Offset, b: Offset) -> None:
        """A wall between neighbours a and b: ``|`` side by side, ``-`` one above the other."""
        char = WALL_VERTICAL if a[1] == b[1] else WALL_HORIZONTAL
        self.put(*self.separator_position(a, b), char)

    def mark_open(self, a: Offset, b: Offset) -> None:
        """An open gap (``X``) between neighbours a and b."""
        self.put(*self.separator_position(a, b), OPEN)

    def cell(self, dx: int, dy: int) -> str:
        return self.get(*self.cell_position(dx, dy))

    # --- files ----------------------------------------------------------------------------------

    def to_text(self) -> str:
        """The file text: top line first, every line ``columns`` characters and newline-terminated."""
        return "".join("".join(self._chars[ly]) + "\n" for ly in reversed(range(self.lines)))

    @classmethod
    def from_text(cls, text: str, columns: int = MAP_COLUMNS, lines: int = MAP_LINES) -> MapCanvas:
        """Read a map back (extra lines, e.g. planning.out's tour, and characters are ignored)."""
        canvas = cls(columns, lines)
        for row, line in enumerate(map_lines(text)[:lines]):
            for lx, char in enumerate(line[:columns]):
                canvas._chars[lines - 1 - row][lx] = char
        return canvas


def map_lines(text: str) -> list[str]:
    """The records of a text file as awk reads them: split at newlines, no empty last record."""
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def format_path(cells: Iterable[Offset], scale: int = 2) -> str:
    """``.path`` text from relative offsets: ``x y`` in units, y up, one per line.

    Offsets are cells (``scale`` 2 units each) or, with ``scale=1``, units: the line years' paths
    are nodes 2 units apart, relative to the start node (§8.5.8).
    """
    return "".join(f"{scale * dx} {scale * dy}\n" for dx, dy in cells)
