"""One tuning run per ``--out`` (issue 12): no relabelled results, ``--resume``, Ctrl-C, the reward explained,
and a log line torn by a stopped write (issue 24): removed or skipped, named once, the run resumed."""

from __future__ import annotations

import json
import os
import re
import shlex
import sys
from pathlib import Path

import pytest
from interrupt import interrupted

from baselines.rl import tune
from baselines.rl.episodes import write_config
from baselines.rl.log import RunLog, read_jsonl
from ciberrato_gym.mazegen import benchmark_set

ROOT = Path(__file__).resolve().parents[2]
MAZE = str(benchmark_set("train")[0])


@pytest.fixture(scope="module")
def short_params(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A C4 config with 400-cycle episodes (they fail, but run the whole pipeline quickly)."""
    return write_config(tmp_path_factory.mktemp("cfg") / "short-config.xml", 400)


def args(out: Path, params: str, method: str = "random", budget: int = 2, seed: int = 1, *extra: str) -> list[str]:
    return [
        *("--method", method, "--budget", str(budget), "--jobs", "1", "--seed", str(seed)),
        *("--out", str(out), "--mazes", MAZE, "--param", params, *extra),
    ]


def best_method(out: Path) -> str:
    return json.loads((out / "best.json").read_text(encoding="utf-8"))["method"]


@pytest.mark.parametrize(
    ("change", "words"),
    [({"method": "cma"}, "method='random'"), ({"seed": 2}, "seed=1"), ({"budget": 4}, None)],
    ids=["method", "seed", "budget-only"],
)
def test_an_out_folder_holds_one_run(tmp_path: Path, short_params: str, change: dict, words: str | None) -> None:
    out = tmp_path / "run"
    assert tune.main(args(out, short_params)) == 0
    if words is None:  # a larger budget extends the same run
        assert tune.main(args(out, short_params, **change)) == 0
        assert len(RunLog(out, "random").records()) == 4
        return
    with pytest.raises(ValueError, match=words) as err:
        tune.main(args(out, short_params, **change))
    assert "--resume" in str(err.value) and str(out) in str(err.value)
    assert best_method(out) == "random" and len(RunLog(out, "random").records()) == 2  # nothing relabelled


def test_resume_continues_the_recorded_run_with_its_settings(tmp_path: Path, short_params: str) -> None:
    out = tmp_path / "run"
    assert tune.main(args(out, short_params)) == 0
    assert tune.main(["--resume", "--out", str(out), "--budget", "3", "--jobs", "1"]) == 0
    records = RunLog(out, "random").records()
    assert [r["index"] for r in records] == [0, 1, 2] and best_method(out) == "random"
    cfg = tune.parse_args(["--resume", "--out", str(out)])
    assert (cfg.method, cfg.seed, cfg.params, cfg.mazes) == ("random", 1, short_params, (MAZE,))
    with pytest.raises(ValueError, match="method"):
        tune.parse_args(["--resume", "--out", str(out), "--method", "cma"])


def test_resume_without_a_run_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no run to resume"):
        tune.parse_args(["--resume", "--out", str(tmp_path / "empty")])


def test_a_folder_of_an_older_version_is_protected_too(tmp_path: Path, short_params: str) -> None:
    out = tmp_path / "run"
    assert tune.main(args(out, short_params)) == 0
    (out / tune.RUN_FILE).unlink()  # as written before run.json existed
    with pytest.raises(ValueError, match="method='random'"):
        tune.main(args(out, short_params, method="cma"))


def test_the_best_reward_is_explained_in_cycles(tmp_path: Path, short_params: str, capsys) -> None:
    assert tune.main(args(tmp_path / "run", short_params)) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("best reward"))
    # the mean episode length, at most the short config's SimTime (the agent knows it and may end sooner)
    cycles = re.search(r"mean (\d+) cycles", line)
    assert "−cycles/1000" in line and cycles is not None and 0 < int(cycles.group(1)) <= 400


def test_ctrl_c_prints_how_to_resume_and_keeps_the_logged_evaluations(tmp_path: Path, short_params: str) -> None:
    out = tmp_path / "run"
    command = [sys.executable, "-m", "baselines.rl.tune", *args(out, short_params, budget=400)]
    command[command.index("--jobs") + 1] = "2"
    log = out / "evaluations.jsonl"
    logged: list[int] = []

    def ready() -> bool:  # two evaluations logged: note how many, then interrupt
        if log.exists() and log.read_text(encoding="utf-8").count("\n") >= 2:
            logged.append(len(RunLog(out, "random").records()))
            return True
        return False

    code, err, _ = interrupted(command, ROOT, {**os.environ, "PYTHONPATH": str(ROOT)}, ready, 120)
    assert code == 130 and "Traceback" not in err, err
    message = [line for line in err.splitlines() if "resume with:" in line]
    assert len(message) == 1
    assert len(RunLog(out, "random").records()) >= logged[0] >= 2
    resume = shlex.split(message[0].split("resume with: ")[1])
    assert resume[:3] == ["python", "-m", "baselines.rl.tune"]
    cfg = tune.parse_args(resume[3:])
    assert (cfg.method, cfg.seed, cfg.out, cfg.budget) == ("random", 1, out, 400)


def test_a_torn_last_line_is_removed_saying_which_and_the_run_resumes(tmp_path: Path, short_params: str, capsys) -> None:
    out = tmp_path / "run"
    assert tune.main(args(out, short_params)) == 0
    log = out / "evaluations.jsonl"
    first, second = log.read_text(encoding="utf-8").splitlines()
    log.write_text(first + "\n" + second[: len(second) // 2], encoding="utf-8")  # the write of line 2 stopped
    capsys.readouterr()
    assert tune.main(["--resume", "--out", str(out), "--budget", "3", "--jobs", "1"]) == 0
    err = capsys.readouterr().err
    assert err.count("warning:") == 1 and f"{log} line 2 was cut off" in err and "Traceback" not in err, err
    assert [r["index"] for r in RunLog(out, "random").records()] == [0, 1, 2]  # index 1 evaluated again
    assert all(json.loads(line) for line in log.read_text(encoding="utf-8").splitlines())


def test_a_damaged_line_is_skipped_with_one_warning_naming_file_and_line(tmp_path: Path, capsys) -> None:
    log = tmp_path / "evaluations.jsonl"
    log.write_text('{"index": 0}\n{"index": 1, "gai\n[1, 2]\n{"index": 2}\n', encoding="utf-8")
    assert read_jsonl(log) == read_jsonl(log) == [{"index": 0}, {"index": 2}]
    err = capsys.readouterr().err.splitlines()
    assert err == [f"warning: {log} line 2: not a JSON record (a damaged line?); skipped",
                   f"warning: {log} line 3: not a JSON record (a damaged line?); skipped"]  # fmt: skip
