"""The racing protocol: the perfection cost, common training episodes, and an episode budget kept exactly.

The README's bar for a tuned set is 100 % finished at the start, the full map score, path score 1
and no collision on every held-out episode (C4, spec §8), so any other episode must cost more
than any perfect one. The budget test runs three worker processes with successive halving over
a cheap 4-step objective on a journal file: the steps of all trials together are the budget.

Ctrl-C on a race (SIGINT to its process group, as a terminal sends it) must print one line, exit
130, leave no worker and no RUNNING trial, and the same command must then finish the budget
(issue 24). What is raced is pluggable (issue 21): an evaluator that is no simulator, with a
search space read from TOML, is raced like the classical agent.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from interrupt import interrupted

from baselines.rl.episodes import training_mazes
from baselines.rl.evaluator import IMPERFECT_COST, episode_cost
from baselines.rl.racing import race_episodes

ROOT = Path(__file__).resolve().parents[2]
PERFECT = {"finished": True, "finished_at_start": True, "cycles": 2400, "collisions": 0,
           "map_score": 3150.0, "map_max": 3150.0, "path_score": 1.0}  # fmt: skip


def test_a_perfect_episode_costs_its_cycles() -> None:
    assert episode_cost(PERFECT) == 2400


@pytest.mark.parametrize(
    "flaw",
    [{"finished_at_start": False}, {"collisions": 1}, {"map_score": 3140.0}, {"path_score": 0.99}],
)
def test_every_imperfection_costs_more_than_any_perfect_run(flaw: dict) -> None:
    # the slowest perfect run takes the whole SimTime of C4 (5000 cycles)
    cost = episode_cost({**PERFECT, **flaw})
    assert 2400 + IMPERFECT_COST < cost <= 2400 + 2 * IMPERFECT_COST
    assert cost > episode_cost({**PERFECT, "cycles": 5000})


def test_a_worse_failure_costs_more_than_a_lesser_one() -> None:
    # the same cycles: one collision < ten collisions < ten collisions and half the map < no run at all
    one = {**PERFECT, "collisions": 1}
    ten = {**PERFECT, "collisions": 10}
    half = {**ten, "map_score": 1575.0}
    nothing = {**PERFECT, "finished_at_start": False, "map_score": 0.0, "path_score": 0.0, "collisions": 0}
    assert episode_cost(one) < episode_cost(ten) < episode_cost(half)
    assert episode_cost(one) < episode_cost(nothing) <= 2400 + 2 * IMPERFECT_COST


def test_race_episodes_are_fixed_by_the_seed_and_spread_over_training_mazes() -> None:
    train, test = training_mazes("train"), set(training_mazes("test"))
    episodes = race_episodes(7, train, 9)
    assert episodes == race_episodes(7, train, 9) != race_episodes(8, train, 9)
    assert len({m for m, _ in episodes}) == 9 and {m for m, _ in episodes} <= set(train)
    assert not {m for m, _ in episodes} & test


@pytest.mark.parametrize(("flag", "kind"), [([], "TPESampler"), (["--sampler", "random"], "RandomSampler")])
def test_the_sampler_flag_picks_what_proposes_the_candidates(tmp_path: Path, flag: list, kind: str) -> None:
    from baselines.rl.racing import _sampler, parse_args

    cfg = parse_args(["--out", str(tmp_path), "--budget", "9", *flag])
    assert type(_sampler(cfg, 0)).__name__ == kind
    assert cfg.sampler == ("random" if flag else "tpe")


WORKER = """
import os, sys
import optuna
from optuna.distributions import FloatDistribution
from baselines.rl.distributed import BudgetLock, Worker, make_storage

url, budget, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
optuna.logging.set_verbosity(optuna.logging.WARNING)
study = optuna.load_study(study_name="race", storage=make_storage(url),
                          sampler=optuna.samplers.RandomSampler(seed=seed),
                          pruner=optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=3))
step = lambda params, k: (params["x"] - 0.3) ** 2 + 0.01 * k
Worker(study, BudgetLock(url, "race"), budget, 4, step, {"x": FloatDistribution(-1, 1)}).run()
"""


def test_three_racing_workers_spend_exactly_the_episode_budget(tmp_path: Path) -> None:
    import optuna
    from optuna.trial import TrialState

    from baselines.rl.distributed import make_storage, spent

    url, budget = f"journal://{tmp_path / 'race.log'}", 41
    optuna.create_study(study_name="race", storage=make_storage(url), direction="minimize")
    script = tmp_path / "worker.py"
    script.write_text(WORKER)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = [subprocess.Popen([sys.executable, str(script), url, str(budget), str(w)], cwd=ROOT, env=env)
             for w in range(3)]  # fmt: skip
    assert [p.wait(timeout=300) for p in procs] == [0, 0, 0]
    study = optuna.load_study(study_name="race", storage=make_storage(url))
    trials = study.get_trials()
    assert spent(study) == (budget, 0)
    assert sum(len(t.intermediate_values) for t in trials) == budget
    states = {t.state for t in trials}
    assert TrialState.PRUNED in states and TrialState.COMPLETE in states and TrialState.FAIL not in states
    assert all(len(t.intermediate_values) == 4 for t in trials if t.state == TrialState.COMPLETE)


def _live_in_group(pgid: int) -> list[str]:
    """The processes of a process group that still run (zombies excluded: whoever reaps them)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(stat.parent.name)
    return found


