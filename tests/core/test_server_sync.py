"""Sync mode gives exactly the in-process run, whatever the agent's answering pattern (issue 10).

The official simulator applies at the start of step T+1 every datagram received since step T,
in order, field by field (spec §2.2, §9.3). A pattern agent (tests/clients/patterns.py) drives
``serve --sync`` over real loopback sockets, in a thread and in its own process, and the same
policy drives the in-process ``Simulator`` with the same seed (noise on, so the noise draws
and the GPS offset must line up too): every cycle's pose and collision count must be equal.
These tests assert no timing: a slow machine only makes them slower.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink
from clients.harness import TracingServer, c4_config, serving, two_slot_grid, wait_until
from clients.patterns import PATTERNS, Pose, run_in_process, run_udp, sleeper_thread

from ciberrato_gym.logread import read_log
from ciberrato_gym.physics import Simulator
from ciberrato_gym.scoring.live import make_scorer
from ciberrato_gym.server import ServerConfig

ROOT = Path(__file__).resolve().parents[2]
AGENT = ROOT / "tests" / "clients" / "patterns.py"
SIM_TIME = 150


def _config(tmp_path: Path, **changes: object) -> ServerConfig:
    # scoring 3, the C4 challenge's mode: the LEDs the patterns light do not end the run there (in
    # the default competitive mode 0, ReturningLed finishes a robot that has not visited every target)
    changes = {"scoring": 3, **changes}
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, seed=7, **changes)
    return replace(cfg, params=cfg.params.replace(sim_time=SIM_TIME))


def _expected(cfg: ServerConfig, *patterns: str) -> dict[int, Pose]:
    # the same live score and robot states as the server's --scoring mode (mode 0 by default:
    # ReturningLed and VisitingLed move the robot on, §8.6), so the two runs can be compared
    scorer = make_scorer(cfg.scoring, cfg.lab, cfg.params, grid=cfg.grid)
    sim = Simulator(
        cfg.lab, cfg.grid, cfg.params, seed=cfg.seed, gps_offset=cfg.gps_offset, line_sensor=True, scorer=scorer
    )
    return run_in_process(sim, *patterns)


def _first_difference(got: dict, expected: dict) -> str:
    for t in sorted(set(got) | set(expected)):
        if got.get(t) != expected.get(t):
            return f"cycle {t}: served {got.get(t)} != in-process {expected.get(t)}"
    return "identical"


def _assert_same_run(server: TracingServer, cfg: ServerConfig, pattern: str) -> None:
    expected = _expected(cfg, pattern)
    assert sorted(expected) == list(range(SIM_TIME + 1))
    assert server.trace == expected, _first_difference(server.trace, expected)
    assert len({pose[0][:2] for pose in expected.values()}) > SIM_TIME // 2  # the robot really moved


@pytest.mark.parametrize("pattern", PATTERNS)
def test_agent_thread_gives_the_in_process_run(tmp_path: Path, pattern: str) -> None:
    cfg = _config(tmp_path)
    with serving(cfg, TracingServer) as (server, thread):
        assert run_udp(server.port, pattern) == SIM_TIME
        thread.join(10)
    _assert_same_run(server, cfg, pattern)


def _run_process(server: TracingServer, pattern: str, *extra: str) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    cmd = [sys.executable, str(AGENT), "--port", str(server.port), "--pattern", pattern, *extra]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env, check=True)
    assert out.stdout.split() == [str(SIM_TIME)], out.stderr


@pytest.mark.parametrize("pattern", PATTERNS)
def test_agent_process_gives_the_in_process_run(tmp_path: Path, pattern: str) -> None:
    cfg = _config(tmp_path)
    with serving(cfg, TracingServer) as (server, thread):
        _run_process(server, pattern)
        thread.join(10)
    _assert_same_run(server, cfg, pattern)


def test_agent_with_helper_threads_is_not_waited_for_until_the_timeout(tmp_path: Path) -> None:
    # a thread that wakes every 5 ms and parks on a lock (a JVM has several) and one blocked
    # reading a pipe must not make cycles wait the whole answer timeout (were the timer thread
    # taken for "busy", about a fifth of the cycles would, were the reader, all of them)
    cfg = _config(tmp_path, sync_timeout_ms=200.0)
    with serving(cfg, TracingServer) as (server, thread):
        _run_process(server, "led", "--helper")
        thread.join(10)
    _assert_same_run(server, cfg, "led")
    assert server.timeouts < SIM_TIME // 10


def test_a_napping_thread_in_the_servers_own_process_is_not_taken_for_a_planning_pause(tmp_path: Path) -> None:
    """A host program's helper thread that naps in ``time.sleep`` (pygame's SDL audio thread did,
    in the test suite's own process) must not make every cycle wait the whole answer timeout."""
    cfg = _config(tmp_path, sync_timeout_ms=200.0)
    stop = threading.Event()
    napper = sleeper_thread(stop)
    try:
        with serving(cfg, TracingServer) as (server, thread):
            assert run_udp(server.port, "led") == SIM_TIME
            thread.join(10)
    finally:
        stop.set()
        napper.join(5)
    _assert_same_run(server, cfg, "led")
    assert server.timeouts < SIM_TIME // 10


