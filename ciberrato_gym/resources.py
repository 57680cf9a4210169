"""Where the shipped mazes and presets live (inside the package, so a fresh install has them), and
the official challenges of every year: which lab, grid and config each used, under which scoring
mode (spec §8.5.1)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

_ROOT = Path(__file__).resolve().parent / "mazes"


def labs_dir() -> Path:
    """The folder of shipped labs: ``rmi-2425/C4-lab.xml``, ``seed-c4/C4_maze_1.xml``, …"""
    return _ROOT


DEFAULT_YEAR, DEFAULT_CHALLENGE = "rmi-2425", "C4"  # what every command uses unless told otherwise


@dataclass(frozen=True)
class Challenge:
    """One official challenge: its files (relative to :func:`labs_dir`), ``--scoring`` mode and,
    where its year's rule differs from the mode's default, its C1 loop turn order (§8.1;
    ``None``: the mode's default, :data:`ciberrato_gym.scoring.modes.MODES`)."""

    year: str
    name: str
    lab: str
    grid: str
    config: str
    scoring: int
    loop_order: str | None = None

    @property
    def base(self) -> str:
        """The challenge this one is a variant of (:func:`challenge_base`)."""
        return challenge_base(self.name)

    @property
    def key(self) -> str:
        """``rmi-2324-C1a``: the year and the challenge, the name of :func:`official_challenges`."""
        return f"{self.year}-{self.name}"

    def paths(self) -> tuple[Path, Path, Path]:
        return _ROOT / self.lab, _ROOT / self.grid, _ROOT / self.config


def challenge_base(name: str) -> str:
    """The challenge a variant belongs to: ``C1a`` → ``C1``, ``C2-min`` → ``C2``, ``C4XL`` → ``C4``."""
    return name.split("-")[0].removesuffix("XL").removesuffix("a")


def _standard(
    year: str, name: str, scoring: int, lab: str = "", config: str = "", loop_order: str | None = None
) -> Challenge:
    """A challenge whose files follow the official ``CN-lab.xml`` / ``-grid`` / ``-config`` names,
    except a variant's own lab or config file (C1a, the ``-min`` labs)."""
    base = challenge_base(name)
    return Challenge(
        year,
        name,
        f"{year}/{lab or f'{name}-lab.xml'}",
        f"{year}/{base}-grid.xml",
        f"{year}/{config or f'{base}-config.xml'}",
        scoring,
        loop_order,
    )


# The start scripts' modes (§8.5.1). The -min variants and C1a/C2a take the base challenge's grid.
# 2021/22's C1 turned right first (§8.1); every other C1 of mode 1 keeps the mode's default.
_CHALLENGES: tuple[Challenge, ...] = (
    _standard("rmi-2122", "C1", 1, loop_order="2122"),
    _standard("rmi-2122", "C2", 2),
    _standard("rmi-2122", "C2-min", 2, lab="C2-lab-min.xml", config="C2-config-min.xml"),
    _standard("rmi-2122", "C3", 3),
    _standard("rmi-2122", "C3-2", 3, lab="C3-lab-2.xml"),
    _standard("rmi-2122", "C3-min", 3, lab="C3-lab-min.xml", config="C3-config-min.xml"),
    _standard("rmi-2122", "C4", 3),
    _standard("rmi-2122", "C5", 3),
    _standard("rmi-2223", "C1", 4),
    _standard("rmi-2223", "C2", 5),
    Challenge("rmi-2223", "C2a", "rmi-2223/C2a-lab.xml", "rmi-2223/C2a-grid.xml", "rmi-2223/C2a-config.xml", 5),
    _standard("rmi-2223", "C3", 6),
    _standard("rmi-2223", "C4", 6),
    Challenge("rmi-2223", "C4XL", "rmi-2223/C4XL-lab.xml", "rmi-2223/C4XL-grid.xml", "rmi-2223/C4XL-config.xml", 6),
    _standard("rmi-2324", "C1", 7),
    _standard("rmi-2324", "C1a", 7, lab="C1a-lab.xml"),
    _standard("rmi-2324", "C2", 5),
    _standard("rmi-2324", "C2-min", 5, lab="C2-lab-min.xml", config="C2-config-min.xml"),
    _standard("rmi-2324", "C3", 6),
    _standard("rmi-2324", "C3-min", 6, lab="C3-lab-min.xml", config="C3-config-min.xml"),
    _standard("rmi-2324", "C4", 6),
    _standard("rmi-2425", "C1", 1),
    _standard("rmi-2425", "C2", 2),
    _standard("rmi-2425", "C3", 3),
    _standard("rmi-2425", "C4", 3),
)


def official_challenges() -> dict[str, Challenge]:
    """Every official challenge shipped, by ``year-name`` (``rmi-2223-C4XL``, ``rmi-2324-C2-min`` …)."""
    return {c.key: c for c in _CHALLENGES}


def challenge(year: str = DEFAULT_YEAR, name: str = DEFAULT_CHALLENGE) -> Challenge:
    """The official challenge ``name`` of ``year``; a clear error naming the known ones otherwise."""
    known = official_challenges()
    try:
        return known[f"{year}-{name}"]
    except KeyError:
        names = ", ".join(c.name for c in _CHALLENGES if c.year == year) or "none"
        years = ", ".join(sorted({c.year for c in _CHALLENGES}))
        raise FileNotFoundError(
            f"no shipped challenge {year}/{name} (that year has: {names}; years: {years})"
        ) from None


def preset(year: str = DEFAULT_YEAR, name: str = DEFAULT_CHALLENGE) -> tuple[Path, Path, Path]:
    """(lab, grid, config) of an official challenge; by default the RMI 2024/25 C4 files."""
    paths = challenge(year, name).paths()
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise FileNotFoundError(f"shipped challenge {year}/{name} is incomplete: missing {', '.join(missing)}")
    return paths


def challenge_of_lab(lab: Path) -> Challenge | None:
    """The official challenge whose shipped lab file ``lab`` is (the same file, whatever path
    leads to it), else ``None``: a replay takes the challenge's rules from this table, never
    from a folder's or a file's name."""
    try:
        target = lab.resolve()
    except OSError:
        return None
    return next((c for c in _CHALLENGES if (_ROOT / c.lab).resolve() == target), None)
