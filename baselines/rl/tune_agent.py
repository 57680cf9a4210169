"""``ciberrato-gym tune-agent``: tune a user's own agent program's parameters (docs/grade.md, "Tune your agent").

    ciberrato-gym tune-agent --space space.toml --maze train --budget 500 --jobs 2 --out DIR -- CMD ...

The protocol of the classical tuning (docs/tuning.md), on the agent's command through
``baselines.rl.agent_evaluator.AgentEvaluator``:

1. **Race** (``baselines.rl.racing``, the same implementation): TPE candidates on ``--episodes``
   common episodes drawn from ``--maze``, successive halving, ``--budget`` episodes in all, the
   space's defaults as the first candidate; ``--storage`` shares the study between machines and
   the same command continues it.
2. **Validation**: the defaults and the ``--finalists`` best complete candidates on
   ``--validation`` fresh episodes of the same mazes (seeds the race never drew); the chosen set
   is the one with the lowest validation median among those perfect on every validation episode
   (none: the one with the lowest median cost); ``--choose worst`` takes instead the one whose worst
   maze family (per-family median over the defaults') is best (``baselines.rl.selection``).
3. **Held-out test, once**: the defaults and the chosen set on ``--test-maze`` × ``--test-seeds``,
   medians with 95 % bootstrap intervals and the paired difference (``baselines.rl.evaluate``).

Validation and test runs are ``grade`` campaigns (``DIR/validation/*.jsonl``, ``DIR/test/*.jsonl``)
resumed by the same command. It prints the winning values as the environment and command line to run.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ciberrato_gym.errors import EXIT_INTERRUPTED, EXIT_USAGE
from ciberrato_gym.grade import AgentSpec, Episode, episode_for
from ciberrato_gym.grade.agent import fill
from ciberrato_gym.grade.campaign import run_campaign
from ciberrato_gym.grade.cli import add_agent_arguments, agent_from_args, check_agent_arguments, split_command
from ciberrato_gym.grade.episode import resolve_labs
from ciberrato_gym.mazesets import short_name

from .agent_evaluator import AgentEvaluator, graded, values_of
from .distributed import JOURNAL_PREFIX, make_storage, spent
from .evaluate import markdown, summarise
from .evaluator import EpisodeSpec
from .param_space import defaults, load_space
from .racing import RaceConfig, race, race_episodes
from .selection import RULES, choose, validation_row

PROG = "ciberrato-gym tune-agent"
DESCRIPTION = "Tune your own agent's parameters: racing on common episodes, validation, a held-out test."
DEFAULT_LABEL = "default"  # the space's defaults (the hand set)
FIRST_TEST_SEED = 0  # as baselines.rl.evaluate: seeds 0, 1, … on every held-out maze


class _Parser(argparse.ArgumentParser):
    """Bad flags end in one line (and exit 2), as every other bad input of the command line."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {message} ({PROG} --help)", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description=DESCRIPTION, allow_abbrev=False,
                 usage="%(prog)s --space TOML --out DIR [options] -- COMMAND [ARGS...]")  # fmt: skip
    race = ap.add_argument_group("the race")
    race.add_argument("--space", type=Path, required=True, help="search space: a TOML file of [[param]] tables")
    race.add_argument("--maze", default="train", help="training mazes, as grade's --maze (default train)")
    race.add_argument("--budget", type=int, default=500, help="race episodes in all, pruned ones too (default 500)")
    race.add_argument("--episodes", type=int, default=9, help="episodes of a complete candidate (default 9)")
    race.add_argument("--seed", type=int, default=0, help="draws the episodes and seeds TPE (default 0)")
    race.add_argument("--jobs", type=int, default=2, help="runs at once on this machine (default 2)")
    race.add_argument("--storage", help="postgresql://…, sqlite:///F or journal:///F (default DIR/optuna.log)")
    race.add_argument("--study", default="tune-agent", help="optuna study name (default tune-agent)")
    race.add_argument("-o", "--out", type=Path, required=True, help="run folder (created)")
    race.add_argument("--race-only", action="store_true", help="only race (another machine of a shared study)")
    sel = ap.add_argument_group("validation and the held-out test")
    sel.add_argument("--finalists", type=int, default=3, help="best complete candidates validated (default 3)")
    sel.add_argument("--validation", type=int, default=20, help="validation episodes per candidate (default 20)")
    sel.add_argument(
        "--choose",
        choices=RULES,
        default="median",
        help="selection rule: lowest validation median (default), or worst: lowest worst-family "
        "median ratio to the defaults (families: the labs' folders, e.g. --maze gen:classic:0-9,gen:rooms:0-9)",
    )
    sel.add_argument("--test-maze", default="test", help="held-out mazes, as grade's --maze (default test)")
    sel.add_argument("--test-seeds", type=int, default=3, help="seeds per held-out maze (default 3)")
    runs = ap.add_argument_group("the runs and the agent (as grade's flags)")
    runs.add_argument("--param", type=Path, help="config for every maze (default: the challenge's official one)")
    runs.add_argument("--grid", type=Path, help="grid for every maze (default: each lab's own)")
    runs.add_argument("--scoring", type=int, choices=range(8), help="scoring mode (default: the challenge's)")
    runs.add_argument("--pos", type=int, default=1, help="the robot's grid slot, the agent's -p (default 1)")
    add_agent_arguments(runs, name="tune", tail=5)
    runs.add_argument("--no-progress", action="store_true", help="no progress bars")
    return ap


