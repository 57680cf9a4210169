"""The Grid XML file (spec §7.3): start slots, one per robot Id (1-based)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..constants import MAX_GRID_SLOTS
from .errors import FormatError
from .xmlio import Schema, XmlSource, fmt_exact, get_float, read_root

if TYPE_CHECKING:
    from .lab import Lab


@dataclass(frozen=True)
class Position:
    """A start slot: centre (x, y) and heading ``dir_deg`` in degrees."""

    x: float
    y: float
    dir_deg: float = 0.0


@dataclass(frozen=True)
class Grid:
    """Start slots; slot k (1-based) is robot Id k. Their number caps the number of robots."""

    positions: tuple[Position, ...]
    source: str = field(default="<grid>", compare=False)  # the file it was read from, for error messages


GRID_SCHEMA = Schema("Grid", children={"Grid": frozenset({"Position"})}, limits={"Position": MAX_GRID_SLOTS})


def parse_grid(source: XmlSource, name: str | None = None) -> Grid:
    """Read a Grid file. Character data (the official files' stray ``\\n"``) is ignored.

    At most ``MAX_GRID_SLOTS`` slots (docs/limits.md); an unknown element is skipped with a
    :class:`FormatWarning`, as the official parser skips it.
    """
    root, label = read_root(source, GRID_SCHEMA, name)
    positions = tuple(
        Position(get_float(el, "X", None, label), get_float(el, "Y", None, label), get_float(el, "Dir", 0.0, label))
        for el in root
        if el.tag == "Position"
    )
    if not positions:
        raise FormatError(label, "the grid has no start slot", "Grid", "Position")
    return Grid(positions, label)


def check_grid_in_lab(grid: Grid, lab: Lab) -> None:
    """Refuse start slots whose centre is not strictly inside the lab's arena (0, Width) × (0, Height).

    A grid and its lab are separate files (§7.3), so this is checked where both are known (the
    env, the server): a start at (100, 100) in a 28×14 lab would drive a robot in the void.
    """
    for k, p in enumerate(grid.positions, 1):
        for attr, value, side in (("X", p.x, lab.width), ("Y", p.y, lab.height)):
            if not 0.0 < value < side:
                raise FormatError(
                    grid.source,
                    f"slot {k} at ({p.x:g}, {p.y:g}) lies outside the arena of lab {lab.name!r} "
                    f"({lab.width:g}×{lab.height:g}): {attr} must lie strictly between 0 and {side:g}",
                    "Position",
                    attr,
                )


def grid_to_xml(grid: Grid) -> str:
    """Grid XML in the simulator's own layout (as sent to viewers and logged), numbers exact."""
    n = fmt_exact
    body = "".join(f'\t<Position X="{n(p.x)}" Y="{n(p.y)}" Dir="{n(p.dir_deg)}"/>\n' for p in grid.positions)
    return f"<Grid>\n{body}</Grid>\n"
