"""Benchmark the line follower: ``python -m baselines.line.run --year 2223|2324 [--lab C1a] --episodes N``.

Each episode runs the official C1 lab, grid and config of the year (line-sensor noise 0.98,
motor noise 1.5 %, CollisionWallPenalty 5, SimTime 5000) with the year's live score plugged
into the simulator (mode 4 in 2022/23, mode 7 in 2023/24 and for C1a; spec §8.5.1), and
reports the official live score at the end, the laps (loop cells paid / loop length), the
cycles spent off the loop (each cost 10), and the collisions. The robot never sends Finish,
which would throw the control points away (§8.5.2).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from multiprocessing import Pool
from pathlib import Path
from typing import Any

from ciberrato_gym.helptext import description

YEARS = ("2223", "2324")  # the line years; their C1 modes (4, 7, §8.5.1) are the task's defaults


def c1_files(year: str, lab: str = "C1") -> tuple[Path, Path, Path]:
    """Lab, grid and config of a year's C1 challenge; C1a uses the C1 grid and config (§8.5.1)."""
    from ciberrato_gym.resources import preset

    return preset(f"rmi-{year}", lab)


def make_env(year: str, lab: str = "C1", mode: int | None = None, files: tuple[Path, Path, Path] | None = None):
    """The C1 task of the year (``challenge=lab``: C1 or C1a) with the live score of ``mode`` (default:
    the year's, §8.5.1), through the public registration; ``files`` (lab, grid, config) replace the
    shipped ones."""
    import gymnasium as gym

    import ciberrato_gym  # noqa: F401 - registers the envs

    kwargs: dict[str, Any] = {"year": f"rmi-{year}", "challenge": lab}
    if mode is not None:
        kwargs["scoring"] = mode
    if files is not None:
        kwargs.update(zip(("lab", "grid", "params"), files))
    return gym.make("ciberrato_gym:CiberRato-C1-v0", **kwargs).unwrapped


def run_episode(
    year: str,
    seed: int,
    lab: str = "C1",
    max_cycles: int | None = None,
    files: tuple[Path, Path, Path] | None = None,
) -> dict[str, Any]:
    """One seeded episode of the line follower (at most ``max_cycles``); the live score and its parts,
    as the mode's scorer counts them (loop points paid, cycles off the loop)."""
    from ciberrato_gym.rollout import run_episode as run_policy

    from .controller import LineFollower

    env = make_env(year, lab, files=files)
    official, info, _, wall = run_policy(env, LineFollower(env), seed, max_cycles)
    env.close()
    paid, off_loop = env.sim.scorer.paid(env.robot.id)
    return {
        "year": year,
        "lab": lab,
        "mode": env.scoring,
        "seed": seed,
        "cycles": int(info["time"]),
        "score": int(official["score"]),
        "laps": paid / official["loop_cells"],
        "loop_cells": official["loop_cells"],
        "off_loop_cycles": off_loop,
        "collisions": int(info["collisions"]),
        "wall_s": round(wall, 3),
    }


def _run_job(job: tuple[str, int, str]) -> dict[str, Any]:
    return run_episode(*job)


def summarise(results: list[dict[str, Any]]) -> dict[str, Any]:
    """The README row: episodes, laps median, live score median and worst, collisions."""
    scores = [r["score"] for r in results]
    return {
        "lab": f"rmi-{results[0]['year']} {results[0]['lab']} (mode {results[0]['mode']})",
        "episodes": len(results),
        "laps_median": statistics.median(r["laps"] for r in results),
        "score_median": statistics.median(scores),
        "score_worst": min(scores),
        "off_loop_cycles": sum(r["off_loop_cycles"] for r in results),
        "collisions": sum(r["collisions"] for r in results),
    }


def print_episode(r: dict[str, Any]) -> None:
    print(
        f"seed {r['seed']:>4}: laps {r['laps']:5.2f}  live score {r['score']:>6}  "
        f"off-loop cycles {r['off_loop_cycles']:>4}  collisions {r['collisions']}  ({r['wall_s']:.2f} s)"
    )


def print_summary(row: dict[str, Any]) -> None:
    print(
        f"{row['lab']}: {row['episodes']} episodes, laps median {row['laps_median']:.2f}, "
        f"live score median {row['score_median']:g} / worst {row['score_worst']}, "
        f"off-loop cycles {row['off_loop_cycles']}, collisions {row['collisions']}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.line.run", description=description(__doc__))
    parser.add_argument("--year", choices=YEARS, required=True, help="course year of the C1 lab")
    parser.add_argument("--lab", default="C1", choices=("C1", "C1a"), help="C1 (default) or C1a (2324 only)")
    parser.add_argument("--episodes", type=int, default=10, help="seeds to run (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("-o", "--out", type=Path, help="write every episode's result and the summary to this JSON file")
    args = parser.parse_args(argv)
    if args.lab == "C1a" and args.year != "2324":
        print("--lab C1a exists only for --year 2324", file=sys.stderr)
        return 2
    if args.episodes < 1 or args.jobs < 1:
        print("--episodes and --jobs must be at least 1", file=sys.stderr)
        return 2
    try:
        c1_files(args.year, args.lab)
    except FileNotFoundError as err:
        print(err, file=sys.stderr)
        return 2
    jobs = [(args.year, args.seed + k, args.lab) for k in range(args.episodes)]
    results: list[dict[str, Any]] = []
    with Pool(args.jobs) if args.jobs > 1 else _Serial() as pool:
        for r in pool.imap(_run_job, jobs):
            print_episode(r)
            results.append(r)
    row = summarise(results)
    print_summary(row)
    if args.out is not None:
        args.out.write_text(json.dumps({"summary": row, "episodes": results}, indent=1), encoding="utf-8")
    return 0


class _Serial:
    """``Pool``'s ``imap`` in this process (for ``--jobs 1``)."""

    def __enter__(self) -> _Serial:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def imap(self, fn, jobs):
        return map(fn, jobs)


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
