"""Tune the classical agent's gains: ``python -m baselines.rl.tune --method M --budget N --out DIR``.

Methods: ``ppo``/``sac`` (stable-baselines3 on ``GainTuningEnv``), ``cma`` (CMA-ES), ``random``
(uniform search, the manual campaign's equivalent) and ``optuna`` (TPE, ``--storage`` shares the
study). ``--budget`` counts C4 episodes; each evaluation of a gain set is ``--episodes-per-eval``
of them: by default the same training episodes (maze, seed) for every gain set, drawn with
``--seed`` (``--no-common-episodes``: fresh ones per evaluation, fixed by seed and index). Rerunning the same command
with the same ``--out`` resumes (see each method's module for how). Writes ``evaluations.jsonl``,
``evaluations.csv``, ``best.json`` and ``best_so_far.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .config import RunConfig
from .episodes import short_name, training_mazes
from .log import BEST, RunLog

METHODS = ("ppo", "sac", "cma", "random", "optuna")


def runner(method: str) -> Callable[[RunConfig], dict[str, Any]]:
    """The method's run function (imported lazily: torch only loads for ppo/sac)."""
    if method in ("ppo", "sac"):
        from .sb3 import run_sb3

        return run_sb3
    if method == "optuna":
        from .optuna_tpe import run_optuna

        return run_optuna
    from .search import run_cma, run_random

    return run_cma if method == "cma" else run_random


def parse_args(argv: list[str] | None) -> RunConfig:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.tune", description=__doc__.split("\n")[0])
    parser.add_argument("--method", choices=METHODS, required=True)
    parser.add_argument("--budget", type=int, default=370, help="C4 episodes in total (default 370)")
    parser.add_argument("--workers", type=int, default=2, help="parallel worker processes / envs (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True, help="run folder (rerun with the same one to resume)")
    parser.add_argument("--storage", help="optuna: sqlite:///f.db, an RDB URL or journal:///path/f.log")
    parser.add_argument("--study", default="ciberrato-gains", help="optuna study name (default ciberrato-gains)")
    parser.add_argument("--episodes-per-eval", type=int, default=1, help="episodes per gain set (default 1)")
    parser.add_argument(
        "--common-episodes",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="evaluate every gain set on the same episodes (default); --no-common-episodes draws new ones each time",
    )
    parser.add_argument("--mazes", default="train", help="maze spec of baselines.classical.run (default train)")
    parser.add_argument("--params", help="C4 config XML for every episode (default: each lab's own)")
    args = parser.parse_args(argv)
    if args.budget < args.episodes_per_eval:
        parser.error("--budget must cover at least one evaluation")
    return RunConfig(
        method=args.method,
        out=args.out,
        budget=args.budget,
        seed=args.seed,
        workers=max(1, args.workers),
        mazes=tuple(training_mazes(args.mazes)),
        episodes_per_eval=args.episodes_per_eval,
        common_episodes=args.common_episodes,
        params=args.params,
        storage=args.storage,
        study=args.study,
    )


def agent_version() -> str:
    """A hash of the classical agent's sources: tuned gains are only comparable for the same agent."""
    import hashlib

    import baselines.classical as classical

    digest = hashlib.sha256()
    for path in sorted(Path(classical.__file__).parent.glob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def previous_wall(out: Path) -> float:
    """Wall time the earlier invocations of this run already spent (from its best.json)."""
    best = out / BEST
    return json.loads(best.read_text(encoding="utf-8")).get("wall_s_total", 0.0) if best.exists() else 0.0


def main(argv: list[str] | None = None) -> int:
    cfg = parse_args(argv)
    cfg.out.mkdir(parents=True, exist_ok=True)
    before, start = previous_wall(cfg.out), time.perf_counter()
    extra = runner(cfg.method)(cfg)
    wall = time.perf_counter() - start
    settings = {
        "budget": cfg.budget,
        "workers": cfg.workers,
        "seed": cfg.seed,
        "episodes_per_eval": cfg.episodes_per_eval,
        "common_episodes": cfg.common_episodes,
        "agent_version": agent_version(),
        "train_episodes": [[short_name(m), s] for m, s in cfg.episodes(0)] if cfg.common_episodes else None,
    }
    extra = {**extra, **settings, "wall_s": round(wall, 1), "wall_s_total": round(before + wall, 1)}
    summary = RunLog(cfg.out, cfg.method).finish(extra)
    if summary is None:
        print("no evaluations logged")
        return 1
    gains = ", ".join(f"{k}={v:.4g}" for k, v in summary["gains"].items())
    print(f"{cfg.method}: {summary['evaluations']} evaluations, {summary['episodes']} episodes, {wall:.0f} s")
    print(f"best reward {summary['reward']:.3f} (evaluation {summary['index']}): {gains}")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