def test_ctrl_c_stops_racing_with_one_line_and_the_same_command_finishes_the_budget(tmp_path: Path) -> None:
    import json

    from baselines.rl.episodes import write_config

    out, budget, short = tmp_path / "race", 6, write_config(tmp_path / "short.xml", 400)  # quick (imperfect) episodes
    cmd = [sys.executable, "-m", "baselines.rl.racing", "--budget", str(budget), "--episodes", "2",
           "--jobs", "2", "--out", str(out), "--param", short]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    episodes = out / "episodes.jsonl"
    code, err, group = interrupted(cmd, ROOT, env, lambda: episodes.exists() and bool(episodes.read_text().strip()), 180)
    assert code == 130
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("racing: interrupted;") and "--out" in lines[0], err
    deadline = time.monotonic() + 5  # the spawn context's helper ends when it sees the main process gone
    while _live_in_group(group) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _live_in_group(group), "a worker outlived the interrupted run"
    import optuna
    from optuna.trial import TrialState

    from baselines.rl.distributed import OWNER, make_storage, owner_gone

    study = optuna.load_study(study_name="ciberrato-racing", storage=make_storage(f"journal://{out / 'optuna.log'}"))
    # A stop that lands inside the storage's own write can leave its trial RUNNING; then with no
    # owner or one that is gone, which the rerun fails (distributed.fail_stale).
    running = study.get_trials(states=(TrialState.RUNNING,))
    left = [t for t in running if OWNER in t.user_attrs and not owner_gone(t.user_attrs[OWNER])]
    assert not left, "the stopped workers left trials running with a live owner"
    rerun = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    best = json.loads((out / "best.json").read_text())
    assert best["episodes_spent"] == budget
    # The hand set, queued first, ran again after the interruption. Whether it then completes or
    # is pruned depends on the tie between these short (all imperfect, equal-cost) episodes.
    trials = optuna.load_study(study_name="ciberrato-racing", storage=make_storage(f"journal://{out / 'optuna.log'}")).trials
    hand = trials[0].params
    ran = [t for t in trials if t.params == hand and t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    assert ran, "the hand set was not evaluated again after the interruption"


class QuadraticAgent:
    """An evaluator that is no simulator: the cost of an episode is a known function of the params."""

    def evaluate(self, params: dict, episode, *, slot: int = 0):
        from baselines.rl.evaluator import EpisodeResult

        cost = 100 * (params["x"] - 0.3) ** 2 + params["n"] + episode.seed % 3
        return EpisodeResult(cost, cost < 2, {"maze": episode.maze, "seed": episode.seed, "cost": cost})

    def summary(self, params: dict) -> dict:
        return {"gains": dict(params)}


def test_racing_takes_any_evaluator_and_a_toml_search_space(tmp_path: Path) -> None:
    import csv
    import json

    from baselines.rl.evaluator import EpisodeSpec
    from baselines.rl.param_space import defaults, load_space
    from baselines.rl.racing import RaceConfig, race

    (tmp_path / "space.toml").write_text(
        '[[param]]\nname = "x"\nlow = 0\nhigh = 1\ndefault = 0.9\n'
        '[[param]]\nname = "n"\nlow = 1\nhigh = 4\ninteger = true\ndefault = 4\n',
        encoding="utf-8",
    )
    space = load_space(tmp_path / "space.toml")
    episodes = tuple(EpisodeSpec(f"maze-{k}", seed) for k, seed in enumerate((3, 4, 5)))
    out, budget = tmp_path / "race", 30
    cfg = RaceConfig(out, budget, 0, 2, episodes, f"journal://{out / 'optuna.log'}", "agent", QuadraticAgent(), space,
                     (defaults(space),), sampler="random")  # fmt: skip
    summary = race(cfg)
    assert summary["episodes_spent"] == budget and set(summary["gains"]) == {"x", "n"}
    assert summary["hand_mean_cost"] == pytest.approx(100 * 0.6**2 + 4 + 1)  # the defaults: seeds 3, 4, 5 → 0, 1, 2
    assert summary["mean_cost"] <= summary["hand_mean_cost"]
    lines = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(lines) == budget and lines[0]["params"] == {"x": 0.9, "n": 4} and lines[0]["maze"] == "maze-0"
    assert all(isinstance(line["params"]["n"], int) and 1 <= line["params"]["n"] <= 4 for line in lines)
    with (out / "trials.csv").open() as f:
        assert next(csv.reader(f))[4:] == ["x", "n"]
