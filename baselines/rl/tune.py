"""Tune the classical agent's gains: ``python -m baselines.rl.tune --method M --budget N --out DIR``.

Methods: ``ppo``/``sac`` (stable-baselines3 on ``GainTuningEnv``), ``cma`` (CMA-ES), ``random``
(uniform search, the manual campaign's equivalent) and ``optuna`` (TPE, ``--storage`` shares the
study). ``--budget`` counts C4 episodes; each evaluation of a gain set is ``--episodes-per-eval``
of them: by default the same training episodes (maze, seed) for every gain set, drawn with
``--seed`` (``--no-common-episodes``: fresh ones per evaluation, fixed by seed and index). Rerunning the same command
with the same ``--out`` resumes (see each method's module for how); ``--resume --out DIR`` resumes the run recorded
in ``DIR`` with its own settings. An ``--out`` that holds a run with other settings (method, seed, episodes …) is
refused, so ``best.json`` never relabels another run's results. Ctrl-C keeps every logged evaluation and prints the
command that resumes. Writes ``run.json`` (the settings), ``evaluations.jsonl``, ``evaluations.csv``, ``best.json``
and ``best_so_far.png`` to ``--out``.

The reward is that of ``baselines.rl.episodes``: −cycles/1000 for an episode that finishes at the start with the full
map and path scores and no collision (so "best reward -2.585" is a mean of 2585 cycles), minus penalties otherwise.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ciberrato_gym.cli import keep_old_spelling
from ciberrato_gym.helptext import description
from ciberrato_gym.mazesets import short_name

from .config import RunConfig
from .episodes import CYCLES_SCALE, episode_reward, success, training_mazes
from .log import BEST, EVALUATIONS, RunLog, read_jsonl, repair_torn_tail

METHODS = ("ppo", "sac", "cma", "random", "optuna")
RUN_FILE = "run.json"  # the settings that make a run what it is; an --out holds one run
# The settings of a run (argparse dest -> default); --budget and --jobs may change between invocations.
IDENTITY = {
    "method": None,
    "seed": 0,
    "episodes_per_eval": 1,
    "common_episodes": True,
    "mazes": "train",
    "params": None,
    "study": "ciberrato-gains",
}
EXIT_INTERRUPTED = 130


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


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.tune", description=description(__doc__))
    parser.add_argument("--method", choices=METHODS, help="required, except with --resume")
    parser.add_argument("--budget", type=int, default=370, help="C4 episodes in total (default 370)")
    jobs = parser.add_argument("--jobs", dest="workers", type=int, default=2, metavar="N",
                               help="parallel worker processes / envs (default 2)")  # fmt: skip
    keep_old_spelling(parser, jobs)
    parser.add_argument("--seed", type=int, help="seed of the search (default 0)")
    parser.add_argument("-o", "--out", type=Path, required=True, help="run folder (rerun with the same one to resume)")
    parser.add_argument("--resume", action="store_true", help="continue the run recorded in --out, with its settings")
    parser.add_argument("--storage", help="optuna: sqlite:///f.db, an RDB URL or journal:///path/f.log")
    parser.add_argument("--study", help="optuna study name (default ciberrato-gains)")
    parser.add_argument("--episodes-per-eval", type=int, help="episodes per gain set (default 1)")
    parser.add_argument(
        "--common-episodes",
        action=argparse.BooleanOptionalAction,
        help="evaluate every gain set on the same episodes (default); --no-common-episodes draws new ones each time",
    )
    parser.add_argument("--mazes", help="maze spec of baselines.classical.run (default train)")
    param = parser.add_argument("--param", dest="params", metavar="FILE",
                                help="C4 config XML for every episode (default: each lab's own)")  # fmt: skip
    keep_old_spelling(parser, param)
    return parser


def parse_args(argv: list[str] | None) -> RunConfig:
    parser = _parser()
    args = parser.parse_args(argv)
    repair_torn_tail(args.out / EVALUATIONS)  # before anything reads it or appends to it
    settings = run_settings(args, recorded_settings(args.out))
    if settings["method"] is None:
        parser.error("--method is required (or --resume to continue the run recorded in --out)")
    if args.budget < settings["episodes_per_eval"]:
        parser.error("--budget must cover at least one evaluation")
    return RunConfig(
        method=settings["method"],
        out=args.out,
        budget=args.budget,
        seed=settings["seed"],
        workers=max(1, args.workers),
        mazes=tuple(training_mazes(settings["mazes"])),
        episodes_per_eval=settings["episodes_per_eval"],
        common_episodes=settings["common_episodes"],
        params=settings["params"],
        storage=args.storage,
        study=settings["study"],
        spec=settings["mazes"],
    )


# --- one run per --out -------------------------------------------------------------------------------


def recorded_settings(out: Path) -> dict[str, Any] | None:
    """The settings of the run already in ``out`` (``run.json``; for older folders what their logs say)."""
    if (out / RUN_FILE).is_file():
        return json.loads((out / RUN_FILE).read_text(encoding="utf-8"))
    methods = {str(record.get("method")) for record in read_jsonl(out / EVALUATIONS)}
    if not methods:
        return None
    legacy: dict[str, Any] = {"method": sorted(methods)[0]}
    if (out / BEST).is_file():
        best = json.loads((out / BEST).read_text(encoding="utf-8"))
        legacy.update({key: best[key] for key in ("seed", "episodes_per_eval", "common_episodes") if key in best})
    return legacy


def run_settings(args: argparse.Namespace, recorded: dict[str, Any] | None) -> dict[str, Any]:
    """The run's settings: the command's (defaults filled in), which must agree with a recorded run.

    With ``--resume`` the recorded settings are taken and the command may only repeat them.
    Raises ``ValueError`` (one ``error:`` line) rather than mix two runs in one folder.
    """
    given = {key: getattr(args, key) for key in IDENTITY if getattr(args, key) is not None}
    if args.resume:
        if recorded is None:
            raise ValueError(f"{args.out}: no run to resume there (no {RUN_FILE} or evaluations.jsonl)")
        base = {**IDENTITY, **recorded}
    else:
        base = dict(IDENTITY)
    settings = {**base, **given}
    if recorded is not None:
        differ = {key: value for key, value in recorded.items() if key in settings and settings[key] != value}
        if differ:
            theirs = ", ".join(f"{key}={recorded[key]!r}" for key in differ)
            ours = ", ".join(f"{key}={settings[key]!r}" for key in differ)
            raise ValueError(
                f"{args.out} holds a run with {theirs}, but this command asks for {ours}; its results would be "
                f"relabelled. Use another --out, or --resume --out {args.out} to continue that run"
            )
    return settings


def write_run_file(cfg: RunConfig) -> None:
    """Record the run's settings in ``DIR/run.json`` (first invocation) so later ones can be checked."""
    path = cfg.out / RUN_FILE
    if not path.exists():
        settings = {key: getattr(cfg, key) for key in IDENTITY if key != "mazes"}
        path.write_text(json.dumps({**settings, "mazes": cfg.spec}, indent=1) + "\n", encoding="utf-8")


