"""The Lab XML file (spec §7.1–7.2): beacons, targets, free walls and Row-pattern mazes.

``parse_lab`` decodes Row patterns into exactly the wall rectangles the real simulator builds
(merged horizontal runs, ``|`` in any row, ``/`` and ``\\`` diagonals, painted lines);
``lab_to_xml`` writes a lab back, either compact (Rows, as the official files are) or expanded
(explicit ``<Wall>`` polygons, as the simulator sends to viewers and writes to logs).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

from ..constants import (
    BEACON_DEFAULT_HEIGHT,
    CELL_SIZE,
    DEFAULT_LAB_HEIGHT,
    DEFAULT_LAB_NAME,
    DEFAULT_LAB_WIDTH,
    MAX_BEACONS,
    MAX_CORNERS_PER_WALL,
    MAX_LAB_SIZE,
    MAX_TARGETS,
    MAX_UDP_PAYLOAD,
    MAX_WALL_CORNERS,
    MAX_WALLS,
    ROW_LAST_COLUMN,
    ROW_PATTERN_SLACK,
    TARGET_DEFAULT_RADIUS,
    WALL_DEFAULT_HEIGHT,
    WALL_HALF_WIDTH,
)
from .errors import FormatError
from .xmlio import Schema, XmlSource, fmt_exact, fmt_g, get_float, get_int, read_root, xml_attr

Point = tuple[float, float]


@dataclass(frozen=True)
class Beacon:
    """A beacon: seen by the beacon sensors over walls lower than ``height``."""

    x: float
    y: float
    height: float = BEACON_DEFAULT_HEIGHT


@dataclass(frozen=True)
class Target:
    """A target disc: read by the ground sensor and used by the scorers."""

    x: float
    y: float
    radius: float = TARGET_DEFAULT_RADIUS


@dataclass(frozen=True)
class Wall:
    """A wall polygon, corners counter-clockwise. ``height <= 0`` is a painted line."""

    corners: tuple[Point, ...]
    height: float = WALL_DEFAULT_HEIGHT

    @property
    def is_line(self) -> bool:
        """Lines are ignored by collisions, IR and paths; only the line sensor sees them."""
        return self.height <= 0.0


@dataclass(frozen=True)
class Row:
    """One ``<Row Pos Pattern [Height]>`` of the compact maze encoding."""

    pos: int
    pattern: str
    height: float = WALL_DEFAULT_HEIGHT


@dataclass(frozen=True)
class Lab:
    """An arena: size, beacons, targets and walls (Rows and free walls in document order)."""

    name: str = DEFAULT_LAB_NAME
    width: float = DEFAULT_LAB_WIDTH
    height: float = DEFAULT_LAB_HEIGHT
    beacons: tuple[Beacon, ...] = ()
    targets: tuple[Target, ...] = ()
    layout: tuple[Row | Wall, ...] = field(default=())

    @property
    def rows(self) -> tuple[Row, ...]:
        return tuple(item for item in self.layout if isinstance(item, Row))

    @cached_property
    def walls(self) -> tuple[Wall, ...]:
        """Every wall polygon except the border, in the order the simulator builds them."""
        walls: list[Wall] = []
        for item in self.layout:
            walls.extend(decode_row(item) if isinstance(item, Row) else (item,))
        return tuple(walls)

    @property
    def columns(self) -> int:
        return int(self.width // CELL_SIZE)

    @property
    def cell_rows(self) -> int:
        return int(self.height // CELL_SIZE)

    @property
    def border(self) -> tuple[Point, ...]:
        """The zero-thickness outer border polygon (wall #0 in the simulator)."""
        w, h = self.width, self.height
        return ((0.0, 0.0), (0.0, h), (w, h), (w, 0.0))


# ----------------------------------------------------------------------------------------------
# Row decoding (spec §7.2)
# ----------------------------------------------------------------------------------------------


def _rect(x0: float, y0: float, x1: float, y1: float, height: float) -> Wall:
    return Wall(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), height)


