"""``ciberrato-gym grade`` (issue 21): an agent command run against sync servers, graded, recorded.

The agents are the project's own test agents (tests/agents/, speaking spec §9 through
tests/clients/croblink_like.py): ``oracle`` is perfect by construction (it finishes at once in its
start cell and hands in the reference map and the best tour, §8.3–8.4), ``wander`` drives and
finishes away from the start, ``crash`` dies, ``hang`` sleeps for ever and ignores SIGTERM.
Every run is bounded by its wall-time limit; no assertion is about time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ciberrato_gym.errors import EXIT_INTERRUPTED, EXIT_USAGE, guarded
from ciberrato_gym.grade import AgentSpec, episode_for, plan, run_episode
from ciberrato_gym.grade.campaign import run_campaign
from ciberrato_gym.grade.cli import main
from ciberrato_gym.grade.result import read
from ciberrato_gym.mazegen import benchmark_set

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "tests" / "agents"
LIMIT_S = 60.0  # every run's wall-time limit in these tests (the runs take well under a second)
SUBPROCESS_S = 120.0


def agent(name: str, *extra: str, **changes: object) -> AgentSpec:
    """A test agent started by the official contract (its arguments appended)."""
    fields: dict = {"label": name, "timeout_s": LIMIT_S, "exit_wait_s": 2.0, **changes}
    return AgentSpec((sys.executable, str(AGENTS / f"{name}.py"), *extra), **fields)


def agent_processes(marker: str) -> list[str]:
    """Command lines of running processes that mention ``marker`` (a test agent's path)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if marker in cmdline and str(os.getpid()) != entry.name:
            found.append(cmdline)
    return found


def no_agent_left(name: str, wait_s: float = 5.0) -> bool:
    end = time.monotonic() + wait_s
    while agent_processes(str(AGENTS / f"{name}.py")) and time.monotonic() < end:
        time.sleep(0.05)
    return not agent_processes(str(AGENTS / f"{name}.py"))


@pytest.fixture(scope="module")
def maze() -> Path:
    return benchmark_set("test")[0]


# --- one run ----------------------------------------------------------------------------------------


def test_a_perfect_agent_is_graded_perfect_with_the_official_scripts(maze: Path) -> None:
    result = run_episode(agent("oracle"), episode_for(maze, seed=0))
    assert result.status == "ok" and result.exit_code == 0
    assert result.finished and result.finished_at_start and result.collisions == 0
    assert result.map_submitted and result.map_score == result.map_max > 0  # the reference map itself (§8.4)
    assert result.path_submitted and result.path_score == 1.0  # the best tour (§8.3)
    assert result.perfect is True
    assert result.cycles <= result.sim_cycles  # the finish cycle, not the cycles served after it


def test_a_crashing_agent_is_recorded_with_its_exit_status_and_last_output(maze: Path) -> None:
    result = run_episode(agent("crash"), episode_for(maze, seed=0))
    assert result.status == "crash" and result.exit_code == 1 and not result.killed
    assert "crash agent: starting" in result.output_tail  # stdout
    assert "crash agent: about to fail" in result.output_tail  # stderr
    assert result.output_tail[-1] == "RuntimeError: the test agent crashed on purpose"
    assert not result.finished and result.perfect is False
    assert result.cycles == 5000  # not finished: SimTime of the C4 config, as a truncated episode
    assert not result.map_submitted and result.map_score == 0.0  # a missing file scores 0 (§8.4)


def test_an_agent_that_dies_before_registering_is_a_crash_without_a_robot(maze: Path) -> None:
    result = run_episode(agent("crash", env={"CRASH_EARLY": "1"}), episode_for(maze, seed=0))
    assert result.status == "crash" and result.exit_code == 1 and result.state is None


def test_a_hanging_agent_is_killed_at_the_limit_and_recorded(maze: Path) -> None:
    result = run_episode(agent("hang", timeout_s=2.0), episode_for(maze, seed=0))
    assert result.status == "timeout" and result.killed and result.exit_code is None
    assert result.output_tail[-1] == "hang agent: sleeping"
    assert not result.finished
    assert no_agent_left("hang")  # it ignores SIGTERM: its process group got SIGKILL


def test_an_agent_that_hangs_before_registering_is_killed_too(maze: Path) -> None:
    result = run_episode(agent("hang", env={"HANG_EARLY": "1"}, timeout_s=2.0), episode_for(maze, seed=0))
    assert result.status == "timeout" and result.killed and result.state is None
    assert no_agent_left("hang")


def test_missing_files_score_zero_and_are_reported_missing(maze: Path) -> None:
    result = run_episode(agent("wander", env={"WANDER_NO_FILES": "1", "WANDER_CYCLES": "50"}), episode_for(maze, 0))
    assert result.status == "ok" and result.finished
    assert result.map_submitted is False and result.path_submitted is False
    assert result.map_score == 0.0 and result.path_score == 0.0 and result.perfect is False


def test_an_agent_that_takes_a_port_gets_a_free_one_on_127_0_0_1(maze: Path) -> None:
    spec = agent("oracle", "-h", "{host}", "-p", "{pos}", "-f", "{out}", "--port", "{port}")
    result = run_episode(spec, episode_for(maze, seed=0))
    assert result.host == "127.0.0.1" and result.port != 6000 and result.perfect


def test_a_tuners_values_reach_the_agent_as_environment_and_placeholders(tmp_path: Path, maze: Path) -> None:
    """A copied working folder, the contract's arguments, and {NAME} placeholders of the trial values."""
    folder = tmp_path / "myagent"
    folder.mkdir()
    script = folder / "run.sh"
    oracle = AGENTS / "oracle.py"
    script.write_text(f'#!/bin/sh\necho "cwd $PWD gain $KP arg $1"\nshift\nexec {sys.executable} {oracle} "$@"\n')
    script.chmod(0o755)
    spec = AgentSpec(("./run.sh", "{KP}", "-p", "{pos}", "-h", "{host}", "-f", "{out}"), copy=str(folder),
                     timeout_s=LIMIT_S)  # fmt: skip
    keep = tmp_path / "kept"
    keep.mkdir()
    result = run_episode(spec, episode_for(maze, seed=3), {"KP": "0.35"}, keep=keep)
    run_dir = keep / f"{maze.stem}-s3-p1"
    assert result.perfect and result.values == {"KP": "0.35"}
    assert result.output_tail[0].endswith("/myagent gain 0.35 arg 0.35")  # ran inside its copy
    assert (run_dir / "myagent" / "run.sh").is_file() and (run_dir / "agent.log").is_file()
    assert (run_dir / "solution.map").is_file() and (run_dir / "solution.path").is_file()
    assert sorted(p.name for p in folder.iterdir()) == ["run.sh"]  # the original folder is untouched


# --- campaigns --------------------------------------------------------------------------------------


def test_two_runs_at_once_use_distinct_loopback_addresses(tmp_path: Path) -> None:
    out = tmp_path / "runs.jsonl"
    episodes = plan("test", episodes=1)[:2]
    outcome = run_campaign(agent("oracle", env={"AGENT_DELAY_S": "0.5"}), episodes, out, jobs=2, progress=False)
    records = read(out)
    assert outcome.ran == 2 and len(records) == 2
    assert {(r["lab"], r["seed"]) for r in records} == {(e.lab, e.seed) for e in episodes}
    hosts = {r["host"] for r in records}
    assert len(hosts) == 2 and all(h.startswith("127.0.0.") and h != "127.0.0.1" for h in hosts)
    assert all(r["port"] == 6000 and r["perfect"] for r in records)


def _grade_command(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "ciberrato_gym", "grade", "--maze", "test", "--episodes", "1", "--jobs", "1",
            "--out", str(out), "--no-progress", "--env", "AGENT_DELAY_S=0.6", *extra, "--", sys.executable,
            str(AGENTS / "oracle.py")]  # fmt: skip


@pytest.mark.parametrize(("stop", "said"), [(signal.SIGINT, "Ctrl-C"), (signal.SIGTERM, "SIGTERM")])
def test_an_interrupted_campaign_resumes_without_losing_or_repeating_a_run(tmp_path: Path, stop, said) -> None:
    out = tmp_path / "runs.jsonl"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # SIGINT as a terminal's Ctrl-C reaches it, whatever this process inherited (a shell's background
    # job, e.g. a CI script's `&`, ignores SIGINT, and Python then installs no KeyboardInterrupt).
    proc = subprocess.Popen(_grade_command(out), cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    try:
        end = time.monotonic() + SUBPROCESS_S
        while time.monotonic() < end and proc.poll() is None and not (out.exists() and out.read_text().count("\n")):
            time.sleep(0.05)
        proc.send_signal(stop)
        _, err = proc.communicate(timeout=SUBPROCESS_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    first = read(out)
    assert proc.returncode == 128 + stop  # as a shell reports it (EXIT_INTERRUPTED for Ctrl-C)
    assert stop != signal.SIGINT or proc.returncode == EXIT_INTERRUPTED
    assert err.strip().splitlines() == [err.strip()] and err.startswith(f"interrupted ({said})")
    assert 1 <= len(first) < 10
    assert no_agent_left("oracle")
    again = subprocess.run(_grade_command(out, "--resume"), cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=SUBPROCESS_S)  # fmt: skip
    assert again.returncode == 0, again.stderr
    records = read(out)
    keys = [(r["lab"], r["seed"]) for r in records]
    assert len(keys) == len(set(keys)) == 10  # every maze once: none lost, none repeated
    assert [(r["lab"], r["seed"]) for r in records[: len(first)]] == [(r["lab"], r["seed"]) for r in first]
    assert "10 runs: 10 ok" in again.stdout


def test_an_existing_results_file_is_not_mixed_without_resume(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "runs.jsonl"
    out.write_text('{"lab": "x", "seed": 0, "cycles": 1, "status": "ok"}\n')
    code = guarded(main, ["--out", str(out), "--", sys.executable, str(AGENTS / "oracle.py")])
    assert code == EXIT_USAGE
    assert capsys.readouterr().err.count("\n") == 1


def test_results_table(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    perfect_runs, wandering = tmp_path / "oracle.jsonl", tmp_path / "wander.jsonl"
    episodes = plan("test", episodes=2)[:4]  # two mazes x two seeds
    run_campaign(agent("oracle"), episodes, perfect_runs, jobs=2, progress=False)
    run_campaign(agent("wander", env={"WANDER_CYCLES": "30"}), episodes, wandering, jobs=2, progress=False)
    lines = perfect_runs.read_text().splitlines()
    assert len(lines) == 4 and all(json.loads(line)["agent"] == "oracle" for line in lines)
    # The --png plot needs matplotlib (an extra): tests/baselines/test_grade_plot.py.
    assert main(["--report", f"perfect={perfect_runs}", f"wanderer={wandering}"]) == 0
    text = capsys.readouterr().out
    assert "perfect: 4 runs: 4 ok" in text and "wanderer: 4 runs: 4 ok" in text
    rows = [line.split("|")[1:-1] for line in text.splitlines() if line.startswith(("| generated/", "| all"))]
    perfect_rows, wander_rows = rows[:3], rows[3:]
    assert [r[4].strip() for r in perfect_rows] == ["2", "2", "4"]  # perfect runs per maze and overall
    assert all(r[4].strip() == "0" and r[5].strip() == "-" for r in wander_rows)  # never home: no finish time


# --- bad input: one line, exit 2 --------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["--", "no-such-agent-program"],
        ["--jobs", "0", "--", sys.executable],
        ["--maze", "no-such-maze", "--", sys.executable],
        ["--env", "not a pair", "--", sys.executable],
        ["--copy", "/no/such/folder", "--", sys.executable],
        ["--png", "plot.txt", "--", sys.executable],
        ["--report", "/no/such/results.jsonl"],
        [],
    ],
    ids=["program", "jobs", "maze", "env", "copy", "png", "report", "no-command"],
)
def test_bad_input_is_one_line_and_exit_2(argv: list[str], tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert guarded(main, argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("error:") and err.count("\n") == 1


def test_a_bad_flag_is_one_line_and_exit_2(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["--no-such-flag", "--", sys.executable])
    assert stop.value.code == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("error:") and err.count("\n") == 1


def test_grade_is_a_command_of_ciberrato_gym(capsys: pytest.CaptureFixture) -> None:
    from ciberrato_gym.cli import main as top

    assert top(["--help"]) == 0
    assert "grade" in capsys.readouterr().out


def test_the_median_interval_is_the_order_statistic_one() -> None:
    """Coverage of [x(j), x(n+1-j)] is 1 - 2 P(Bin(n, 1/2) < j): for n = 10, j = 2 covers 97.9 %,
    j = 3 only 89 %; below 6 runs even min-max falls short of 95 % (3 runs: 75 %)."""
    from ciberrato_gym.grade.summary import median_interval

    low, high, coverage = median_interval([float(v) for v in range(10, 0, -1)])
    assert (low, high) == (2.0, 9.0) and coverage == pytest.approx(1 - 2 * 11 / 1024)
    assert median_interval([3.0, 1.0, 2.0]) == (1.0, 3.0, 0.75)
    low, high, _ = median_interval([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, float("inf"), float("inf")])
    assert (low, high) == (2.0, float("inf"))  # two failures reach the interval's top


def test_a_stop_while_an_agent_is_started_waits_until_it_is_recorded() -> None:
    """A stop between the agent's fork and its record in the running list would leave it running, unknown to
    kill_running (a Ctrl-C as a campaign's next run starts): the handler's stop waits for the record."""
    from ciberrato_gym.grade import run

    stopped: list[int] = []
    assert not run.when_launched(lambda: stopped.append(1))  # nothing is being started: stop at once
    run._launch["active"] = True
    try:
        assert run.when_launched(lambda: stopped.append(2))
        assert stopped == []  # held while the agent is started
    finally:
        run._launched()
    assert stopped == [2] and not run._launch["active"] and run._launch["held"] is None


def test_a_relative_virtualenv_interpreter_runs_in_its_environment(tmp_path: Path) -> None:
    """``-- venv/bin/python shim.py``: the agent runs in another folder, so the command's relative
    paths are made absolute, but through the venv's link (followed, it would be the base interpreter,
    without the venv's packages: the README's recipe for the slides' agent pins numpy there)."""
    from ciberrato_gym.grade.agent import absolute_paths

    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(tmp_path / "venv")], check=True, timeout=120)
    argv = absolute_paths(("venv/bin/python", "-c", "import sys; print(sys.prefix)"), tmp_path)
    assert argv[0] == str(tmp_path / "venv" / "bin" / "python")
    out = subprocess.run(argv, cwd=tmp_path.parent, capture_output=True, text=True, check=True, timeout=60)
    assert Path(out.stdout.strip()) == tmp_path / "venv"