def resume_command(cfg: RunConfig) -> str:
    """The exact command that continues this run (its settings come from run.json)."""
    args = ["--resume", "--out", str(cfg.out), "--budget", str(cfg.budget), "--jobs", str(cfg.workers)]
    if cfg.storage:
        args += ["--storage", cfg.storage]
    return "python -m baselines.rl.tune " + shlex.join(args)


def explain_reward(record: dict[str, Any]) -> str:
    """What the best reward means in cycles (the reward is −cycles/1000 for a clean, complete episode)."""
    episodes = record["episodes"]
    cycles = sum(e["cycles"] for e in episodes) / len(episodes)
    clean = all(abs(episode_reward(e) + e["cycles"] / CYCLES_SCALE) < 1e-9 for e in episodes)
    if clean:
        return f"= −cycles/{CYCLES_SCALE:g}: mean {cycles:.0f} cycles, finished at the start, full scores, no collision"
    failed = sum(not success(e) for e in episodes)
    return (
        f"= −cycles/{CYCLES_SCALE:g} − penalties (baselines/rl/episodes.py): mean {cycles:.0f} cycles, "
        f"{sum(e['collisions'] for e in episodes)} collisions, {failed} of {len(episodes)} not finished at the start"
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
    write_run_file(cfg)
    before, start = previous_wall(cfg.out), time.perf_counter()
    try:
        extra = runner(cfg.method)(cfg)
    except KeyboardInterrupt:
        logged = len(RunLog(cfg.out, cfg.method).records())
        print(
            f"\ninterrupted: the {logged} evaluations logged in {cfg.out} are kept; resume with: {resume_command(cfg)}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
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
    log = RunLog(cfg.out, cfg.method)
    summary = log.finish(extra)
    if summary is None:
        print("no evaluations logged")
        return 1
    best = next(r for r in log.records() if r["index"] == summary["index"])
    gains = ", ".join(f"{k}={v:.4g}" for k, v in summary["gains"].items())
    print(f"{cfg.method}: {summary['evaluations']} evaluations, {summary['episodes']} episodes, {wall:.0f} s")
    print(f"best reward {summary['reward']:.3f} {explain_reward(best)} (evaluation {summary['index']}): {gains}")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
