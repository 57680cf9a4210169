"""``python -m ciberrato_gym.server.bench``: sync-mode cycles/s with a Python agent over UDP loopback,
and (``--launch N``) how soon a freshly launched ``serve`` binds its port, answers a
registration and says it listens, beside a bare ``python -c pass`` launched just before each.

The server runs in this process (a thread); the agent, a small reactive wanderer that reads
and writes every message through :mod:`ciberrato_gym.protocol` (as the classical agent's UDP
client does), runs in a child process so the two do not share one interpreter lock. It answers
each Measures with one datagram (``driveMotors``) or, with two datagrams, ``setVisitingLed``
then ``driveMotors`` as real agents do, so the server's rule for a finished answer
(``answers.py``) is part of what is timed. For comparison it also times the bare in-process
``step()``.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time

from .. import protocol as P
from ..formats import parse_grid, parse_lab, parse_params
from ..physics import Simulator
from ..physics.robot import Action
from ..resources import preset
from .server import Server, ServerConfig
from .transport import RECV_BYTES


def agent(port: int, datagrams: int = 1, timeout: float = 5.0) -> None:
    """Register, then answer every Measures until SimTime with ``datagrams`` datagrams (1 or 2);
    print ``cycles seconds gaps``."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(timeout)
    sock.sendto(P.encode(P.format_registration(P.Registration("robot", "bench"))), ("127.0.0.1", port))
    data, addr = sock.recvfrom(RECV_BYTES)
    params = P.parse_reply(data).params
    if params is None:
        raise SystemExit("bench agent: the server refused the registration")
    sim_time = params.sim_time
    began, first, last, skipped = 0.0, 0, -1, 0
    while True:
        m = P.parse_measures(sock.recv(RECV_BYTES))
        t = m.time
        if not began:
            began, first = time.perf_counter(), t
        skipped += last >= 0 and t != last + 1 and t != last
        last = t
        if t >= sim_time:
            break
        front, left_ir = m.ir[0] or 0.0, m.ir[1] or 0.0
        left, right = (0.15, -0.05) if front > 1.5 or left_ir > 2.5 else (0.15, 0.15)
        if datagrams > 1:  # pClient's setVisitingLed, then the motors
            led = Action(0.0, 0.0, visiting_led=t % 2 == 0)
            sock.sendto(P.encode(P.format_actions(led)), addr)
        sock.sendto(P.encode(P.format_actions(Action(left, right))), addr)
    print(t - first, time.perf_counter() - began, skipped, flush=True)


def bench_server(cycles: int, log: str | None, datagrams: int = 1) -> float:
    """Cycles/s of a full sync run of ``cycles`` cycles on the RMI 2024/25 C4 preset."""
    lab, grid, param = preset()
    params = parse_params(param).replace(sim_time=cycles)
    cfg = ServerConfig(parse_lab(lab), parse_grid(grid), params, port=0, sync=True, autostart=True,
                       exit_on_finish=True, grace_s=0.0, log_path=log, quiet=True, max_seconds=600)  # fmt: skip
    server = Server(cfg)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    cmd = [sys.executable, "-m", "ciberrato_gym.server.bench", "--agent", str(server.port)]
    cmd += ["--datagrams", str(datagrams)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=True).stdout.split()
    server.shutdown()
    thread.join(10)
    done, seconds, skipped = int(out[0]), float(out[1]), int(out[2])
    if skipped:
        print(f"warning: the agent saw {skipped} gaps in Time (the server did not wait for it)", file=sys.stderr)
    return done / seconds


def bench_step(cycles: int) -> float:
    """Seconds per bare ``Simulator.step()`` (one robot, C4 preset, no network)."""
    lab, grid, param = preset()
    sim = Simulator(parse_lab(lab), parse_grid(grid), parse_params(param).replace(sim_time=cycles), seed=0)
    sim.add_robot("bench")
    sim.start()
    began = time.perf_counter()
    while not sim.finished:
        sim.step()
    return (time.perf_counter() - began) / cycles


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _bound(port: int) -> bool:
    """Is a UDP socket bound to ``port`` (``/proc/net/udp``)?"""
    suffix = f":{port:04X}"
    try:
        with open("/proc/net/udp") as f:
            return any(len(cols) > 1 and cols[1].endswith(suffix) for cols in map(str.split, f))
    except OSError:
        return False


