"""Where the shipped mazes and presets live (inside the package, so a fresh install has them)."""

from __future__ import annotations

from pathlib import Path

_ROOT = Path(__file__).resolve().parent / "mazes"


def labs_dir() -> Path:
    """The folder of shipped labs: ``rmi-2425/C4-lab.xml``, ``seed-c4/C4_maze_1.xml``, …"""
    return _ROOT


DEFAULT_YEAR, DEFAULT_CHALLENGE = "rmi-2425", "C4"  # what every command uses unless told otherwise


def preset(year: str = DEFAULT_YEAR, challenge: str = DEFAULT_CHALLENGE) -> tuple[Path, Path, Path]:
    """(lab, grid, config) of an official challenge; by default the RMI 2024/25 C4 files."""
    folder = _ROOT / year
    paths = tuple(folder / f"{challenge}-{kind}.xml" for kind in ("lab", "grid", "config"))
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise FileNotFoundError(f"no shipped preset {year}/{challenge}: missing {', '.join(missing)}")
    return paths  # type: ignore[return-value]