def test_clock_rule_without_proc_is_exact_for_one_datagram_per_cycle(tmp_path: Path) -> None:
    cfg = _config(tmp_path, sync_proc=False)
    with serving(cfg, TracingServer) as (server, thread):
        assert run_udp(server.port, "one") == SIM_TIME
        thread.join(10)
    _assert_same_run(server, cfg, "one")


def test_fixed_settle_override_still_merges_two_datagrams(tmp_path: Path) -> None:
    cfg = _config(tmp_path, sync_settle_ms=20.0)
    with serving(cfg, TracingServer) as (server, thread):
        assert run_udp(server.port, "led") == SIM_TIME
        thread.join(10)
    _assert_same_run(server, cfg, "led")


def test_clock_rule_two_reads_cost_at_most_the_answer_timeout(tmp_path: Path) -> None:
    cfg = _config(tmp_path, sync_proc=False, sync_timeout_ms=300.0)
    with serving(cfg, TracingServer) as (server, thread):
        assert run_udp(server.port, "tworeads") == SIM_TIME
        thread.join(10)
    _assert_same_run(server, cfg, "tworeads")


def test_a_killed_agent_process_does_not_stall_the_run(tmp_path: Path) -> None:
    cfg = _config(tmp_path)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    with serving(cfg) as (server, thread):
        cmd = [sys.executable, str(AGENT), "--port", str(server.port), "--pattern", "pause"]
        agent = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        try:
            assert wait_until(lambda: server.sim.time >= 20, timeout=30)
        finally:
            agent.kill()
            agent.wait(10)
        thread.join(30)  # the rest of the run, without waiting for the dead agent's answers
        assert not thread.is_alive() and server.sim.time == SIM_TIME


def test_two_robots_in_one_process_give_the_in_process_run(tmp_path: Path) -> None:
    # noise-free: the robots register in different cycles, and the STOPPED steps between
    # would otherwise draw noise for the first robot only
    cfg = _config(tmp_path, grid=two_slot_grid(), autostart_robots=2)
    cfg = replace(cfg, params=cfg.params.without_noise())
    results: dict[str, int] = {}
    with serving(cfg, TracingServer) as (server, thread):
        second = threading.Thread(target=lambda: results.update(pause=run_udp(server.port, "pause", robot_id=2)))
        second.start()
        results["led"] = run_udp(server.port, "led", robot_id=1)
        second.join(60)
        thread.join(10)
    assert results == {"led": SIM_TIME, "pause": SIM_TIME}
    expected = _expected(cfg, "led", "pause")
    assert server.trace == expected, _first_difference(server.trace, expected)


def _finished_then_led_each_cycle(port: int, pause_s: float, cycles: int) -> None:
    """EndLed at Time 0 (Finished in mode 0, §2.4); then, to every Measures t, after a pause,
    VisitingLed On for odd t and Off for even t."""
    client = CRobLink("done", 1, port=port, timeout=10.0)
    client.send('<Actions LeftMotor="0" RightMotor="0" EndLed="On"/>')
    while (t := client.readSensors().time) < cycles:
        if t:
            time.sleep(pause_s)  # it thinks: the server must wait, Finished or not
            client.send(f'<Actions VisitingLed="{"On" if t % 2 else "Off"}"/>')
    client.close()


@pytest.mark.parametrize("proc", [True, False], ids=["proc-rule", "clock-rule"])
def test_a_finished_robot_that_still_answers_is_waited_for(tmp_path: Path, proc: bool) -> None:
    """A Finished robot's datagrams move nothing, but its LEDs are logged (§10): each answer
    lands in the cycle it answers, however late it comes within the timeout."""
    cycles = 12
    cfg = _config(tmp_path, scoring=0, sync_proc=proc, log_path=str(tmp_path / "x.log"))
    cfg = replace(cfg, params=cfg.params.replace(sim_time=cycles))
    with serving(cfg) as (server, thread):
        _finished_then_led_each_cycle(server.port, 0.03, cycles)
        thread.join(20)
    entries = dict(read_log(tmp_path / "x.log").entries)
    finished = [t for t, robots in entries.items() if t and robots[0].state == "Finished" and t < cycles]
    assert len(finished) >= cycles - 2
    led = {t: entries[t][0].action.visiting_led if entries[t][0].action else None for t in finished}
    assert led == {t: t % 2 == 1 for t in finished}
