"""``serve`` right the first time (issue 19): a registration sent while serve starts is answered,
``--agent`` and ``--background`` start agents without a race, each preset runs in its official
scoring mode, a Start before any robot waits for one, SIGTERM/SIGHUP end like Ctrl-C, every
numeric flag is checked. Loopback only, ephemeral ports, every wait bounded, no timed assert.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import threading
from contextlib import redirect_stderr
from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink, register_viewer
from clients.harness import c4_config, serving, wait_until

from ciberrato_gym.logread import read_log
from ciberrato_gym.physics.simulator import SimState
from ciberrato_gym.resources import official_challenges, preset
from ciberrato_gym.server import Server
from ciberrato_gym.server import cli as serve_cli

ROOT = Path(__file__).resolve().parents[2]
CLIENTS = ROOT / "tests" / "clients"
ENV = dict(os.environ, PYTHONPATH=str(ROOT))
SERVE = [sys.executable, "-m", "ciberrato_gym", "serve"]
AGENT = f"{shlex.quote(sys.executable)} {shlex.quote(str(CLIENTS / 'pclient_like.py'))} --port {{port}}"


def _short_param(tmp: Path, cycles: int = 60) -> Path:
    """The C4 preset config with a short SimTime (its Lab and Grid stay the preset's)."""
    param = tmp / "short.xml"
    param.write_text(preset("rmi-2425", "C4")[2].read_text().replace('SimTime="5000"', f'SimTime="{cycles}"'))
    return param


def _bound(port: int) -> bool:
    suffix = f":{port:04X}"
    with open("/proc/net/udp") as f:
        return any(len(cols) > 1 and cols[1].endswith(suffix) for cols in map(str.split, f))


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)


# --- item 1: a registration sent during start-up -------------------------------------------------


def test_a_registration_sent_before_the_listening_line_is_answered(tmp_path: Path) -> None:
    """pClient sends its registration once: one sent as soon as the port is bound (while the
    core is still being built) gets its Reply and Measures."""
    port = _free_port()
    proc = subprocess.Popen(
        [*SERVE, "--port", str(port), "--max-seconds", "30"], stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path
    )
    try:
        assert wait_until(lambda: _bound(port) or proc.poll() is not None, timeout=30, step=0.001)
        client = CRobLink("early", 0, port=port, timeout=20.0)  # one registration, as pClient
        assert client.status == 0 and client.readSensors().time == 0
        client.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(20)
        err = proc.stderr.read() if proc.stderr else ""
    assert "robot 1 'early'" in err


# --- item 2: --agent and --background -----------------------------------------------------------


