"""The tuning CLIs end to end on tiny budgets: every method, resuming, a shared optuna study, evaluate."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("optuna")
pytest.importorskip("cma")

from baselines.rl import evaluate, tune  # noqa: E402
from baselines.rl.episodes import write_config  # noqa: E402
from baselines.rl.gains import GAIN_NAMES, HAND  # noqa: E402
from baselines.rl.log import RunLog  # noqa: E402
from ciberrato_gym.mazegen import benchmark_set  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MAZES = [str(p) for p in benchmark_set("train")[:2]]


@pytest.fixture(scope="module")
def short_params(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A C4 config with 400-cycle episodes (they fail, but run the whole pipeline quickly)."""
    return write_config(tmp_path_factory.mktemp("cfg") / "short-config.xml", 400)


def tune_args(
    method: str, out: Path, budget: int, params: str, *extra: str, workers: int = 1, maze: str = MAZES[0]
) -> list[str]:
    return [
        *("--method", method, "--budget", str(budget), "--jobs", str(workers), "--seed", "1"),
        *("--out", str(out), "--mazes", maze, "--param", params, *extra),
    ]


def indices(out: Path) -> list[int]:
    lines = (out / "evaluations.jsonl").read_text(encoding="utf-8").splitlines()
    return [json.loads(line)["index"] for line in lines if line.strip()]


@pytest.mark.parametrize("method", tune.METHODS)
def test_every_method_runs_a_tiny_budget_with_two_workers(method: str, tmp_path: Path, short_params: str) -> None:
    out = tmp_path / method
    assert tune.main(tune_args(method, out, 4, short_params, workers=2)) == 0
    records = RunLog(out, method).records()
    assert len(records) == 4 and sorted(indices(out)) == [0, 1, 2, 3]
    assert all(set(r["gains"]) == set(GAIN_NAMES) and len(r["episodes"]) == 1 for r in records)
    best = json.loads((out / "best.json").read_text(encoding="utf-8"))
    assert best["reward"] == max(r["reward"] for r in records)
    assert best["episodes"] == 4 and best["budget"] == 4
    for name in ("evaluations.csv", "best_so_far.png"):
        assert (out / name).stat().st_size > 0
    if method in ("random", "cma", "optuna"):
        assert records[0]["gains"] == {n: getattr(HAND, n) for n in GAIN_NAMES}  # the hand gains come first


@pytest.mark.parametrize("method", tune.METHODS)
def test_rerunning_with_a_larger_budget_resumes(method: str, tmp_path: Path, short_params: str) -> None:
    out = tmp_path / method
    assert tune.main(tune_args(method, out, 3, short_params)) == 0
    first = RunLog(out, method).records()
    assert tune.main(tune_args(method, out, 5, short_params)) == 0
    assert sorted(indices(out)) == [0, 1, 2, 3, 4]  # five lines, no index twice
    assert RunLog(out, method).records()[:3] == first  # the first three were not redone
    assert tune.main(tune_args(method, out, 5, short_params)) == 0  # at the budget: nothing more
    assert len(indices(out)) == 5


def test_common_episodes_are_the_same_for_every_evaluation(tmp_path: Path, short_params: str) -> None:
    out = tmp_path / "random"
    folder = str(Path(MAZES[0]).parent)  # all generated mazes
    assert tune.main(tune_args("random", out, 6, short_params, "--episodes-per-eval", "2", maze=folder)) == 0
    runs = [[(e["maze"], e["seed"]) for e in r["episodes"]] for r in RunLog(out, "random").records()]
    assert len(runs) == 3 and runs[0] == runs[1] == runs[2]
    fresh = tmp_path / "fresh"
    args = ("--episodes-per-eval", "2", "--no-common-episodes")
    assert tune.main(tune_args("random", fresh, 6, short_params, *args, maze=folder)) == 0
    runs = [[(e["maze"], e["seed"]) for e in r["episodes"]] for r in RunLog(fresh, "random").records()]
    assert runs[0] != runs[1]


def study_workers(url: str) -> tuple[int, set[str]]:
    import optuna

    from baselines.rl.optuna_tpe import make_storage

    study = optuna.load_study(study_name="ciberrato-gains", storage=make_storage(url))
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    return len(complete), {t.user_attrs["worker"] for t in complete}


def test_optuna_workers_share_one_journal_study(tmp_path: Path) -> None:
    # Full-length episodes (about 0.5 s) so the second worker is up before the budget is used.
    url = f"journal://{tmp_path / 'study.log'}"
    out = tmp_path / "optuna"
    cmd = [sys.executable, "-m", "baselines.rl.tune", "--method", "optuna", "--budget", "12", "--jobs", "2"]
    subprocess.run([*cmd, "--out", str(out), "--mazes", MAZES[0], "--storage", url], cwd=ROOT, check=True)
    n, workers = study_workers(url)
    assert n == 12 and len(workers) == 2  # both processes' trials are in the one study
    assert sorted(indices(out)) == list(range(12))


def test_two_runs_on_one_sqlite_study_stop_at_the_shared_budget(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'study.db'}"
    import optuna

    optuna.create_study(study_name="ciberrato-gains", storage=url, direction="maximize")  # both runs load it
    cmd = [sys.executable, "-m", "baselines.rl.tune", "--method", "optuna", "--budget", "8", "--jobs", "1"]
    runs = [
        subprocess.Popen([*cmd, "--out", str(tmp_path / f"m{k}"), "--mazes", MAZES[1], "--storage", url], cwd=ROOT)
        for k in range(2)
    ]
    assert [p.wait(timeout=120) for p in runs] == [0, 0]
    n, workers = study_workers(url)
    assert n == 8 and len(workers) == 2
    # Each machine's log has its own trials plus the other's that had finished when it stopped.
    assert set(indices(tmp_path / "m0")) | set(indices(tmp_path / "m1")) == set(range(8))


def test_evaluate_compares_gain_sets_on_the_same_episodes(tmp_path: Path, short_params: str) -> None:
    out = tmp_path / "random"
    assert tune.main(tune_args("random", out, 2, short_params)) == 0
    report = evaluate.evaluate(
        [evaluate.load_gains("hand"), evaluate.load_gains(str(out)), evaluate.load_gains('tiny={"kp": 0.2}')],
        "test",
        seeds=1,
        first_seed=0,
        jobs=2,
        mazes={"test": [str(benchmark_set("test")[0])]},
    )
    rows = {r["gains_label"]: r for r in report["rows"]}
    assert set(rows) == {"hand", "random", "tiny"}
    assert rows["hand"]["delta_cycles_mean"] == 0.0 and rows["hand"]["episodes"] == 1
    assert "| tiny | test | 1 |" in evaluate.markdown(report)


def test_a_rerun_fails_the_trials_its_stopped_run_left_running(tmp_path: Path, short_params: str) -> None:
    import optuna

    from baselines.rl.optuna_tpe import make_storage, prepare_study, run_id

    out = tmp_path / "optuna"
    cfg = tune.parse_args(tune_args("optuna", out, 3, short_params))
    prepare_study(cfg)
    study = optuna.load_study(study_name=cfg.study, storage=make_storage(f"journal://{out / 'optuna.log'}"))
    stale, other = study.ask(), study.ask()  # a killed run's trial, and a trial of another machine
    stale.set_user_attr("run", run_id(cfg))
    other.set_user_attr("run", "elsewhere:/out")
    prepare_study(cfg)
    states = {t.number: t.state for t in study.get_trials(deepcopy=False)}
    assert states[stale.number] == optuna.trial.TrialState.FAIL
    assert states[other.number] == optuna.trial.TrialState.RUNNING