def _check(args: argparse.Namespace) -> None:
    positive = {"--budget": args.budget, "--episodes": args.episodes, "--jobs": args.jobs, "--pos": args.pos,
                "--validation": args.validation, "--test-seeds": args.test_seeds}  # fmt: skip
    for flag, value in positive.items():
        if value < 1:
            raise ValueError(f"{flag} {value}: must be at least 1")
    if args.finalists < 0:
        raise ValueError(f"--finalists {args.finalists}: cannot be negative")
    check_agent_arguments(args)
    if not args.space.is_file():
        raise ValueError(f"--space {args.space}: no such file")
    if args.out.exists() and not args.out.is_dir():
        raise ValueError(f"--out {args.out}: exists and is not a folder")
    if not args.out.parent.is_dir():
        raise ValueError(f"--out {args.out}: the folder {args.out.parent} does not exist")
    if args.storage and not args.storage.startswith((JOURNAL_PREFIX, "sqlite:///", "postgresql")):
        raise ValueError(
            f"--storage {args.storage.split('@')[-1]}: expected postgresql://…, sqlite:///F or journal:///F"
        )


def _config(args: argparse.Namespace) -> str | None:
    return str(args.param.resolve()) if args.param is not None else None


def fresh_episodes(seed: int, mazes: list[str], n: int) -> list[tuple[str, int]]:
    """``n`` validation (maze, seed) pairs on the race's mazes, from a stream of seeds the race does not use."""
    rng = np.random.default_rng([seed, 15])  # racing draws with [seed, 14]
    picks = [mazes[int(i)] for i in rng.permutation(len(mazes))]
    picks = (picks * (n // len(picks) + 1))[:n]
    return [(m, int(s)) for m, s in zip(picks, rng.integers(2**31, size=n))]


def race_config(args: argparse.Namespace, agent: AgentSpec) -> RaceConfig:
    space = load_space(args.space)
    for name in sorted({p.name for p in space} & set(agent.env)):
        raise ValueError(f"--env {name}: also a parameter of {args.space}")
    train = [str(p) for p in resolve_labs(args.maze)]
    grid = str(args.grid.resolve()) if args.grid is not None else None
    episode_for(train[0], 0, args.pos, grid, _config(args), args.scoring)  # every flag checked before a run
    evaluator = AgentEvaluator(agent, space, args.pos, grid, args.scoring)
    specs = tuple(EpisodeSpec(m, s, _config(args)) for m, s in race_episodes(args.seed, train, args.episodes))
    storage = args.storage or f"{JOURNAL_PREFIX}{(args.out / 'optuna.log').resolve()}"
    first = defaults(space)
    notes = (("agent", list(agent.command)), ("space", str(args.space)), ("maze", args.maze))
    return RaceConfig(args.out, args.budget, args.seed, args.jobs, specs, storage, args.study, evaluator, space,
                      (first,) if first else (), notes=notes)  # fmt: skip


def finalists(cfg: RaceConfig, k: int) -> list[tuple[str, dict[str, Any]]]:
    """(label, params): the defaults (if the space has them), then the ``k`` best complete candidates."""
    import optuna
    from optuna.trial import TrialState

    study = optuna.load_study(study_name=cfg.study, storage=make_storage(cfg.storage))
    done = sorted((t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))),
                  key=lambda t: (t.value, t.number))  # fmt: skip
    chosen: list[tuple[str, dict[str, Any]]] = [(DEFAULT_LABEL, dict(cfg.starts[0]))] if cfg.starts else []
    for t in done:
        if len(chosen) >= k + bool(cfg.starts):
            break
        if all(values_of(t.params, cfg.space) != values_of(p, cfg.space) for _, p in chosen):
            chosen.append((f"trial-{t.number}", dict(t.params)))
    return chosen