def test_agent_runs_to_the_end_and_is_reported(tmp_path: Path) -> None:
    log = tmp_path / "run.log"
    cmd = [*SERVE, "--port", "0", "--sync", "--param", str(_short_param(tmp_path)), "--log", str(log)]
    cmd += ["--agent", AGENT + " -r agent -p {pos}", "--seed", "1"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "robot 1 'agent': 60 cycles" in run.stderr
    assert re.search(r"agent 1 \(.*pclient_like\.py .*-r agent -p \{pos\}\): stopped by serve", run.stderr)
    assert "agent 1| Go" in run.stderr or "agent 1| Turn" in run.stderr  # its last output lines
    assert "Go" in run.stdout or "Turn" in run.stdout  # its output passed on
    assert len(read_log(log).entries) > 60


def test_one_agent_command_for_two_robots_fills_both_slots(tmp_path: Path) -> None:
    cmd = [*SERVE, "--port", "0", "--sync", "--param", str(_short_param(tmp_path, 30)), "--robots", "2"]
    cmd += ["--agent", AGENT + " -r twin{pos} -p {pos}", "--lab", str(preset()[0]), "--grid", str(_two_grid(tmp_path))]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "robot 1 'twin1': 30 cycles" in run.stderr and "robot 2 'twin2': 30 cycles" in run.stderr
    assert "agent 2 (" in run.stderr


def _two_grid(tmp: Path) -> Path:
    grid = tmp / "grid2.xml"
    grid.write_text('<Grid>\n<Position X="3.0" Y="11.0" Dir="0.0"/>\n<Position X="3.0" Y="13.0" Dir="0.0"/>\n</Grid>\n')
    return grid


def test_an_agent_that_fails_before_registering_ends_serve_with_its_status(tmp_path: Path) -> None:
    cmd = [*SERVE, "--port", "0", "--sync", "--grace", "0"]
    cmd += ["--agent", f"{shlex.quote(sys.executable)} -c 'import sys; print(\"no luck\"); sys.exit(3)'"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "exit status 3" in run.stderr and "agent 1| no luck" in run.stderr
    assert "no robot registered" in run.stderr


def test_serve_stops_when_its_agent_exits_during_the_run(tmp_path: Path) -> None:
    """The agent drives 10 cycles and exits: serve ends the run then, not after the 5000 cycles."""
    script = tmp_path / "brief.py"
    script.write_text(
        f"import sys; sys.path.insert(0, {str(CLIENTS)!r})\n"
        "from croblink_like import CRobLink\n"
        "robot = CRobLink('brief', 0, port=int(sys.argv[1]))\n"
        "while robot.readSensors().time < 10:\n"
        "    robot.driveMotors(0.1, 0.1)\n"
        "print('done at 10')\n"
    )
    cmd = [
        *SERVE,
        "--port",
        "0",
        "--sync",
        "--grace",
        "0",
        "--agent",
        f"{shlex.quote(sys.executable)} {script} {{port}}",
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "exit status 0" in run.stderr and "agent 1| done at 10" in run.stderr
    cycles = int(re.search(r"robot 1 'brief': (\d+) cycles", run.stderr).group(1))  # type: ignore[union-attr]
    assert 10 <= cycles < 5000


def test_an_agent_left_running_is_killed_with_its_process_group(tmp_path: Path) -> None:
    """The agent starts a child that ignores SIGTERM; neither outlives serve."""
    pidfile = tmp_path / "child.pid"
    script = tmp_path / "stubborn.py"
    script.write_text(
        "import signal, subprocess, sys, time\n"
        "child = subprocess.Popen([sys.executable, '-c', "
        "'import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(60)'])\n"
        f"open({str(pidfile)!r}, 'w').write(str(child.pid))\n"
        "time.sleep(60)\n"
    )
    cmd = [*SERVE, "--port", "0", "--max-seconds", "2", "--agent", f"{shlex.quote(sys.executable)} {script}"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=60)
    assert "stopped by serve" in run.stderr, run.stderr
    child = int(pidfile.read_text())
    assert wait_until(lambda: not Path(f"/proc/{child}").exists() or _zombie(child), timeout=10)


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except OSError:
        return True


def test_background_returns_once_ready_so_the_agent_after_it_cannot_race(tmp_path: Path) -> None:
    port = _free_port()
    cmd = [*SERVE, "--port", str(port), "--sync", "--autostart", "--background", "--max-seconds", "60"]
    cmd += ["--param", str(_short_param(tmp_path, 40)), "--log", str(tmp_path / "bg.log")]
    # the child keeps the stderr pipe open: wait for the parent alone, as a shell's && does
    parent = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    try:
        assert parent.wait(60) == 0
        lines = [parent.stderr.readline() for _ in range(3)] if parent.stderr else []
    finally:
        _stop(parent)
    assert "listening on" in lines[0]
    match = re.search(r"background \(pid (\d+)\)", lines[2])
    assert match, lines
    child = int(match.group(1))
    try:
        assert _bound(port)  # bound when the command returned
        client = CRobLink("after", 0, port=port, timeout=20.0)
        while client.readSensors().time < 40:
            client.driveMotors(0.1, 0.1)
        client.close()
        assert wait_until(lambda: not Path(f"/proc/{child}").exists() or _zombie(child), timeout=20)
    finally:
        if Path(f"/proc/{child}").exists():
            os.kill(child, signal.SIGKILL)
        if parent.stderr:
            parent.stderr.close()
    assert (tmp_path / "bg.log").read_text().rstrip().endswith("</Log>")


# --- item 3: each preset in its official mode ------------------------------------------------------


def _args(*argv: str) -> argparse.Namespace:
    return serve_cli.build_parser().parse_args(list(argv))


@pytest.mark.parametrize(
    ("name", "mode"), [("C1", 1), ("C2", 2), ("C3", 3), ("C4", 3)]
)  # the rmi-2425 start scripts (issue 19)
def test_each_2425_challenge_runs_in_the_mode_its_start_script_passes(name: str, mode: int) -> None:
    assert serve_cli.choose_setup(_args("--challenge", name, "--year", "rmi-2425")).scoring == mode


def test_every_official_challenge_runs_in_its_mode_and_scoring_overrides_it() -> None:
    for c in official_challenges().values():
        assert serve_cli.choose_setup(_args("--challenge", c.name, "--year", c.year)).scoring == c.scoring
    assert serve_cli.choose_setup(_args()).scoring == official_challenges()["rmi-2425-C4"].scoring
    assert serve_cli.choose_setup(_args("--challenge", "C1", "--scoring", "0")).scoring == 0


def test_own_files_run_in_mode_0_and_the_line_says_what_the_start_scripts_pass(tmp_path: Path) -> None:
    lab = tmp_path / "mine.xml"
    lab.write_text(preset("rmi-2425", "C2")[0].read_text())  # the official C2 lab under another name
    setup = serve_cli.choose_setup(_args("--lab", str(lab)))
    assert setup.scoring == 0
    assert setup.mode_note == "mode 0, the simulator's default; the start scripts pass --scoring 2 for rmi-2425 C2"
    other = tmp_path / "other.xml"
    other.write_text(lab.read_text() + "\n")  # not byte for byte an official lab
    assert serve_cli.choose_setup(_args("--lab", str(other))).mode_note == "mode 0, the simulator's default"


def test_the_start_up_line_names_lab_grid_params_and_mode(tmp_path: Path) -> None:
    run = subprocess.run([*SERVE, "--port", "0", "--max-seconds", "0.2"], capture_output=True, text=True, env=ENV,
                         cwd=tmp_path, timeout=60)  # fmt: skip
    line = next(x for x in run.stderr.splitlines() if " lab " in x)
    assert "lab rmi-2425/C4-lab.xml, grid rmi-2425/C4-grid.xml, params rmi-2425/C4-config.xml" in line
    assert "mode 3" in line


def test_an_unknown_challenge_is_a_one_line_error(tmp_path: Path) -> None:
    run = subprocess.run([*SERVE, "--challenge", "C9"], capture_output=True, text=True, env=ENV, cwd=tmp_path,
                         timeout=60)  # fmt: skip
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1 and "C9" in run.stderr


# --- item 4: a Start before any robot -------------------------------------------------------------


def test_a_start_before_any_robot_starts_the_sync_run_when_the_first_registers(tmp_path: Path) -> None:
    err = io.StringIO()
    cfg = c4_config(tmp_path, quiet=False, sync=True, exit_on_finish=False)
    cfg = replace(cfg, params=cfg.params.replace(cycle_time=5))
    server = Server(cfg, stderr=err)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        viewer, addr, _ = register_viewer("127.0.0.1", server.port)
        viewer.sendto(b"<Start/>", addr)
        seen = server.cycles
        assert wait_until(lambda: server.cycles >= seen + 20)  # cycles pass, the clock does not
        assert server.sim.time == 0
        client = CRobLink("late", 0, port=server.port)
        times = [client.readSensors().time for _ in range(6)]
        client.close()
        viewer.close()
    finally:
        server.shutdown()
        thread.join(10)
    assert times[0] == 0 and times[-1] > 0 and times == sorted(times)
    assert err.getvalue().count("Start before any robot") == 1


def test_a_viewer_takes_the_server_out_of_init_and_its_realtime_start_runs_as_the_original(tmp_path: Path) -> None:
    """§2.3: INIT -> STOPPED when the first robot *or viewer* registers, and Start is accepted
    from STOPPED; in real time the run then starts with no robot, and one that registers later
    is refused, as registrations are while running (the hold is sync mode's only)."""
    cfg = c4_config(tmp_path, exit_on_finish=False)
    cfg = replace(cfg, params=cfg.params.replace(cycle_time=5))
    with serving(cfg) as (server, _):
        assert server.sim.state is SimState.INIT
        viewer, addr, _ = register_viewer("127.0.0.1", server.port)
        assert wait_until(lambda: server.sim.state is SimState.STOPPED)
        viewer.sendto(b"<Start/>", addr)
        assert wait_until(lambda: server.sim.time > 0)
        late = CRobLink("late", 0, port=server.port, timeout=5.0)
        viewer.close()
    assert late.status != 0
    late.close()


# --- item 5: SIGTERM and SIGHUP as Ctrl-C; the log flushed each cycle -----------------------------


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_close_the_log_and_print_the_summary(tmp_path: Path, sig: signal.Signals) -> None:
    log = tmp_path / "x.log"
    cmd = [*SERVE, "--port", "0", "--sync", "--autostart", "--log", str(log), "--max-seconds", "60"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    try:
        match = re.search(r"listening on 127\.0\.0\.1:(\d+)", proc.stderr.readline() if proc.stderr else "")
        assert match
        client = CRobLink("termed", 0, port=int(match.group(1)), timeout=20.0)
        while client.readSensors().time < 30:
            client.driveMotors(0.1, 0.1)
        proc.send_signal(sig)
        assert proc.wait(20) == 128 + sig
        client.close()
        rest = proc.stderr.read() if proc.stderr else ""
    finally:
        _stop(proc)
    assert f"stopped by {sig.name}" in rest and "robot 1 'termed'" in rest and "wrote" in rest
    read = read_log(log)
    assert read.error is None and len(read.entries) >= 30  # well-formed, to its </Log>


def test_kill_9_loses_no_logged_cycle(tmp_path: Path) -> None:
    log = tmp_path / "k.log"
    cmd = [*SERVE, "--port", "0", "--sync", "--autostart", "--log", str(log), "--max-seconds", "60"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    try:
        match = re.search(r"listening on 127\.0\.0\.1:(\d+)", proc.stderr.readline() if proc.stderr else "")
        assert match
        client = CRobLink("killed", 0, port=int(match.group(1)), timeout=20.0)
        while (t := client.readSensors().time) < 50:
            client.driveMotors(0.1, 0.1)
        proc.kill()  # Measures t went out after entry t-2 was written (entry t-1 is written after them)
        proc.wait(10)
        client.close()
    finally:
        _stop(proc)
    times = [int(x) for x in re.findall(r'<LogInfo Time="(\d+)">', log.read_text())]
    assert times[: t - 1] == list(range(t - 1))


# --- item 7: numeric flags ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "flags",
    [
        ["--robots", "0"], ["--robots", "-2"], ["--sync-timeout", "-1"], ["--sync-timeout", "nan"],
        ["--grace", "-1"], ["--max-seconds", "-1"], ["--max-seconds", "0"], ["--web", "99999"], ["--web", "-1"],
        ["--port", "-1"], ["--port", "70000"], ["--sync-silence", "0"], ["--sync-silence", "-3"],
        ["--sync-settle", "-1"], ["--seed", "-1"], ["--gps-offset", "inf", "0"],
        ["--agent", "a", "--agent", "b", "--robots", "3"],
    ],
)  # fmt: skip
def test_every_numeric_flag_out_of_range_is_one_line_and_exit_2(flags: list[str]) -> None:
    err = io.StringIO()
    with redirect_stderr(err):
        status = serve_cli.main(flags)
    lines = err.getvalue().strip().splitlines()
    assert status == 2 and len(lines) == 1, lines
    assert flags[-2] in lines[0] or flags[0] in lines[0]
    assert "listening" not in lines[0]


def test_web_port_is_refused_before_the_udp_port_is_bound(tmp_path: Path) -> None:
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    holder.bind(("127.0.0.1", 0))
    try:
        port = str(holder.getsockname()[1])
        run = subprocess.run([*SERVE, "--port", port, "--web", "99999"], capture_output=True, text=True, env=ENV,
                             cwd=tmp_path, timeout=60)  # fmt: skip
    finally:
        holder.close()
    assert run.returncode == 2 and "--web 99999" in run.stderr and "taken" not in run.stderr


def test_a_missing_lab_file_is_one_line_after_binding_and_frees_the_port(tmp_path: Path) -> None:
    port = _free_port()
    run = subprocess.run([*SERVE, "--port", str(port), "--lab", "nope.xml"], capture_output=True, text=True, env=ENV,
                         cwd=tmp_path, timeout=60)  # fmt: skip
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1 and "nope.xml" in run.stderr
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", port))  # free again


def test_serving_harness_still_works_with_the_default_api(tmp_path: Path) -> None:
    """Server(config) binds its own port as before (the Python API is unchanged)."""
    with serving(c4_config(tmp_path)) as (server, _):
        client = CRobLink("api", 0, port=server.port)
        assert client.status == 0
        client.close()
    assert server.summary()[0].startswith("robot 1 'api'")


def test_the_start_up_lines_warn_about_a_non_loopback_host(capsys: pytest.CaptureFixture[str]) -> None:
    """Checked without binding anything but loopback: the announcement of a config whose host is
    0.0.0.0 carries the warning."""
    args = _args("--host", "0.0.0.0")
    setup = serve_cli.choose_setup(args)
    config = serve_cli.config_from_args(args, setup)

    class _Bound:
        port = 6000

    serve_cli._announce(args, setup, config, _Bound())  # type: ignore[arg-type]
    err = capsys.readouterr().err
    assert "listening on 0.0.0.0:6000" in err and "warning: --host 0.0.0.0 is not a loopback address" in err