def _diagonal(start: Point, end: Point, height: float) -> Wall:
    """A 45° strip of the wall width between two points, corners counter-clockwise."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    norm = math.hypot(dx, dy)
    ox, oy = -dy / norm * WALL_HALF_WIDTH, dx / norm * WALL_HALF_WIDTH
    corners = (
        (start[0] - ox, start[1] - oy),
        (end[0] - ox, end[1] - oy),
        (end[0] + ox, end[1] + oy),
        (start[0] + ox, start[1] + oy),
    )
    return Wall(corners, height)


def _horizontal_runs(pattern: str) -> list[tuple[int, int]]:
    """(first cell, last cell) of each merged run of ``-`` at the cell columns (c % 3 == 0)."""
    runs: list[tuple[int, int]] = []
    start: int | None = None
    for c in range(0, len(pattern), 3):
        ch = pattern[c]
        if start is None:
            if ch == "-":
                start = c
                if c == ROW_LAST_COLUMN:
                    runs.append((start // 3, c // 3))
                    start = None
        elif ch == " ":
            runs.append((start // 3, (c - 3) // 3))
            start = None
        elif c == ROW_LAST_COLUMN and ch == "-":
            runs.append((start // 3, c // 3))
            start = None
    return runs  # a run still open at the end of a shorter string is dropped, as in the original


def decode_row(row: Row) -> list[Wall]:
    """The wall polygons one Row pattern makes, in the simulator's order."""
    r, h = row.pos, row.height
    walls: list[Wall] = []
    for c, ch in enumerate(row.pattern):
        if ch == "|":
            x = CELL_SIZE * (c + 1) / 3
            walls.append(_rect(x - WALL_HALF_WIDTH, r, x + WALL_HALF_WIDTH, r + CELL_SIZE, h))
        elif ch == "/":
            x = CELL_SIZE * c / 3
            walls.append(_diagonal((x, r), (x + CELL_SIZE, r + CELL_SIZE), h))
        elif ch == "\\":
            x = CELL_SIZE * c / 3
            walls.append(_diagonal((x, r + CELL_SIZE), (x + CELL_SIZE, r), h))
    odd = r % 2 == 1
    y = r + 1.0  # odd rows: the border between cell rows; even rows: a painted mid-cell line
    for first, last in _horizontal_runs(row.pattern):
        x0, x1 = CELL_SIZE * first, CELL_SIZE * (last + 1)
        height = h if odd else 0.0
        walls.append(_rect(x0, y - WALL_HALF_WIDTH, x1, y + WALL_HALF_WIDTH, height))
    return walls


# ----------------------------------------------------------------------------------------------
# Free walls
# ----------------------------------------------------------------------------------------------


def order_counter_clockwise(corners: list[Point], label: str) -> tuple[Point, ...]:
    """Corners counter-clockwise; a polygon whose turning angles do not sum to ±2π is refused."""
    n = len(corners)
    turning = 0.0
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = corners[i - 1], corners[i], corners[(i + 1) % n]
        a1 = math.atan2(by - ay, bx - ax)
        a2 = math.atan2(cy - by, cx - bx)
        turning += math.remainder(a2 - a1, 2 * math.pi)
    if abs(abs(turning) - 2 * math.pi) > 1e-6:
        raise FormatError(label, "corners do not form a simple polygon (Verify lab file)", "Wall", "Corner")
    return tuple(corners if turning > 0 else corners[::-1])


# ----------------------------------------------------------------------------------------------
# Parsing and writing
# ----------------------------------------------------------------------------------------------


# The elements the official parser reads, and the limits of docs/limits.md (counted while parsing).
LAB_SCHEMA = Schema(
    "Lab",
    children={"Lab": frozenset({"Beacon", "Target", "Row", "Wall"}), "Wall": frozenset({"Corner"})},
    limits={"Beacon": MAX_BEACONS, "Target": MAX_TARGETS, "Wall": MAX_WALLS, "Corner": MAX_WALL_CORNERS},
)


