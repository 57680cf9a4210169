"""What a user of ``ciberrato-gym serve`` sees (issue 10 item 5): the exit summary, the waiting
for Start notice, a taken or impossible port, a nameless robot. Loopback only, bounded waits."""

from __future__ import annotations

import io
import os
import re
import socket
import subprocess
import sys
import threading
from dataclasses import replace
from pathlib import Path

from clients.croblink_like import CRobLink
from clients.harness import c4_config, serving, wait_until

from ciberrato_gym.resources import preset
from ciberrato_gym.server import Server
from ciberrato_gym.protocol import REPLY_REFUSED

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))
SERVE = [sys.executable, "-m", "ciberrato_gym", "serve"]


def _serve(args: list[str], cwd: Path, timeout: float = 20) -> subprocess.CompletedProcess[str]:
    return subprocess.run(SERVE + args, capture_output=True, text=True, env=ENV, cwd=cwd, timeout=timeout)


def _one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def test_port_out_of_range_is_a_one_line_error(tmp_path: Path) -> None:
    assert "--port 99999" in _one_line_error(_serve(["--port", "99999"], tmp_path))


def test_second_server_on_a_taken_port_says_so_and_does_not_listen(tmp_path: Path) -> None:
    with serving(c4_config(tmp_path)) as (server, _):
        line = _one_line_error(_serve(["--port", str(server.port), "--max-seconds", "1"], tmp_path))
    assert "taken" in line and "listening" not in line


def test_port_held_with_so_reuseaddr_like_the_original_is_taken(tmp_path: Path) -> None:
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # the original binds 0.0.0.0 with SO_REUSEADDR
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    holder.bind(("0.0.0.0", 0))
    try:
        line = _one_line_error(_serve(["--port", str(holder.getsockname()[1]), "--max-seconds", "1"], tmp_path))
    finally:
        holder.close()
    assert "taken" in line


def test_nameless_registration_is_refused_with_a_message(tmp_path: Path) -> None:
    err = io.StringIO()
    server = Server(c4_config(tmp_path, quiet=False), stderr=err)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(5.0)
    try:
        sock.sendto(b'<Robot Id="0"/>', ("127.0.0.1", server.port))
        assert sock.recvfrom(1024)[0].rstrip(b"\0") == REPLY_REFUSED.encode()
        assert not server.sim.robots
    finally:
        sock.close()
        server.shutdown()
        thread.join(10)
    assert "without a Name" in err.getvalue()


def test_realtime_run_without_start_says_once_that_it_waits_for_start(tmp_path: Path) -> None:
    err = io.StringIO()
    cfg = c4_config(tmp_path, quiet=False)
    cfg = replace(cfg, params=cfg.params.replace(cycle_time=10))
    server = Server(cfg, stderr=err)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        client = CRobLink("patient", 0, port=server.port)
        times = [client.readSensors().time for _ in range(20)]
        client.close()
    finally:
        server.shutdown()
        thread.join(10)
    assert times == [0] * 20
    notices = [line for line in err.getvalue().splitlines() if "waiting for Start" in line]
    assert len(notices) == 1 and "--autostart" in notices[0] and "Viewer" in notices[0]


def test_exit_prints_one_summary_line_per_robot_and_the_files_written(tmp_path: Path) -> None:
    param = tmp_path / "short.xml"
    param.write_text(preset("rmi-2425", "C4")[2].read_text().replace('SimTime="5000"', 'SimTime="40"'))
    log = tmp_path / "run.log"
    cmd = SERVE + ["--port", "0", "--sync", "--autostart", "--grace", "0", "--param", str(param)]
    cmd += ["--log", str(log), "--scoring", "3", "--seed", "2"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    try:
        match = re.search(r"listening on 127\.0\.0\.1:(\d+)", proc.stderr.readline())
        assert match
        client = CRobLink("summed", 0, port=int(match.group(1)))
        while (t := client.readSensors().time) < 40:
            client.driveMotors(0.1, 0.1 if t < 20 else -0.1)
        assert proc.wait(10) == 0
        client.close()
        rest = proc.stderr.read().splitlines()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        proc.stderr.close()
    robots = [line for line in rest if line.startswith("ciberrato-gym serve: robot ")]
    assert len(robots) == 1, rest
    states = "Stopped|Running|Finished|Returning|Waiting"
    assert re.search(rf"robot 1 'summed': 40 cycles, ({states}), score -?\d+, \d+ collisions?$", robots[0])
    wrote = [line for line in rest if "wrote" in line]
    assert len(wrote) == 1 and str(log) in wrote[0] and str(tmp_path / "planning.out") in wrote[0]
    assert wait_until(log.exists)


def test_a_lab_the_scoring_cannot_score_is_refused_at_start_up_in_one_line(tmp_path: Path) -> None:
    """The C4 lab has no C1 loop (§8.1): where the official simulator hangs at the Start, the
    server refuses ``--scoring 1`` before it listens — one line, exit 2, no traceback."""
    cmd = SERVE + ["--port", "0", "--sync", "--autostart", "--scoring", "1", "--max-seconds", "20"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=60)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "listening" not in run.stderr and "Traceback" not in run.stderr
    assert "--scoring 1" in lines[0] and "Loop" in lines[0]
