"""Shared fixtures and small helpers for the core's tests.

Expected values in the tests are derived by hand from spec/ciberrato-model.md or taken from the
reference data of the real simulator (../shared); never from the code under test. Helpers here
only build inputs (labs, grids, simulators) and do plain geometry the tests check against.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # any pygame use stays headless
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from ciberrato_gym.formats import Grid, Lab, Position, SimParams, parse_lab  # noqa: E402
from ciberrato_gym.physics import Action, Simulator  # noqa: E402

SHARED_DIR = Path(__file__).resolve().parents[1].parent / "shared"
DATA_DIR = Path(__file__).resolve().parent / "data"
LABS_DIR = SHARED_DIR / "labs"
TRACES_DIR = SHARED_DIR / "reference-traces"
REFERENCE_LOG = SHARED_DIR / "reference-outputs" / "rmi-2425-C4-short.log"

# Skips only when the shared reference folder is absent (CI has it).
requires_shared = pytest.mark.skipif(not SHARED_DIR.is_dir(), reason=f"shared reference data not found at {SHARED_DIR}")

GLIBC_GPS_OFFSET = (840.188, 394.383)  # §5.4 / §14: what a fresh glibc process draws


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED_DIR.is_dir():
        pytest.skip(f"shared reference data not found at {SHARED_DIR}")
    return SHARED_DIR


def shared_files(pattern: str) -> list[Path]:
    """Files of the shared folder matching a glob (empty when the folder is absent)."""
    return sorted(SHARED_DIR.glob(pattern)) if SHARED_DIR.is_dir() else []


def file_id(path: Path) -> str:
    """A readable parametrize id: the path relative to the shared folder."""
    return str(path.relative_to(SHARED_DIR))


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
