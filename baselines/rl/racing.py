"""Racing: TPE (or random search) over gains + structure, every candidate on the same episodes, successive halving.

``python -m baselines.rl.racing --budget 370 --jobs 2 --seed S --out DIR [--storage URL]``

The protocol (docs/tuning.md, "Racing"):

* **Common random numbers.** ``--episodes`` (maze, seed) pairs are drawn once with ``--seed``
  from the training split (distinct mazes); every candidate runs them in the same order.
* **Cost that requires perfection.** An episode costs its cycles, plus ``IMPERFECT_COST`` × (1 +
  its shortfall, 0…1) unless it finished at the start with the full map score, path score 1 and no
  collision — so one imperfect episode outweighs any saving the others can make, and failures are
  told apart rather than tied (``baselines.rl.evaluator``).
* **Racing.** A candidate reports its mean cost after each episode; optuna's
  ``SuccessiveHalvingPruner`` (asynchronous, reduction factor 3, first rung after one episode)
  stops it at a rung unless it is in the best third there. The budget counts episodes,
  including those of stopped candidates (``baselines.rl.distributed``).
* The hand set is the first candidate. The result is the complete candidate (all episodes) with
  the lowest mean cost.

Writes ``DIR/episodes.jsonl`` (every episode), ``DIR/best.json`` (``gains``: the flat parameter
dict, readable by ``baselines.rl.evaluate``) and ``DIR/trials.csv``. Rerunning the same command
continues the study; Ctrl-C stops the workers (their running candidates fail and do not count)
and prints that command.

What is raced is pluggable: ``RaceConfig`` takes an ``Evaluator`` (``baselines.rl.evaluator``; the
command line races ``ClassicalEvaluator``), its search space (``baselines.rl.param_space``, e.g. from
a TOML file) and the first candidates; ``race(cfg)`` runs it.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ciberrato_gym.cli import keep_old_spelling
from ciberrato_gym.errors import EXIT_INTERRUPTED
from ciberrato_gym.mazesets import short_name

from .distributed import JOURNAL_PREFIX, BudgetLock, Worker, make_storage, spawn_workers, spent
from .episodes import Episode, training_mazes
from .evaluator import ClassicalEvaluator, EpisodeSpec, Evaluator
from .log import append_jsonl, repair_torn_tail
from .param_space import Param, distributions
from .space import HAND_VECTOR, PARAM_NAMES

REDUCTION_FACTOR = 3
EPISODE_LOG = "episodes.jsonl"


def race_episodes(seed: int, mazes: list[str], n: int) -> list[Episode]:
    """``n`` episodes on distinct training mazes (as far as there are), fixed by ``seed``."""
    rng = np.random.default_rng([seed, 14])
    picks = [mazes[int(i)] for i in rng.permutation(len(mazes))]
    picks = (picks * (n // len(picks) + 1))[:n]
    return [(m, int(s)) for m, s in zip(picks, rng.integers(2**31, size=n))]


def sensitivity_starts(path: Path, names: Sequence[str]) -> list[dict[str, float]]:
    """Warm starts from a ``baselines.rl.sensitivity`` report: every one-at-a-time move that saved cycles
    with all episodes perfect, combined — all of them, and the best three."""
    report = json.loads(path.read_text(encoding="utf-8"))
    n = len(report["hand_cycles"])
    good = sorted(
        (r for r in report["rows"] if r["name"] in names and r["delta"] < 0 and r["perfect"] == n),
        key=lambda r: r["delta"],
    )
    best: dict[str, dict[str, Any]] = {}
    for r in good:  # the better side of each parameter
        best.setdefault(r["name"], r)
    ranked = list(best.values())
    return [{r["name"]: r["u"] for r in chosen} for chosen in (ranked, ranked[:3]) if chosen]


@dataclass(frozen=True)
class RaceStep:
    """Step k of a candidate: episode k of the race with the candidate's parameters, logged (picklable)."""

    evaluator: Evaluator
    episodes: tuple[EpisodeSpec, ...]
    log: Path
    slot: int = 0  # the worker's index on this machine

    def __call__(self, params: dict[str, Any], k: int) -> float:
        result = self.evaluator.evaluate(params, self.episodes[k], slot=self.slot)
        append_jsonl(self.log, {"params": params, "step": k, **result.record})
        return result.cost


@dataclass(frozen=True)
class RaceConfig:
    """A race: ``budget`` episodes in all, each candidate on ``episodes`` in order, ``evaluator`` runs them."""

    out: Path
    budget: int
    seed: int
    workers: int
    episodes: tuple[EpisodeSpec, ...]
    storage: str
    study: str
    evaluator: Evaluator
    space: tuple[Param, ...]  # what TPE (or random search) samples
    starts: tuple[dict[str, Any], ...] = ()  # the first candidates, in order: the baseline (hand set) first
    sampler: str = "tpe"  # "tpe" or "random": what proposes the candidates (the race is the same)
    notes: tuple[tuple[str, Any], ...] = ()  # more (key, value) settings for best.json


