"""The runs of a campaign: which lab, grid, config and scoring mode, which seed, and how it is graded.

A maze spec is what ``baselines.classical.run --maze`` takes (a lab file, a folder, a maze name,
``named``, ``test``/``train``: :func:`baselines.classical.run.resolve_mazes`), or the key of any
official challenge (``rmi-2122-C3``, ``rmi-2223-C4XL``: :func:`ciberrato_gym.resources.official_challenges`).
A lab that is an official challenge's runs with that challenge's config and scoring mode (§8.5.1),
and is graded as that challenge with its year's scripts; any other lab is a C4 maze, with the C4
config that goes with it (:func:`baselines.classical.run.default_params`: the official noise) and
the 2024/25 C4 scoring mode.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..formats import FormatError, parse_grid
from ..formats.lab import Lab
from ..resources import DEFAULT_CHALLENGE, DEFAULT_YEAR, Challenge, challenge, challenge_base, official_challenges
from ..scoring.grading import year_script
from ..scoring.modes import CELLS, LINES, MAPPING, MODES, PLANNING, reference_text

# The files each challenge hands in (§8.2–8.4): C2 a map, C3 a path, C4 both.
MAP_CHALLENGES, PATH_CHALLENGES = ("C2", "C4"), ("C3", "C4")


@dataclass(frozen=True)
class Episode:
    """One run: files, the server's ``scoring`` mode, the noise ``seed``, the grid slot ``pos``
    (1-based, the agent's ``-p``), the ``challenge`` it is graded as, whether its references are the
    line years' 49 × 21 files (§8.5.6), and the scoring-script version (None: the current one)."""

    lab: str
    grid: str
    params: str
    scoring: int
    seed: int
    pos: int = 1
    challenge: str = DEFAULT_CHALLENGE
    line_files: bool = False
    script: str | None = None

    @property
    def key(self) -> tuple[str, int, int]:
        """What identifies a run in a results file (``--resume`` skips the keys it holds)."""
        return (self.lab, self.seed, self.pos)

    @property
    def maze(self) -> str:
        """``folder/stem`` of the lab, for tables and plots."""
        from baselines.rl.episodes import short_name

        return short_name(self.lab)

    @property
    def number(self) -> str:
        """The challenge number the contract's ``-c`` gives (``C4XL`` → ``4``)."""
        return challenge_base(self.challenge).removeprefix("C")

    def references(self, lab: Lab, start: tuple[float, float]) -> tuple[str | None, str | None]:
        """(map reference, path reference) the challenge is graded against: ``mapping.out`` for
        C2's map, ``planning.out`` for C3's path and for both of C4's (§8.2–8.4)."""
        base = challenge_base(self.challenge)

        def text(name: str) -> str:
            return reference_text(LINES if self.line_files else CELLS, name, lab, start)

        planning = text(PLANNING) if base in PATH_CHALLENGES else None
        if base == "C2":
            return text(MAPPING), None
        return (planning if base in MAP_CHALLENGES else None), planning


def official_for(lab: Path) -> Challenge | None:
    """The official challenge whose lab ``lab`` is, if any."""
    target = lab.resolve()
    return next((c for c in official_challenges().values() if c.paths()[0].resolve() == target), None)


def resolve_labs(spec: str) -> list[Path]:
    """Lab paths of a maze spec (see the module docstring)."""
    from baselines.classical.run import resolve_mazes

    known = official_challenges()
    if spec in known:
        return [known[spec].paths()[0]]
    return resolve_mazes(spec)


def episode_for(
    lab: str | Path,
    seed: int,
    pos: int = 1,
    grid: str | Path | None = None,
    params: str | Path | None = None,
    scoring: int | None = None,
) -> Episode:
    """The episode of one lab and seed, every file checked (``grid``/``params``/``scoring``
    override the lab's own, see the module docstring). A tuner maps its (maze, seed) pairs
    through this."""
    from baselines.classical.run import episode_files

    lab = Path(lab)
    official = official_for(lab)
    default = challenge(DEFAULT_YEAR, DEFAULT_CHALLENGE)
    chosen = official or default
    if params is None and official is not None:
        params = official.paths()[2]
    if grid is None and official is not None:
        grid = official.paths()[1]
    lab_path, grid_path, params_path = episode_files(
        lab, Path(grid) if grid else None, Path(params) if params else None
    )
    slots = len(parse_grid(grid_path).positions)
    if not 1 <= pos <= slots:
        raise FormatError(str(grid_path), f"--pos {pos}: the grid has {slots} slot(s), 1..{slots}")
    mode = chosen.scoring if scoring is None else scoring
    return Episode(
        lab=str(lab_path.resolve()),
        grid=str(grid_path.resolve()),
        params=str(params_path.resolve()),
        scoring=mode,
        seed=seed,
        pos=pos,
        challenge=chosen.name,
        line_files=MODES[chosen.scoring].maps == LINES,
        script=year_script(chosen.year),
    )


def plan(
    spec: str,
    episodes: int,
    first_seed: int = 0,
    pos: int = 1,
    grid: str | Path | None = None,
    params: str | Path | None = None,
    scoring: int | None = None,
) -> list[Episode]:
    """Every run of a campaign: each lab of ``spec`` × seeds ``first_seed …``, maze by maze."""
    if episodes < 1:
        raise ValueError(f"--episodes {episodes}: at least one seed per maze")
    labs = resolve_labs(spec)
    firsts = [episode_for(lab, first_seed, pos, grid, params, scoring) for lab in labs]  # checks every file first
    return [replace(e, seed=first_seed + k) for e in firsts for k in range(episodes)]