def parse_lab(source: XmlSource, name: str | None = None) -> Lab:
    """Read a Lab XML file (path or XML text). Raises :class:`FormatError` naming the fault.

    Besides the format itself, values that make no physical sense are refused here, at the
    boundary: a missing or non-positive ``Width``/``Height``, a side beyond ``MAX_LAB_SIZE``,
    beacons or targets outside the arena, a Row pattern longer than the arena, and more walls or
    corners than the limits of docs/limits.md (so the World build stays bounded). An element the
    official parser does not know (``<Traget>``) is skipped with a :class:`FormatWarning`.
    """
    root, label = read_root(source, LAB_SCHEMA, name)
    width = _arena_side(root, "Width", DEFAULT_LAB_WIDTH, label)
    height = _arena_side(root, "Height", DEFAULT_LAB_HEIGHT, label)
    beacons: list[Beacon] = []
    targets: list[Target] = []
    layout: list[Row | Wall] = []
    walls = corners = 0
    for el in root:
        if el.tag == "Beacon":
            x, y = _point_in_arena(el, width, height, label)
            beacons.append(Beacon(x, y, get_float(el, "Height", BEACON_DEFAULT_HEIGHT, label)))
        elif el.tag == "Target":
            radius = get_float(el, "Radius", TARGET_DEFAULT_RADIUS, label)
            if radius < 0:
                raise FormatError(label, "radius must not be negative", "Target", "Radius")
            targets.append(Target(*_point_in_arena(el, width, height, label), radius))
        elif el.tag in ("Row", "Wall"):
            item = _parse_row(el, width, height, label) if el.tag == "Row" else _parse_wall(el, label)
            n_walls, n_corners = _size(item)
            walls, corners = walls + n_walls, corners + n_corners
            _check_total(walls, MAX_WALLS, "wall polygons (Rows decoded)", el.tag, label)
            _check_total(corners, MAX_WALL_CORNERS, "wall corners (a Row wall has 4)", el.tag, label)
            layout.append(item)
    return Lab(root.get("Name", DEFAULT_LAB_NAME), width, height, tuple(beacons), tuple(targets), tuple(layout))


def _size(item: Row | Wall) -> tuple[int, int]:
    """(walls, corners) an item adds, counted without decoding a Row."""
    if isinstance(item, Wall):
        return 1, len(item.corners)
    n = sum(item.pattern.count(ch) for ch in "|/\\") + len(_horizontal_runs(item.pattern))
    return n, 4 * n


def _check_total(count: int, limit: int, what: str, element: str, label: str) -> None:
    if count > limit:
        raise FormatError(label, f"the lab has more than {limit} {what}, the limit of one lab", element)