def classical_race(
    out: Path,
    budget: int,
    seed: int,
    workers: int,
    episodes: Sequence[Episode],
    storage: str,
    study: str,
    names: tuple[str, ...] = PARAM_NAMES,
    radius: float = 1.0,
    starts: tuple[dict[str, float], ...] = (),
    sampler: str = "tpe",
    config: str | None = None,
) -> RaceConfig:
    """The race of the classical agent: ``names`` tuned in [−radius, radius], the hand set first, then
    ``starts`` ({name: u} moves from the hand set); ``config``: the C4 config XML of every episode."""
    evaluator = ClassicalEvaluator(names, radius)
    first = (evaluator.params(HAND_VECTOR), *(evaluator.start(moves) for moves in starts))
    notes: tuple[tuple[str, Any], ...] = (("tuned", list(names)), ("radius", radius), ("starts", list(starts)))
    notes += (("params", config),) if config is not None else ()
    specs = tuple(EpisodeSpec(m, s, config) for m, s in episodes)
    return RaceConfig(out, budget, seed, workers, specs, storage, study, evaluator, evaluator.space(), first,
                      sampler, notes)  # fmt: skip


def _sampler(cfg: RaceConfig, worker: int) -> Any:
    import optuna

    seed = cfg.seed * 1000 + worker
    if cfg.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed, multivariate=True, n_startup_trials=20)


def _pruner() -> Any:
    import optuna

    return optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=REDUCTION_FACTOR)


def prepare(cfg: RaceConfig) -> None:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name=cfg.study, storage=make_storage(cfg.storage), direction="minimize", load_if_exists=True
    )
    with BudgetLock(cfg.storage, cfg.study).held():  # machines starting together enqueue the hand set once
        if study.get_trials(deepcopy=False):
            return
        for start in cfg.starts:
            study.enqueue_trial(start)


def work(cfg: RaceConfig, worker: int) -> None:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.load_study(
        study_name=cfg.study, storage=make_storage(cfg.storage), sampler=_sampler(cfg, worker), pruner=_pruner()
    )
    step = RaceStep(cfg.evaluator, cfg.episodes, cfg.out / EPISODE_LOG, worker)
    lock = BudgetLock(cfg.storage, cfg.study)
    Worker(study, lock, cfg.budget, len(cfg.episodes), step, distributions(cfg.space)).run()


def run(cfg: RaceConfig) -> None:
    prepare(cfg)
    failed = spawn_workers(work, [(cfg, w) for w in range(cfg.workers)])
    if failed:
        raise SystemExit(f"racing workers exited with codes {failed}")


def race(cfg: RaceConfig) -> dict[str, Any]:
    """Run (or continue) the race to its budget; write ``trials.csv`` and ``best.json``; return the summary."""
    cfg.out.mkdir(parents=True, exist_ok=True)
    repair_torn_tail(cfg.out / EPISODE_LOG)  # so the first line appended starts a line of its own
    start = time.perf_counter()
    run(cfg)
    return summarise(cfg, time.perf_counter() - start)


def baseline_trial(cfg: RaceConfig, complete: list[Any]) -> Any | None:
    """The complete trial of the first candidate (the hand set), enqueued first (again if it failed)."""
    if not cfg.starts:
        return None
    return next((t for t in complete if t.system_attrs.get("fixed_params") == cfg.starts[0]), None)


