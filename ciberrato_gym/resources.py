"""Where the shipped mazes and presets live (inside the package, so a fresh install has them)."""

from __future__ import annotations

from pathlib import Path

_ROOT = Path(__file__).resolve().parent / "mazes"


def labs_dir() -> Path:
    """The folder of shipped labs: ``rmi-2425/C4-lab.xml``, ``seed-c4/C4_maze_1.xml``, …"""
    return _ROOT


def preset(year: str, challenge: str) -> tuple[Path, Path, Path]:
    """(lab, grid, config) of an official challenge, e.g. ``preset("rmi-2425", "C4")``."""
    folder = _ROOT / year
    paths = tuple(folder / f"{challenge}-{kind}.xml" for kind in ("lab", "grid", "config"))
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise FileNotFoundError(f"no shipped preset {year}/{challenge}: missing {', '.join(missing)}")
    return paths  # type: ignore[return-value]