def campaign(agent: AgentSpec, plan: list[Episode], out: Path, jobs: int, values: dict[str, str],
             progress: bool) -> list[dict[str, Any]] | int:  # fmt: skip
    """The runs of one parameter set (resumed from ``out``); the exit status if it was interrupted."""
    out.parent.mkdir(parents=True, exist_ok=True)
    outcome = run_campaign(agent, plan, out, jobs, resume=True, values=values, progress=progress)
    if outcome.interrupted:
        print(f"\ntune-agent: interrupted ({outcome.interrupted}); {len(outcome.records)} runs are kept in {out}; "
              "continue with the same command", file=sys.stderr)  # fmt: skip
        return outcome.exit_status
    return [graded(r) for r in outcome.records]


def family_of(record: dict[str, Any]) -> str:
    """A run's maze family for the ``worst`` rule: its lab's folder (``gen:FAMILY:…`` sets are one folder each)."""
    return Path(record["lab"]).parent.name


def plan_of(pairs: list[tuple[str, int]], args: argparse.Namespace) -> list[Episode]:
    grid = str(args.grid.resolve()) if args.grid is not None else None
    return [episode_for(m, s, args.pos, grid, _config(args), args.scoring) for m, s in pairs]


def command_lines(agent: AgentSpec, values: dict[str, str], args: argparse.Namespace) -> list[str]:
    """How to run the winning values: the environment and command, and the grade command of it."""
    env = " ".join(f"{k}={shlex.quote(v)}" for k, v in values.items())
    command = shlex.join(fill(part, values) for part in agent.command)
    flags = " ".join(f"--env {k}={shlex.quote(v)}" for k, v in values.items())
    return [f"  {env} {command}", f"  ciberrato-gym grade --maze {shlex.quote(args.test_maze)} {flags} -- {command}"]


def interrupted_race(cfg: RaceConfig) -> int:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.load_study(study_name=cfg.study, storage=make_storage(cfg.storage))
        kept = f"{spent(study)[0]} of {cfg.budget} race episodes are kept in the study"
    except Exception:  # the study may not exist yet (Ctrl-C while it was being created)
        kept = "nothing was lost"
    print(f"\ntune-agent: interrupted; {kept}; continue with the same command", file=sys.stderr)
    return EXIT_INTERRUPTED


