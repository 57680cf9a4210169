"""Maze sets by name and the files a C4 episode uses: what ``--maze`` means to every runner.

A maze spec is a lab file, a folder of labs, a maze name (``rmi-2425-C4``, ``seed-1`` …,
:func:`ciberrato_gym.mazegen.named_mazes`), ``named`` (the six named C4 mazes) or ``test`` /
``train`` (the generated benchmark sets), ``gen:FAMILY:A-B`` (seeds A…B of a maze family,
``ciberrato_gym.mazefamilies``, generated on first use), or several of these joined by commas
(``gen:classic:1000-1013,gen:braided:1000-1013``). The classical baseline's runner, the tuners and
``ciberrato-gym grade`` all resolve it here.
"""

from __future__ import annotations

from pathlib import Path

from .resources import labs_dir

NAMED_C4 = ("rmi-2425-C4", "rmi-2122-C4", "seed-1", "seed-2", "seed-3", "seed-4")
DEFAULT_PARAMS = labs_dir() / "rmi-2425" / "C4-config.xml"


def default_params(lab_path: Path) -> Path:
    """The C4 config that goes with a lab: its own ``C4-config.xml`` if shipped, else the 2024/25 one."""
    own = lab_path.with_name("C4-config.xml")
    return own if lab_path.name == "C4-lab.xml" and own.exists() else DEFAULT_PARAMS


def resolve_mazes(spec: str) -> list[Path]:
    """Lab paths for a file, folder, maze name, ``named``, ``test``, ``train``, ``gen:FAMILY:A-B``,
    or a comma-separated list of these."""
    from ciberrato_gym.formats import FormatError
    from ciberrato_gym.mazegen import FAMILY_SET_PREFIX, benchmark_set, family_set, named_mazes, parse_family_set

    if "," in spec and not Path(spec).exists():
        return [lab for part in spec.split(",") for lab in resolve_mazes(part.strip())]
    if spec.startswith(FAMILY_SET_PREFIX):
        try:
            return family_set(*parse_family_set(spec))
        except ValueError as err:
            raise FormatError(spec, str(err)) from None
    names = named_mazes()
    if spec == "named":
        return [names[n] for n in NAMED_C4]
    if spec in ("test", "train"):
        return benchmark_set(spec)
    if spec in names:
        return [names[spec]]
    path = Path(spec)
    if path.is_dir():
        labs = sorted(path.glob("*-lab.xml")) + sorted(path.glob("C4_maze_*.xml"))
        if not labs:
            raise FormatError(spec, "no *-lab.xml or C4_maze_*.xml files in this folder")
        return labs
    if path.is_file():
        return [path]
    choices = ", ".join(sorted(names))
    raise FormatError(spec, f"not a lab file, folder or maze name ({choices}, named, test, train, gen:FAMILY:A-B)")


def episode_files(lab: Path, grid: Path | None, params: Path | None) -> tuple[Path, Path, Path]:
    """The (lab, grid, params) an episode uses, each parsed and cross-checked so that a bad file
    fails before any episode runs. Without ``grid``/``params``: the lab's own (naming rule)."""
    from .formats import FormatError, check_grid_in_lab, parse_grid, parse_lab, parse_params, require_finite_run
    from .mazegen import grid_for

    parsed_lab = parse_lab(lab)
    if grid is None:
        grid = grid_for(lab)
        if not grid.is_file():
            raise FormatError(str(grid), f"not found: the grid that goes with {lab} by name; give it with --grid G")
    check_grid_in_lab(parse_grid(grid), parsed_lab)
    params = params if params is not None else default_params(lab)
    require_finite_run(parse_params(params), "the classical agent's C4 episode")
    return lab, grid, params


def short_name(maze: str | Path) -> str:
    """``folder/stem`` of a lab path, for logs and tables."""
    maze = Path(maze)
    return f"{maze.parent.name}/{maze.stem}"