def summarise(cfg: RaceConfig, wall_s: float) -> dict[str, Any]:
    """Write trials.csv and best.json; return the best summary."""
    import optuna
    from optuna.trial import TrialState

    study = optuna.load_study(study_name=cfg.study, storage=make_storage(cfg.storage))
    trials = study.get_trials(deepcopy=False)
    with (cfg.out / "trials.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        columns = list(dict.fromkeys(c for t in trials if t.params for c in cfg.evaluator.summary(t.params)["gains"]))
        w.writerow(["number", "state", "episodes", "mean_cost", *columns])
        for t in trials:
            if not t.params:
                continue
            values = cfg.evaluator.summary(t.params)["gains"]
            last = t.intermediate_values[max(t.intermediate_values)] if t.intermediate_values else None
            w.writerow([t.number, t.state.name, len(t.intermediate_values), last, *(values.get(c) for c in columns)])
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    best = min(complete, key=lambda t: float(t.value if t.value is not None else math.inf))
    hand = baseline_trial(cfg, complete)
    summary = {
        "method": "racing" if cfg.sampler == "tpe" else f"racing-{cfg.sampler}",
        **cfg.evaluator.summary(best.params),
        "trial": best.number,
        "mean_cost": best.value,
        "hand_mean_cost": hand.value if hand else None,
        "budget": cfg.budget,
        "episodes_spent": sum(len(t.intermediate_values) for t in trials if t.state != TrialState.FAIL),
        "trials": {s.name: sum(t.state == s for t in trials) for s in TrialState},
        "seed": cfg.seed,
        "workers": cfg.workers,
        "train_episodes": [[short_name(e.maze), e.seed] for e in cfg.episodes],
        "storage": cfg.storage.split("@")[-1],
        "study": cfg.study,
        **dict(cfg.notes),
        "wall_s": round(wall_s, 1),
    }
    (cfg.out / "best.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    return summary


def parse_args(argv: list[str] | None) -> RaceConfig:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.racing", description=__doc__.split("\n")[0])
    parser.add_argument("--budget", type=int, default=370, help="C4 episodes in total (default 370)")
    jobs = parser.add_argument("--jobs", dest="workers", type=int, default=2, metavar="N",
                               help="worker processes on this machine (default 2)")  # fmt: skip
    keep_old_spelling(parser, jobs)
    parser.add_argument("--seed", type=int, default=0, help="draws the race's episodes and seeds TPE (default 0)")
    parser.add_argument("--episodes", type=int, default=9, help="episodes per complete candidate (default 9)")
    parser.add_argument("--mazes", default="train", help="maze spec of baselines.classical.run (default train)")
    parser.add_argument("-o", "--out", type=Path, required=True, help="run folder")
    parser.add_argument("--storage", help="postgresql://…, sqlite:///f.db or journal:///f.log (default DIR/optuna.log)")
    parser.add_argument("--study", default="ciberrato-racing", help="optuna study name (default ciberrato-racing)")
    parser.add_argument("--only", help="comma-separated parameter names to tune (default all); the rest stay hand")
    parser.add_argument("--radius", type=float, default=1.0, help="search u in [-R, R] per component (default 1)")
    parser.add_argument("--start", type=Path, help="warm starts from a baselines.rl.sensitivity JSON report")
    parser.add_argument("--sampler", choices=("tpe", "random"), default="tpe",
                        help="what proposes candidates: optuna's TPE (default) or uniform random search")  # fmt: skip
    param = parser.add_argument("--param", dest="params", metavar="FILE",
                                help="C4 config XML for every episode (default: each lab's own)")  # fmt: skip
    keep_old_spelling(parser, param)
    args = parser.parse_args(argv)
    if args.params is not None and not Path(args.params).is_file():
        parser.error(f"--param: {args.params}: no such file")
    names = PARAM_NAMES if not args.only else tuple(n.strip() for n in args.only.split(","))
    unknown = sorted(set(names) - set(PARAM_NAMES))
    if unknown:
        parser.error(f"--only: unknown parameter names {unknown}")
    if args.budget < 1 or args.episodes < 1 or args.workers < 1:
        parser.error("--budget, --episodes and --jobs must be positive")
    storage = args.storage or f"{JOURNAL_PREFIX}{(args.out / 'optuna.log').resolve()}"
    if not storage.startswith((JOURNAL_PREFIX, "sqlite:///", "postgresql")):
        parser.error(f"--storage {storage.split('@')[-1]}: expected postgresql://…, sqlite:///FILE or journal:///FILE")
    episodes = tuple(race_episodes(args.seed, training_mazes(args.mazes), args.episodes))
    if not 0 < args.radius <= 1:
        parser.error("--radius must be in (0, 1]")
    if args.start is not None and not args.start.is_file():
        parser.error(f"--start: {args.start}: no such file")
    starts = tuple(sensitivity_starts(args.start, names)) if args.start else ()
    return classical_race(args.out, args.budget, args.seed, args.workers, episodes, storage, args.study, names,
                          args.radius, starts, args.sampler, args.params)  # fmt: skip


def interrupted(cfg: RaceConfig, argv: list[str]) -> int:
    """After Ctrl-C (the workers are stopped, their running trials failed): one line saying what is kept."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.load_study(study_name=cfg.study, storage=make_storage(cfg.storage))
        kept = (f"{spent(study)[0]} of {cfg.budget} episodes are kept in the study (those of the candidates "
                "that were running do not count)")  # fmt: skip
    except Exception:  # the study may not exist yet (Ctrl-C while it was being created)
        kept = "nothing was lost"
    command = "python -m baselines.rl.racing " + shlex.join(argv)
    print(f"\nracing: interrupted; {kept}; continue with the same command: {command}", file=sys.stderr)
    return EXIT_INTERRUPTED


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    cfg = parse_args(argv)
    try:
        s = race(cfg)
    except KeyboardInterrupt:
        return interrupted(cfg, argv)
    print(f"racing: {s['episodes_spent']} episodes, trials {s['trials']}, {s['wall_s']:.0f} s")
    print(f"best trial {s['trial']}: mean cost {s['mean_cost']:.1f} (hand {s['hand_mean_cost']})")
    hand = cfg.evaluator.summary(cfg.starts[0])["gains"] if cfg.starts else {}
    changed = {k: v for k, v in s["gains"].items() if k not in hand or abs(v - hand[k]) > 1e-12}
    print("changed: " + ", ".join(f"{k}={v:.4g}" for k, v in changed.items()))
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