def main(argv: list[str] | None = None) -> int:
    own, command = split_command(list(sys.argv[1:] if argv is None else argv))
    args = build_parser().parse_args(own)
    _check(args)
    agent = agent_from_args(args, command)
    cfg = race_config(args, agent)
    try:
        s = race(cfg)
    except KeyboardInterrupt:
        return interrupted_race(cfg)
    print(f"race: {s['episodes_spent']} episodes, trials {s['trials']}, {s['wall_s']:.0f} s; best trial "
          f"{s['trial']}: mean cost {s['mean_cost']:.1f} (defaults {s['hand_mean_cost']})")  # fmt: skip
    if args.race_only:
        return 0
    return select_and_test(args, agent, cfg)


def select_and_test(args: argparse.Namespace, agent: AgentSpec, cfg: RaceConfig) -> int:
    train = [str(p) for p in resolve_labs(args.maze)]
    val_plan = plan_of(fresh_episodes(args.seed, train, args.validation), args)
    rows = []
    for label, params in finalists(cfg, args.finalists):
        got = campaign(agent, val_plan, args.out / "validation" / f"{label}.jsonl", args.jobs,
                       values_of(params, cfg.space), not args.no_progress)  # fmt: skip
        if isinstance(got, int):
            return got
        rows.append(validation_row(label, params, got, family_of))
    for r in rows:
        print(
            f"validation {r['label']}: median {r['median_cycles']:.0f} cycles, {r['perfect']}/{r['episodes']} perfect"
        )
    best = choose(rows, args.choose)
    test_plan = plan_of([(str(m), FIRST_TEST_SEED + k) for m in resolve_labs(args.test_maze)
                         for k in range(args.test_seeds)], args)  # fmt: skip
    sets = [r for r in rows if r["label"] == DEFAULT_LABEL and r is not best] + [best]
    by_label = {}
    for r in sets:
        got = campaign(agent, test_plan, args.out / "test" / f"{r['label']}.jsonl", args.jobs,
                       values_of(r["params"], cfg.space), not args.no_progress)  # fmt: skip
        if isinstance(got, int):
            return got
        by_label[r["label"]] = got
    report = heldout(args, by_label, {r["label"]: values_of(r["params"], cfg.space) for r in sets})
    table = markdown(report)
    result = {"validation": rows, "chosen": best["label"], "values": values_of(best["params"], cfg.space),
              "heldout": report}  # fmt: skip
    (args.out / "result.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    (args.out / "heldout.md").write_text(table, encoding="utf-8")
    print(f"\nheld-out ({args.test_maze}, {len(test_plan)} runs per set):\n{table}")
    print(f"chosen on validation: {best['label']}; run it:")
    print("\n".join(command_lines(agent, values_of(best["params"], cfg.space), args)))
    return 0


def heldout(args: argparse.Namespace, by_label: dict[str, list[dict[str, Any]]],
            values: dict[str, dict[str, str]]) -> dict[str, Any]:  # fmt: skip
    """The held-out statistics of every set (``baselines.rl.evaluate``'s), paired with the first set's runs;
    per maze family too when the held-out mazes hold several (their labs' folders)."""
    labels = list(by_label)
    reference = by_label[labels[0]]
    rows = [{"gains_label": label, "group": args.test_maze, "gains": values[label],
             **summarise(by_label[label], reference)} for label in labels]  # fmt: skip
    families = list(dict.fromkeys(family_of(r) for r in reference))
    if len(families) > 1:  # and one row per maze family: a set is judged on every kind of maze (issue 21)
        rows += [{"gains_label": label, "group": family, "gains": values[label],
                  **summarise([r for r in by_label[label] if family_of(r) == family],
                              [r for r in reference if family_of(r) == family])}
                 for label in labels for family in families]  # fmt: skip
    per_run = {
        label: {f"{short_name(r['lab'])} s{r['seed']}": r["cycles"] for r in rs} for label, rs in by_label.items()
    }
    return {"split": args.test_maze, "seeds": args.test_seeds, "first_seed": FIRST_TEST_SEED, "rows": rows,
            "per_run_cycles": per_run}  # fmt: skip


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
