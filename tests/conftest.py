"""Shared fixtures and small helpers for the tests.

The tests are in three folders: ``core/`` (the core alone, no extra: ``.ci/run`` runs it in a venv
of the core), ``baselines/`` (the classical and line agents, tuning, notebooks) and ``web/`` (the
viewers). This file and the other shared helpers (``clients/``, ``agents/``, ``data/``,
``agent_commands.py``, ``log_measures.py``, ``cli_parsers.py``, ``readme_commands.py``) stay in
``tests/``, which pyproject's ``pythonpath`` puts on the path of every test file; test file names
must differ across the folders (pytest imports them by their bare names).

Expected values in the tests are derived by hand from docs/spec.md or taken from the reference data
of the real simulator; never from the code under test. Helpers here only build inputs (labs, grids,
simulators) and do plain geometry the tests check against.

The reference data (see ``reference/*/README.md``) is the repository's own copy: the official labs
in ``ciberrato_gym/mazes/`` and ``reference/{reference-traces,reference-outputs,reference-logs}/``.
A team data folder ``../shared`` beside the clone, when present, is read too: its files are added
to the repository's, or override them, by relative path, so newer data there is tested as well.
Both are merged into one read-only view (a folder of links, :data:`REFERENCE_DIR`) with the layout
``labs/``, ``reference-traces/``, ``reference-outputs/``, ``reference-logs/``; every helper below
points into it. Nothing skips for missing data: ``tests/core/test_reference_data.py`` fails if a data
set is absent, and an empty parametrization fails the collection (``empty_parameter_set_mark``).
"""

from __future__ import annotations

import atexit
import math
import os
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # any pygame use stays headless
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from ciberrato_gym.formats import Grid, Lab, Position, SimParams, parse_lab  # noqa: E402
from ciberrato_gym.physics import Action, Simulator  # noqa: E402

REPO_DIR = Path(__file__).resolve().parents[1]
DATA_DIR = Path(__file__).resolve().parent / "data"  # the tests' own small inputs
TEAM_SHARED_DIR = REPO_DIR.parent / "shared"  # optional extra data; never the only source

# Where each data set of the view comes from in the repository (the view's sub-folder → repo folder).
REPO_DATA_SETS = {
    "labs": REPO_DIR / "ciberrato_gym" / "mazes",
    "reference-traces": REPO_DIR / "reference" / "reference-traces",
    "reference-outputs": REPO_DIR / "reference" / "reference-outputs",
    "reference-logs": REPO_DIR / "reference" / "reference-logs",
}
NOT_REFERENCE_DATA = {"labs": ("generated",)}  # the mazes folder also ships our own generated mazes
# Folders named differently in the team folder: its relative path → the repository's (same bytes).
RENAMED = {"labs/seed-c4-mazes": "labs/seed-c4"}


def _data_files(root: Path, excluded: Iterable[str] = ()) -> dict[str, Path]:
    """Relative path → file, for every file under ``root`` outside the ``excluded`` top folders."""
    if not root.is_dir():
        return {}
    files = {}
    for path in root.rglob("*"):
        rel = path.relative_to(root)
        if path.is_file() and rel.parts[0] not in excluded and "__pycache__" not in rel.parts:
            files[rel.as_posix()] = path
    return files


def _renamed(rel: str) -> str:
    for old, new in RENAMED.items():
        if rel.startswith(old + "/"):
            return new + rel[len(old) :]
    return rel


def merged_sources(shared: Path | None = TEAM_SHARED_DIR) -> dict[str, Path]:
    """The view's contents, relative path → real file: the repository's, then the team folder's on top."""
    files: dict[str, Path] = {}
    for name, folder in REPO_DATA_SETS.items():
        excluded = NOT_REFERENCE_DATA.get(name, ())
        files.update({f"{name}/{rel}": path for rel, path in _data_files(folder, excluded).items()})
    if shared is not None:
        for name in REPO_DATA_SETS:
            for rel, path in _data_files(shared / name).items():
                files[_renamed(f"{name}/{rel}")] = path
    return files


def _link(target: Path, link: Path) -> None:
    try:
        link.symlink_to(target, target_is_directory=target.is_dir())
    except OSError:  # no symlinks (e.g. Windows without the privilege): copy instead
        (shutil.copytree if target.is_dir() else shutil.copy2)(target, link)


def build_reference_view(sources: dict[str, Path]) -> Path:
    """A temporary folder of links with the layout of the data sets; removed when the process exits."""
    root = Path(tempfile.mkdtemp(prefix="ciberrato-reference-"))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    for rel, path in sorted(sources.items()):
        link = root / rel
        link.parent.mkdir(parents=True, exist_ok=True)
        _link(path.resolve(), link)
    for old, new in RENAMED.items():  # the team folder's names resolve too (they appear in its READMEs)
        if (root / new).is_dir() and not (root / old).exists():
            _link(root / new, root / old)
    return root


REFERENCE_DIR = build_reference_view(merged_sources(TEAM_SHARED_DIR if TEAM_SHARED_DIR.is_dir() else None))
LABS_DIR = REFERENCE_DIR / "labs"  # the official labs, grids and configs (ciberrato_gym/mazes)
TRACES_DIR = REFERENCE_DIR / "reference-traces"
OUTPUTS_DIR = REFERENCE_DIR / "reference-outputs"
LOGS_DIR = REFERENCE_DIR / "reference-logs"
REFERENCE_LOG = OUTPUTS_DIR / "rmi-2425-C4-short.log"
SHARED_DIR = REFERENCE_DIR  # the historical name: the folder with labs/, reference-traces/, …

