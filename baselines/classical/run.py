"""Benchmark the classical agent: ``python -m baselines.classical.run --maze M --episodes N --seed S``.

``M`` is a lab file, a folder of ``*-lab.xml``/``C4_maze_*.xml`` files, a name from
``ciberrato_gym.mazegen.named_mazes()`` (``rmi-2425-C4``, ``seed-1`` …), ``named`` (the six C4
mazes), or ``test``/``train`` (the generated benchmark sets). A lab's grid is found by the
naming rule of ``ciberrato-gym generate`` (``X.xml`` or ``X-lab.xml`` -> ``X-grid.xml``), so
``generate -o X.xml`` then ``run --maze X.xml`` works; ``--lab L --grid G --param P`` runs files
of any names. Every file is checked before the first episode. Prints one table row per maze and
optionally writes every episode as JSON. ``run_episode`` is the entry point for tuning.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections.abc import Iterable
from multiprocessing import Pool
from pathlib import Path
from typing import Any

from ciberrato_gym.helptext import description
from ciberrato_gym.mazesets import default_params, episode_files, resolve_mazes
from ciberrato_gym.scoring.grading import perfect

from .config import PARAMETER_SETS, AgentConfig
from .control import Gains

# What an episode's result keeps of the official grade (ciberrato_gym.scoring.grading).
GRADE_KEYS = (
    "finished",
    "finished_at_start",
    "cycles",
    "collisions",
    "map_score",
    "map_max",
    "path_score",
    "path_error",
)


def run_episode(
    lab_path: str | Path,
    seed: int,
    gains: Gains = Gains(),  # noqa: B008 - frozen dataclass
    grid: str | Path | None = None,
    params: str | Path | None = None,
    out_base: str | Path | None = None,
    config: AgentConfig | None = None,
) -> dict[str, Any]:
    """One seeded noisy C4 episode in ``CiberRato-C4-v0``; returns its official grade
    (finished, finished_at_start, cycles, collisions, map and path scores) and the wall time."""
    import gymnasium as gym

    import ciberrato_gym  # noqa: F401 - registers the envs
    from ciberrato_gym.mazegen import grid_for
    from ciberrato_gym.policies import env_kwargs
    from ciberrato_gym.rollout import run_episode as run_policy

    from .policy import ClassicalPolicy, classical  # filterpy: the optional "classical" extra

    lab_path = Path(lab_path)
    grid = Path(grid) if grid is not None else grid_for(lab_path)
    params = Path(params) if params is not None else default_params(lab_path)
    env = gym.make("ciberrato_gym:CiberRato-C4-v0", lab=lab_path, grid=grid, params=params, **env_kwargs(classical))
    policy = ClassicalPolicy(env, gains, config=config)
    # The files an agent writes at the end are what the official graders score (§8.4): the loop submits them.
    official, _, _, wall = run_policy(env, policy, seed)
    if out_base is not None:
        policy.agent.write_files(out_base)
    env.close()
    return {
        "maze": str(lab_path),
        "seed": seed,
        **{key: official[key] for key in GRADE_KEYS},
        "wall_s": round(wall, 3),
    }


Job = tuple[str, int, str, "str | None", "str | None"]  # (lab, seed, gain set, grid or None, params or None)


def _run_job(job: Job) -> dict[str, Any]:
    lab, seed, gains, grid, params = job
    gain_set, config = PARAMETER_SETS[gains]
    return run_episode(lab, seed, gain_set, grid=grid, params=params, config=config)


def summarise(results: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per maze (and one for all): finished %, cycles median/worst, collisions, map and path scores, wall."""
    by_maze: dict[str, list[dict[str, Any]]] = {}
    for r in results:
        by_maze.setdefault(r["maze"], []).append(r)
    rows = []
    if len(by_maze) > 1:  # the whole set too: its median is the figure tuning is judged by
        by_maze = {**by_maze, "all/all": [r for rs in by_maze.values() for r in rs]}
    for maze, rs in by_maze.items():
        cycles = [r["cycles"] for r in rs]
        rows.append(
            {
                "maze": f"{Path(maze).parent.name}/{Path(maze).stem}",
                "episodes": len(rs),
                "finished_pct": 100.0 * sum(r["finished_at_start"] for r in rs) / len(rs),
                "cycles_median": statistics.median(cycles),
                "cycles_worst": max(cycles),
                "collisions": sum(r["collisions"] for r in rs),
                "map": f"{min(r['map_score'] for r in rs):g}/{rs[0]['map_max']:g}" if maze != "all/all" else "-",
                "perfect": sum(perfect(r) for r in rs),
                "path_min": min(r["path_score"] for r in rs),
                "wall_s": statistics.mean(r["wall_s"] for r in rs),
            }
        )
    return rows


def print_table(rows: list[dict[str, Any]]) -> None:
    print(
        f"{'maze':<24}{'n':>4}{'fin%':>7}{'cyc med':>9}{'worst':>7}{'coll':>6}"
        f"{'map (min)':>14}{'path min':>10}{'perfect':>8}{'wall s':>8}"
    )
    for r in rows:
        print(
            f"{r['maze'][-24:]:<24}{r['episodes']:>4}{r['finished_pct']:>7.0f}{r['cycles_median']:>9.0f}"
            f"{r['cycles_worst']:>7}{r['collisions']:>6}{r['map']:>14}{r['path_min']:>10.3f}{r['perfect']:>8}{r['wall_s']:>8.2f}"
        )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m baselines.classical.run", description=description(__doc__))
    mazes = parser.add_mutually_exclusive_group()
    mazes.add_argument("--maze", help="lab file, folder, maze name, 'named' (default), 'test' or 'train'")
    mazes.add_argument("--lab", type=Path, help="one lab file of any name (with --grid and --param)")
    parser.add_argument("--grid", type=Path, help="grid file for every maze (default: each lab's own, X-grid.xml)")
    parser.add_argument("--param", type=Path, help="parameters file for every maze (default: each lab's C4 config)")
    parser.add_argument("--episodes", type=int, default=10, help="seeds per maze (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("-o", "--out", type=Path, help="write every episode's result to this JSON file")
    parser.add_argument("--gains", choices=sorted(PARAMETER_SETS), default="hand",
                        help="gains + structural parameters: the slides' hand set (default) or a tuned set of"
                             " docs/tuning.md")  # fmt: skip
    return parser


def plan_jobs(args: argparse.Namespace) -> list[Job]:
    """Every episode to run, after checking every file it needs (a bad file fails before the first)."""
    labs = [args.lab] if args.lab is not None else resolve_mazes(args.maze or "named")
    files = [episode_files(Path(lab), args.grid, args.param) for lab in labs]
    return [
        (str(lab), args.seed + k, args.gains, str(grid), str(params))
        for lab, grid, params in files
        for k in range(args.episodes)
    ]


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from tqdm import tqdm

    from ciberrato_gym.errors import check_output_path

    from .agent import ClassicalAgent  # noqa: F401 - a missing filterpy fails here, before any episode

    check_output_path(args.out, "--out")
    jobs = plan_jobs(args)
    if args.jobs > 1:
        with Pool(args.jobs) as pool:
            results = list(tqdm(pool.imap(_run_job, jobs), total=len(jobs), desc="episodes"))
    else:
        results = [_run_job(job) for job in tqdm(jobs, desc="episodes")]
    print_table(summarise(results))
    if args.out is not None:
        args.out.write_text(json.dumps(results, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