def launch_once(command: list[str], timeout: float = 10.0) -> tuple[float, float, float]:
    """Seconds from launching ``command`` (a serve on a free port) to: its port bound, the Reply
    to a registration (sent every 5 ms from launch, as a pClient started at once would be), and
    its ``listening`` line on stderr."""
    port = _free_port()
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    probe.settimeout(0.005)
    registration = P.encode(P.format_registration(P.Registration("robot", "launch", 1)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    began = time.perf_counter()
    proc = subprocess.Popen([*command, "--port", str(port), "--max-seconds", str(timeout)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env)  # fmt: skip
    heard: list[float] = []
    reader = threading.Thread(target=lambda: heard.extend(
        time.perf_counter() for line in proc.stderr or () if "listening on" in line), daemon=True)  # fmt: skip
    reader.start()
    bound = reply = float("nan")
    try:
        while time.perf_counter() - began < timeout and reply != reply:
            if bound != bound and _bound(port):
                bound = time.perf_counter() - began
            probe.sendto(registration, ("127.0.0.1", port))
            try:
                if P.parse_reply(probe.recvfrom(RECV_BYTES)[0]).ok:
                    reply = time.perf_counter() - began
            except (TimeoutError, ConnectionRefusedError, P.ProtocolError):
                pass
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)
        reader.join(5)
        probe.close()
    return bound, reply, (heard[0] - began) if heard else float("nan")


def bare_interpreter() -> float:
    """Seconds from launching ``python -c pass`` to its exit: the floor of any launch."""
    began = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True, timeout=30)
    return time.perf_counter() - began


def bench_launch(runs: int, command: list[str]) -> list[tuple[str, float, float, float]]:
    """(what, min, median, max) in ms over ``runs`` launches, each after a bare ``python -c pass``
    (interleaved, so both see the same load)."""
    rows = [(bare_interpreter(), *launch_once(command)) for _ in range(runs)]
    names = ("python -c pass (baseline)", "port bound", "Reply to a registration", "'listening' line")
    out = []
    for k, name in enumerate(names):
        ms = [r[k] * 1e3 for r in rows]
        out.append((name, min(ms), statistics.median(ms), max(ms)))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ciberrato_gym.server.bench", description=__doc__)
    ap.add_argument("--cycles", type=int, default=5000, help="SimTime of the run (5000)")
    ap.add_argument("--log", help="also write a log file (measures the logging cost)")
    ap.add_argument("--datagrams", type=int, choices=(1, 2), help="only this agent (default: both)")
    ap.add_argument("--launch", type=int, metavar="N", help="only time N launches of serve to listening")
    ap.add_argument("--agent", type=int, metavar="PORT", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.agent is not None:
        agent(args.agent, args.datagrams or 1)
        return 0
    if args.launch:
        command = [sys.executable, "-m", "ciberrato_gym", "serve"]
        print(f"launch of `{' '.join(command[1:])}` ({args.launch} runs): min / median / max")
        for name, lo, mid, hi in bench_launch(args.launch, command):
            print(f"  {name}: {lo:.0f} / {mid:.0f} / {hi:.0f} ms")
        return 0
    for datagrams in (args.datagrams,) if args.datagrams else (1, 2):
        rate = bench_server(args.cycles, args.log, datagrams)
        what = "1 datagram per cycle" if datagrams == 1 else "2 datagrams per cycle: LED, motors"
        print(f"sync mode over UDP loopback: {rate:,.0f} cycles/s ({args.cycles} cycles, 1 Python agent, {what})")
    step = bench_step(args.cycles)
    print(f"in-process Simulator.step(): {step * 1e3:.3f} ms/cycle ({1 / step:,.0f} cycles/s)")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