GLIBC_GPS_OFFSET = (840.188, 394.383)  # §5.4 / §14: what a fresh glibc process draws


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The reference-data view (the historical name of :data:`REFERENCE_DIR`)."""
    return REFERENCE_DIR


def shared_files(pattern: str) -> list[Path]:
    """Files of the reference-data view matching a glob, e.g. ``reference-traces/*_nonoise.jsonl``.

    Folders reachable only under a second name (:data:`RENAMED`) are listed once, under the
    repository's name.
    """
    aliases = {Path(old) for old in RENAMED}
    found = (p for p in REFERENCE_DIR.glob(pattern) if p.is_file())
    return sorted(p for p in found if not any(a in p.relative_to(REFERENCE_DIR).parents for a in aliases))


reference_files = shared_files  # a clearer name for new tests


def file_id(path: Path) -> str:
    """A readable parametrize id: the path relative to the reference-data view (``labs/rmi-2425/C4-lab.xml``)."""
    return Path(path).relative_to(REFERENCE_DIR).as_posix()


def source_of(path: Path) -> Path:
    """The real file behind a path of the view (in the repository or in the team folder)."""
    return Path(path).resolve()


# --- building inputs ---------------------------------------------------------------------------


def lab_xml(body: str = "", width: float = 20, height: float = 10, name: str = "test lab") -> str:
    """A Lab XML document around ``body`` (Beacon/Target/Row/Wall elements)."""
    return f'<Lab Name="{name}" Width="{width}" Height="{height}">\n{body}\n</Lab>\n'


def wall_xml(corners: Iterable[tuple[float, float]], height: float | None = None) -> str:
    head = "<Wall>" if height is None else f'<Wall Height="{height}">'
    return head + "".join(f'<Corner X="{x}" Y="{y}"/>' for x, y in corners) + "</Wall>"


def rect(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def make_lab(body: str = "", width: float = 20, height: float = 10) -> Lab:
    return parse_lab(lab_xml(body, width, height))


def row_walls(pos: int, pattern: str, height: float | None = None, lab_height: float = 14):
    """The walls one Row decodes to, through the public parser."""
    attr = "" if height is None else f' Height="{height}"'
    return make_lab(f'<Row Pos="{pos}"{attr} Pattern="{pattern}"/>', width=28, height=lab_height).walls


def quiet(params: SimParams | None = None, **changes: object) -> SimParams:
    """Noise-free parameters with GPS, compass and beacon sensors on (the §14 setup)."""
    base = (params or SimParams()).without_noise()
    return base.replace(**{"gps": True, "beacon_sensor": True, "compass_sensor": True, **changes})


def make_sim(
    lab: Lab,
    starts: Sequence[tuple[float, float, float]],
    params: SimParams | None = None,
    *,
    seed: int | None = 0,
    gps_offset: tuple[float, float] | None = GLIBC_GPS_OFFSET,
    ir_angles: Sequence[float] | None = None,
    start: bool = True,
    **kwargs: object,
) -> Simulator:
    """A simulator with one robot per start pose ``(x, y, dir_deg)``, registered and started."""
    grid = Grid(tuple(Position(x, y, d) for x, y, d in starts))
    sim = Simulator(lab, grid, params if params is not None else quiet(), seed=seed, gps_offset=gps_offset, **kwargs)
    for k in range(len(starts)):
        sim.add_robot(f"r{k + 1}", k + 1, ir_angles)
    if start:
        sim.start()
    return sim


def drive(sim: Simulator, left: float, right: float, cycles: int = 1, robot_id: int = 1) -> None:
    """Send one command, then run ``cycles`` cycles (inputs persist, §2.2)."""
    sim.queue_action(robot_id, Action(left=left, right=right))
    for _ in range(cycles):
        sim.step()


def pose(sim: Simulator, robot_id: int = 1) -> tuple[float, float, float]:
    """The committed pose (x, y, dir in degrees)."""
    r = sim.robots[robot_id]
    return r.x, r.y, math.degrees(r.theta)


# --- independent arithmetic of the spec ----------------------------------------------------------


def round_tenth(value: float) -> float:
    """round_0.1(v) = floor(10 v + 0.5) / 10 (§5.2, §5.4)."""
    return math.floor(10 * value + 0.5) / 10


def ir_expected(distance: float) -> float:
    """Noise-free IR value for a cone distance d (§5.2)."""
    return round_tenth(1 / distance if distance > 0.01 else 100.0)


def segment_distance(px: float, py: float, a: tuple[float, float], b: tuple[float, float]) -> float:
    """Euclidean distance from a point to a segment."""
    (ax, ay), (bx, by) = a, b
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / length2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def polygon_edges(corners: Sequence[tuple[float, float]]) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    return [(corners[i], corners[(i + 1) % len(corners)]) for i in range(len(corners))]


def signed_area(corners: Sequence[tuple[float, float]]) -> float:
    """Shoelace area: positive for counter-clockwise corners."""
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in polygon_edges(corners))
