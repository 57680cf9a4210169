"""Random 14×7 wall mazes in the official Row format, and the shipped benchmark set of them.

A maze is a spanning tree of the cells (seeded depth-first search from the start cell, so every
cell is reachable), then a fraction ``loops`` of the remaining inner walls is removed to make
loops. Targets and beacons sit at distinct cell centres; target 0 = beacon 0 is the start cell
(3, 11), with the 2024/25 C4 heights (beacon 0 height 5, so always visible over the 4-high
walls; the others 2) and target Radius 1.0. Everything is drawn from
``numpy.random.default_rng(seed)``: the same seed gives the same file bytes.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from .cli import keep_old_spelling
from .constants import CELL_SIZE, WALL_DEFAULT_HEIGHT
from .formats.errors import FormatError
from .formats.grid import Grid, Position, grid_to_xml
from .formats.lab import Beacon, Lab, Row, Target, lab_to_xml
from .linegen import generate_line_lab
from .mazestats import inner_passages
from .resources import labs_dir, official_challenges
from .scoring.cells import DIRECTIONS, cell_centre

MAZE_COLUMNS = 14
MAZE_ROWS = 7
MAZE_START_CELL = (1, 5)  # centre (3, 11), the rmi/pc start (§1)
MAZE_WIDTH = MAZE_COLUMNS * CELL_SIZE
MAZE_HEIGHT = MAZE_ROWS * CELL_SIZE
START_BEACON_HEIGHT = 5.0  # beacon 0 in the 2024/25 C4 lab
BEACON_HEIGHT = 2.0  # the other beacons there
TARGET_RADIUS = 1.0  # every rmi lab
MAX_BEACONS = 10  # planning.out marks targets with one digit

# The shipped benchmark set (ciberrato_gym/mazes/generated, see mazes/README.md).
BENCHMARK_SPLITS: dict[str, range] = {"train": range(1000, 1040), "test": range(2000, 2010)}
BENCHMARK_BEACONS = 4
BENCHMARK_LOOPS = 0.15  # about the fraction of tree walls the official 2024/25 C4 lab opens

Cell = tuple[int, int]
Passage = tuple[Cell, Cell]  # (cell, its east or north neighbour)


def _inner_passages() -> list[Passage]:
    """Every pair of 4-neighbouring cells of the maze, in a fixed order (east pairs, then north pairs)."""
    return inner_passages(MAZE_COLUMNS, MAZE_ROWS)


def _neighbours(cell: Cell) -> list[Cell]:
    around = [(cell[0] + dx, cell[1] + dy) for dx, dy in DIRECTIONS]
    return [(i, j) for i, j in around if 0 <= i < MAZE_COLUMNS and 0 <= j < MAZE_ROWS]


def _spanning_tree(rng: np.random.Generator) -> set[Passage]:
    """Open passages of a random depth-first-search tree over all cells, from the start."""
    opened: set[Passage] = set()
    seen = {MAZE_START_CELL}
    stack = [MAZE_START_CELL]
    while stack:
        cell = stack[-1]
        fresh = [n for n in _neighbours(cell) if n not in seen]
        if not fresh:
            stack.pop()
            continue
        nxt = fresh[int(rng.integers(len(fresh)))]
        opened.add((min(cell, nxt), max(cell, nxt)))
        seen.add(nxt)
        stack.append(nxt)
    return opened


def _open_share(rng: np.random.Generator, opened: set[Passage], loops: float) -> set[Passage]:
    """Open a fraction ``loops`` of the walls still closed (the ``loops`` argument of every family)."""
    closed = [p for p in _inner_passages() if p not in opened]
    count = round(loops * len(closed))
    for k in sorted(rng.choice(len(closed), size=count, replace=False).tolist()):
        opened.add(closed[k])
    return opened


def _rows(opened: set[Passage]) -> list[Row]:
    """Row patterns, top (Pos 12) first as in the official files; '+' decorates odd rows."""
    rows = []
    for pos in reversed(range(2 * MAZE_ROWS - 1)):
        j = pos // 2
        slots = []
        for i in range(MAZE_COLUMNS):
            last = i == MAZE_COLUMNS - 1
            if pos % 2 == 0:  # a cell row: '|' between cell i and i+1
                slots.append("  " + ("" if last else " " if ((i, j), (i + 1, j)) in opened else "|"))
            else:  # between cell rows j and j+1: '--' under a wall
                slots.append(("  " if ((i, j), (i, j + 1)) in opened else "--") + ("" if last else "+"))
        rows.append(Row(pos, "".join(slots), WALL_DEFAULT_HEIGHT))
    return rows


def _target_cells(rng: np.random.Generator, beacons: int) -> list[Cell]:
    others = [(i, j) for i in range(MAZE_COLUMNS) for j in range(MAZE_ROWS) if (i, j) != MAZE_START_CELL]
    picks = rng.choice(len(others), size=beacons - 1, replace=False).tolist()
    return [MAZE_START_CELL] + [others[k] for k in picks]


def _kind(family: str) -> str:
    return "" if family == "classic" else f"{family} "  # classic labs keep today's name, byte for byte


def generate_lab(seed: int, beacons: int = 4, loops: float = 0.0, family: str = "classic") -> tuple[Lab, Grid]:
    """A random maze lab of ``family`` (``ciberrato_gym.mazefamilies``; ``classic``: today's),
    ``beacons`` targets, a fraction ``loops`` of the walls the family leaves opened, and its grid."""
    from .mazefamilies import carve

    if not 1 <= beacons <= MAX_BEACONS:
        raise ValueError(f"beacons must be 1..{MAX_BEACONS} (planning.out marks targets by one digit), got {beacons}")
    if not 0.0 <= loops <= 1.0:
        raise ValueError(f"loops is a fraction of walls to remove, 0..1, got {loops}")
    rng = np.random.default_rng(seed)
    opened = _open_share(rng, carve(family, rng, seed), loops)
    centres = [cell_centre(c) for c in _target_cells(rng, beacons)]
    heights = [START_BEACON_HEIGHT] + [BEACON_HEIGHT] * (beacons - 1)
    lab = Lab(
        name=f"ciberrato-gym {_kind(family)}maze seed {seed} ({beacons} beacons, loops {loops:g})",
        width=MAZE_WIDTH,
        height=MAZE_HEIGHT,
        beacons=tuple(Beacon(x, y, h) for (x, y), h in zip(centres, heights)),
        targets=tuple(Target(x, y, TARGET_RADIUS) for x, y in centres),
        layout=tuple(_rows(opened)),
    )
    start_x, start_y = centres[0]
    return lab, Grid((Position(start_x, start_y, 0.0),))


# --- the shipped set ---------------------------------------------------------------------------------


def generated_dir() -> Path:
    return labs_dir() / "generated"


def benchmark_file(seed: int, kind: str, folder: Path | None = None) -> Path:
    """``gen-<seed>-lab.xml`` / ``gen-<seed>-grid.xml`` in the generated folder."""
    return (folder or generated_dir()) / f"gen-{seed}-{kind}.xml"


def benchmark_set(split: str) -> list[Path]:
    """Lab paths of the shipped ``"train"`` (seeds 1000–1039) or ``"test"`` (2000–2009) mazes."""
    if split not in BENCHMARK_SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {', '.join(BENCHMARK_SPLITS)}")
    return [benchmark_file(seed, "lab") for seed in BENCHMARK_SPLITS[split]]


def write_maze(
    seed: int,
    lab_path: Path,
    grid_path: Path,
    beacons: int,
    loops: float,
    line: dict[str, float] | None = None,
    family: str = "classic",
) -> None:
    """Write a wall maze of ``family``, or with ``line`` (keyword arguments of
    :func:`~ciberrato_gym.linegen.generate_line_lab`) a line-following lab."""
    if line is None:
        lab, grid = generate_lab(seed, beacons, loops, family)
    else:
        lab, grid = generate_line_lab(seed, beacons, **line)  # type: ignore[arg-type]
    lab_path.write_text(lab_to_xml(lab), encoding="utf-8")
    grid_path.write_text(grid_to_xml(grid), encoding="utf-8")


def write_benchmark_set(folder: Path) -> list[Path]:
    """(Re)write every benchmark maze into ``folder``; returns the lab paths."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for seeds in BENCHMARK_SPLITS.values():
        for seed in seeds:
            lab_path = benchmark_file(seed, "lab", folder)
            write_maze(seed, lab_path, benchmark_file(seed, "grid", folder), BENCHMARK_BEACONS, BENCHMARK_LOOPS)
            written.append(lab_path)
    return written


# --- family sets, generated on demand ---------------------------------------------------------------

FAMILY_SET_PREFIX = "gen:"  # gen:FAMILY:A-B, the maze-set name (ciberrato_gym.mazesets)
CACHE_ENV = "CIBERRATO_GYM_CACHE"


def family_loops(family: str) -> float:
    """The ``loops`` of a family set: the benchmark's for classic (``gen:classic:1000-1039`` is the
    shipped train set), none for the others (their kind is their own carving)."""
    return BENCHMARK_LOOPS if family == "classic" else 0.0


def family_dir(family: str) -> Path:
    """Where a family set's files are written: ``$CIBERRATO_GYM_CACHE`` (default
    ``$XDG_CACHE_HOME/ciberrato-gym``, else ``~/.cache/ciberrato-gym``) ``/mazes/<family>``."""
    root = (
        os.environ.get(CACHE_ENV) or Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ciberrato-gym"
    )
    return Path(root) / "mazes" / family


def _write_if_changed(path: Path, text: str) -> None:
    """Atomic (rename) and only when the bytes differ: parallel workers resolving one set never see half a file."""
    if path.is_file() and path.read_text(encoding="utf-8") == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    temp.write_text(text, encoding="utf-8")
    os.replace(temp, path)


def family_set(family: str, seeds: range) -> list[Path]:
    """Lab paths of mazes ``seeds`` of ``family`` (``BENCHMARK_BEACONS`` beacons, ``family_loops``),
    written to :func:`family_dir` as ``gen-<seed>-lab.xml`` / ``-grid.xml`` if not there yet."""
    folder = family_dir(family)
    paths = []
    for seed in seeds:
        lab, grid = generate_lab(seed, BENCHMARK_BEACONS, family_loops(family), family)
        _write_if_changed(benchmark_file(seed, "lab", folder), lab_to_xml(lab))
        _write_if_changed(benchmark_file(seed, "grid", folder), grid_to_xml(grid))
        paths.append(benchmark_file(seed, "lab", folder))
    return paths


def parse_family_set(spec: str) -> tuple[str, range]:
    """``gen:FAMILY:A-B`` (seeds A to B, both included) or ``gen:FAMILY:N`` -> (family, seeds); ValueError otherwise."""
    from .mazefamilies import FAMILIES

    _, family, seeds = (spec.split(":") + ["", ""])[:3]
    if family not in FAMILIES:
        raise ValueError(f"unknown maze family {family!r} in {spec!r}; expected one of {', '.join(FAMILIES)}")
    first, _, last = seeds.partition("-")
    if not first.isdigit() or not (last or first).isdigit() or int(last or first) < int(first):
        raise ValueError(f"{spec!r}: expected {FAMILY_SET_PREFIX}{family}:A-B with seeds 0 <= A <= B, or :N")
    return family, range(int(first), int(last or first) + 1)


# --- the official and seed mazes by name ---------------------------------------------------------------

_NAMED_YEARS = ("rmi-2425", "rmi-2122", "rmi-2223", "rmi-2324")  # the 2021/22 C2/C3 are not named: C4 suffices
_NAMED_2122 = ("C1", "C4")
_SEED_MAZES = 4


def named_mazes() -> dict[str, Path]:
    """Shipped official labs by name.

    ``rmi-2425-C1`` … ``rmi-2425-C4``, ``rmi-2122-C1``, ``rmi-2122-C4``, every line-year
    challenge (``rmi-2223-C1`` … ``rmi-2223-C4XL``, ``rmi-2324-C1`` … ``rmi-2324-C4``, with
    ``C1a``, ``C2a`` and the ``-min`` variants) and the four seed C4 mazes ``seed-1`` …
    ``seed-4``; :func:`grid_for` gives each one's grid, ``resources.challenge`` its config and mode.
    """
    names = {
        key: c.paths()[0]
        for key, c in official_challenges().items()
        if c.year in _NAMED_YEARS and (c.year != "rmi-2122" or c.name in _NAMED_2122)
    }
    root = labs_dir()
    names.update({f"seed-{k}": root / "seed-c4" / f"C4_maze_{k}.xml" for k in range(1, _SEED_MAZES + 1)})
    return names


def grid_for(lab_path: Path) -> Path:
    """The grid file that goes with a lab: an official challenge's own (C1a and the ``-min`` labs
    share their challenge's), the 2024/25 C4 grid for the seed mazes, else
    :func:`default_grid_path` (what ``generate`` writes)."""
    lab_path = Path(lab_path)
    for c in official_challenges().values():
        lab, grid, _ = c.paths()
        if lab_path.resolve() == lab.resolve():
            return grid
    if lab_path.parent.name == "seed-c4":
        return labs_dir() / "rmi-2425" / "C4-grid.xml"
    return default_grid_path(lab_path)


# --- command line --------------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    from .mazefamilies import FAMILIES

    parser = argparse.ArgumentParser(prog="ciberrato-gym generate", description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, help="random seed (same seed, same files)")
    parser.add_argument("--beacons", type=int, default=4, help=f"targets and beacons, 1..{MAX_BEACONS} (default 4)")
    parser.add_argument(
        "--loops", type=float, default=0.0, help="fraction of the remaining walls removed, 0..1 (default 0)"
    )
    parser.add_argument(
        "--family",
        default="classic",
        choices=tuple(FAMILIES),
        help="kind of wall maze (ciberrato_gym.mazefamilies; default classic, today's)",
    )
    parser.add_argument("--line", action="store_true", help="a line-following lab (the 2022/23, 2023/24 kind) instead")
    parser.add_argument("--squares", type=int, default=20, help="--line: 2x2 squares inside the loop (default 20)")
    parser.add_argument(
        "--diagonals",
        type=float,
        default=0.5,
        help="--line: fraction of corners cut at 45 deg, 0 for mode 4 (default 0.5)",
    )
    keep_old_spelling(parser, parser.add_argument("-o", "--out", dest="output", type=Path, metavar="FILE",
                                                  help="lab XML file to write"))  # fmt: skip
    parser.add_argument("--grid-out", type=Path, help="grid XML file (default: next to -o, '-lab' -> '-grid')")
    parser.add_argument("--benchmark", type=Path, metavar="DIR", help="write the whole benchmark set into DIR instead")
    return parser


def default_grid_path(lab_path: Path) -> Path:
    """The one naming rule of a lab's grid: ``X-lab.xml`` -> ``X-grid.xml``, any other ``X.xml`` -> ``X-grid.xml``."""
    lab_path = Path(lab_path)
    name = lab_path.name
    stem = name[: -len("-lab.xml")] if name.endswith("-lab.xml") else lab_path.stem
    return lab_path.with_name(f"{stem}-grid.xml")


def main(argv: list[str]) -> int:
    """``ciberrato-gym generate --seed N --beacons K [--family F] [--loops P | --line [--squares S]
    [--diagonals D]] -o lab.xml``."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.benchmark is not None:
        print(f"wrote {len(write_benchmark_set(args.benchmark))} mazes to {args.benchmark}")
        return 0
    if args.seed is None or args.output is None:
        parser.error("--seed and -o are required (or --benchmark DIR)")
    grid_path = args.grid_out or default_grid_path(args.output)
    try:
        line = {"squares": args.squares, "diagonals": args.diagonals} if args.line else None
        if line is not None and args.family != "classic":
            raise ValueError("--family makes wall mazes; --line makes a line lab: give one of them")
        write_maze(args.seed, args.output, grid_path, args.beacons, args.loops, line, args.family)
    except ValueError as err:
        parser.error(str(err))
    except OSError as err:  # printed as one "error:" line by ciberrato_gym.errors
        raise FormatError(str(err.filename or args.output), f"cannot be written ({err.strerror})") from None
    print(f"wrote {args.output} and {grid_path}")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