def row_pattern_limit(width: float) -> int:
    """The longest Row pattern of an arena ``width`` wide: 3 characters per column but the last
    separator (§7.2), plus ``ROW_PATTERN_SLACK`` (docs/limits.md)."""
    return max(3 * int(width // CELL_SIZE) - 1, 0) + ROW_PATTERN_SLACK


def _arena_side(root: ET.Element, attr: str, official_default: float, label: str) -> float:
    """``Width`` or ``Height``: required, positive and at most ``MAX_LAB_SIZE``.

    The official simulator silently assumes its default 16×16 lab (§1) when the attribute is
    missing; a lab file without its size is almost always a mistake, so it is refused here.
    """
    if root.get(attr) is None:
        raise FormatError(
            label,
            f"required attribute is missing (the official simulator would assume {official_default:g}, "
            f'the size of its default 16×16 lab; the official labs say Width="28" Height="14")',
            "Lab",
            attr,
        )
    value = get_float(root, attr, None, label)
    if value <= 0:
        raise FormatError(label, f"the arena's size must be positive, got {root.get(attr)!r}", "Lab", attr)
    if value > MAX_LAB_SIZE:
        limit = f"the limit of {MAX_LAB_SIZE:g} units (the official labs are 28×14)"
        raise FormatError(label, f"{root.get(attr)!r} is beyond {limit}", "Lab", attr)
    return value


def _point_in_arena(el: ET.Element, width: float, height: float, label: str) -> Point:
    """The required ``X``, ``Y`` of a beacon or target, which must lie in [0, Width] × [0, Height]."""
    point = get_float(el, "X", None, label), get_float(el, "Y", None, label)
    for attr, value, side in (("X", point[0], width), ("Y", point[1], height)):
        if not 0.0 <= value <= side:
            raise FormatError(label, f"{el.get(attr)!r} lies outside the arena (0..{side:g})", el.tag, attr)
    return point


def _parse_row(el: ET.Element, lab_width: float, lab_height: float, label: str) -> Row:
    pos = get_int(el, "Pos", None, label)
    if not 0 <= pos <= lab_height - CELL_SIZE:
        raise FormatError(label, f"Pos {pos} is outside the arena (0..{lab_height - CELL_SIZE:g})", "Row", "Pos")
    pattern = el.get("Pattern")
    if pattern is None:
        raise FormatError(label, "required attribute is missing", "Row", "Pattern")
    limit = row_pattern_limit(lab_width)
    if len(pattern) > limit:
        columns = int(lab_width // CELL_SIZE)
        raise FormatError(
            label,
            f"Pos {pos}: {len(pattern)} characters are longer than the arena: {lab_width:g} units are {columns} "
            f"columns, written in {max(3 * columns - 1, 0)} characters (at most {limit} accepted, §7.2)",
            "Row",
            "Pattern",
        )
    return Row(pos, pattern, get_float(el, "Height", WALL_DEFAULT_HEIGHT, label))


def _parse_wall(el: ET.Element, label: str) -> Wall:
    elements = list(el.iter("Corner"))
    if len(elements) > MAX_CORNERS_PER_WALL:
        raise FormatError(label, f"{len(elements)} corners are more than the limit of {MAX_CORNERS_PER_WALL}", "Wall",
                          "Corner")  # fmt: skip
    corners = [(get_float(c, "X", None, label), get_float(c, "Y", None, label)) for c in elements]
    if len(corners) < 3:
        raise FormatError(label, f"a wall needs at least 3 corners, got {len(corners)}", "Wall", "Corner")
    return Wall(order_counter_clockwise(corners, label), get_float(el, "Height", WALL_DEFAULT_HEIGHT, label))


def _wall_xml(wall: Wall, number: Callable[[float], str]) -> list[str]:
    lines = [f'\t<Wall Height="{fmt_exact(wall.height)}">']
    lines += [f'\t\t<Corner X="{number(x)}" Y="{number(y)}"/>' for x, y in wall.corners]
    lines.append("\t</Wall>")
    return lines


def lab_to_xml(lab: Lab, expand: bool = False) -> str:
    """Lab XML text; every text escaped and every number written so that it reads back exactly.

    ``expand=False`` keeps Row patterns (the official files' style, readable and diffable);
    ``expand=True`` writes every wall as a polygon in the simulator's own ``toXml`` layout
    (beacons, then targets, then walls; no border), as sent to viewers and logged. The corners
    the Row decoder computes are written with ``%g``, as the simulator writes them (its logs are
    matched byte for byte); every value the file gave is written exactly (:func:`fmt_exact`).
    """
    n = fmt_exact
    lines = [f'<Lab Name="{xml_attr(lab.name)}" Height="{n(lab.height)}" Width="{n(lab.width)}">']
    lines += [f'\t<Beacon X="{n(b.x)}" Y="{n(b.y)}" Height="{n(b.height)}"/>' for b in lab.beacons]
    lines += [f'\t<Target X="{n(t.x)}" Y="{n(t.y)}" Radius="{n(t.radius)}"/>' for t in lab.targets]
    for item in lab.layout:
        if isinstance(item, Wall):
            lines += _wall_xml(item, fmt_exact)
        elif expand:
            for wall in decode_row(item):
                lines += _wall_xml(wall, fmt_g)
        else:
            lines.append(f'\t<Row Pos="{item.pos}" Height="{n(item.height)}" Pattern="{xml_attr(item.pattern)}"/>')
    lines.append("</Lab>")
    return "\n".join(lines) + "\n"


def check_lab_fits_datagram(lab: Lab, label: str) -> None:
    """Refuse a lab whose expanded XML cannot reach a viewer: the simulator answers ``<LabReq/>``
    with it in one UDP datagram (§9.5), and one carries at most ``MAX_UDP_PAYLOAD`` bytes.

    Not part of :func:`parse_lab`: the env and the scorers take any lab within the format's
    limits; only a server with viewers needs this (the shipped labs are at most 8.4 KB expanded).
    """
    size = len(lab_to_xml(lab, expand=True).encode()) + 1  # + the trailing NUL (§9.1)
    if size > MAX_UDP_PAYLOAD:
        raise FormatError(
            label,
            f"its walls written out are {size} bytes, more than one UDP datagram carries to a viewer "
            f"({MAX_UDP_PAYLOAD} bytes, §9.5): use fewer walls",
            "Lab",
        )
