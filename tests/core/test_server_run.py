"""End-to-end runs of the UDP server on 127.0.0.1 with pClient-style clients (spec §2, §9).

Every test uses an ephemeral port, a server thread joined within a bound, and socket timeouts.
"""

from __future__ import annotations

import math
import os
import re
import socket
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

from clients.croblink_like import CRobLink, CRobLinkAngs, register_viewer
from clients.harness import c4_config, serving, two_slot_grid, wait_until

from ciberrato_gym.formats import grid_to_xml, lab_to_xml
from ciberrato_gym.formats.xmlio import fmt_g
from ciberrato_gym.physics import Action, Simulator
from ciberrato_gym.physics.robot import RobotState
from ciberrato_gym.protocol import REPLY_REFUSED

ROOT = Path(__file__).resolve().parents[2]


def _command(t: int) -> tuple[float, float]:
    return round(0.15 * math.sin(t / 7.0), 4), round(0.15 * math.cos(t / 11.0), 4)


def _log_poses(path: Path) -> dict[int, tuple[str, str, str]]:
    root = ET.parse(path).getroot()
    out = {}
    for info in root.findall("LogInfo"):
        pos = info.find("Robot/Pos")
        out[int(info.get("Time"))] = (pos.get("X"), pos.get("Y"), pos.get("Dir"))
    return out


def _log_actions(path: Path) -> dict[int, str | None]:
    root = ET.parse(path).getroot()
    out = {}
    for info in root.findall("LogInfo"):
        action = info.find("Robot/Action")
        out[int(info.get("Time"))] = None if action is None else action.get("LeftMotor")
    return out


def _drive(client: CRobLink, sim_time: int, extra: object = None) -> list[int]:
    """Answer every Measures with ``_command(t)`` until SimTime; returns the times seen."""
    times = []
    while True:
        t = client.readSensors().time
        times.append(t)
        if t >= sim_time:
            return times
        client.driveMotors(*_command(t))
        if callable(extra):
            extra(t)


def test_pclient_registers_with_ir_angles_drives_and_finishes(tmp_path: Path) -> None:
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.05)
    cfg = replace(cfg, params=cfg.params.replace(sim_time=200))
    with serving(cfg) as (server, thread):
        client = CRobLinkAngs("rob", 0, [0.0, 90.0, -90.0, 180.0], port=server.port)
        assert (client.status, client.nBeacons, client.simTime) == (0, 4, 200)
        assert client.raw_reply.endswith(b"</Reply>\n\0") and client.port != server.port
        robot = server.sim.robots[1]
        assert [round(math.degrees(a)) for a in robot.ir_angles] == [0, 90, -90, 180]
        times, flips = [], 0
        while (m := client.readSensors()).time < 200:
            times.append(m.time)
            flips += m.lineSensor.count("1")
            assert client.raw.endswith(b"</Measures>\n\0")
            if m.time < 100:
                client.driveMotors(0.15, 0.14)
            elif m.time == 100:
                client.finish()
        assert times == list(range(200))  # sync: every cycle seen, none skipped
        assert 5 <= flips <= 80  # §5.7: each of 7 elements flips with 1 - 0.98 even in a wall lab (~28)
        assert m.endLed and robot.state is RobotState.FINISHED
        assert not m.start and not m.stop  # after FINISHED both buttons read Off
        thread.join(5)
        assert not thread.is_alive(), "with exit_on_finish the server ends by itself"
        client.close()


def test_noise_free_run_matches_the_in_process_simulator(tmp_path: Path) -> None:
    log = tmp_path / "run.log"
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log))
    params = cfg.params.without_noise().replace(sim_time=150, gps=True)
    cfg = replace(cfg, params=params)
    with serving(cfg) as (server, thread):
        client = CRobLink("nf", 0, port=server.port)
        assert _drive(client, 150) == list(range(151))
        thread.join(5)
        client.close()
    sim = Simulator(cfg.lab, cfg.grid, params, seed=99)
    robot = sim.add_robot("nf", 1)
    sim.start()
    expected = {0: (fmt_g(robot.x), fmt_g(robot.y), fmt_g(math.degrees(robot.theta)))}
    for t in range(150):
        sim.queue_action(1, Action(*_command(t)))
        sim.step()
        expected[sim.time] = (fmt_g(robot.x), fmt_g(robot.y), fmt_g(math.degrees(robot.theta)))
    assert _log_poses(log) == expected


def _late_command_run(tmp_path: Path, sync: bool) -> dict[int, str | None]:
    """Prompt answers for t < 4; the answer to Measures 4 comes 2.5 cycles late; then Finish."""
    log = tmp_path / f"late-{sync}.log"
    cfg = c4_config(tmp_path, sync=sync, sync_timeout_ms=2000, autostart=True, log_path=str(log))
    cfg = replace(cfg, exit_on_finish=True, grace_s=0.0, params=cfg.params.replace(sim_time=10, cycle_time=40))
    with serving(cfg) as (server, thread):
        client = CRobLink("late", 0, port=server.port)
        while client.readSensors().time < 4:
            client.driveMotors(0.1, 0.1)
        time.sleep(0.1)
        client.driveMotors(0.05, 0.05)
        while client.readSensors().time < 8:
            client.send("<Actions/>")  # answers that change nothing
        client.finish()
        thread.join(5)
        client.close()
    return _log_actions(log)


def test_realtime_late_command_applies_in_a_later_cycle(tmp_path: Path) -> None:
    actions = _late_command_run(tmp_path, sync=False)
    assert {actions[t] for t in range(4)} <= {"0.1", None} and actions[4] is None  # not there when cycle 5 began
    assert "0.05" in [actions[t] for t in (5, 6, 7)]  # applied 1-3 cycles later, as in the original


def test_sync_waits_for_the_late_command(tmp_path: Path) -> None:
    actions = _late_command_run(tmp_path, sync=True)
    assert [actions[t] for t in range(5)] == ["0.1"] * 4 + ["0.05"]


def _recv_until(sock: socket.socket, prefix: bytes, limit: int = 500) -> bytes:
    for _ in range(limit):
        data = sock.recv(65536)
        if data.startswith(prefix):
            return data
    raise AssertionError(f"no datagram starting with {prefix!r}")


def _measures_until(client: CRobLink, cond, limit: int = 300):  # noqa: ANN001, ANN202
    for _ in range(limit):
        m = client.readSensors()
        if cond(m):
            return m
    raise AssertionError("condition never met")


def test_viewer_start_stop_lab_grid_remove_reset(tmp_path: Path) -> None:
    cfg = c4_config(tmp_path)
    cfg = replace(cfg, params=cfg.params.replace(cycle_time=10))
    with serving(cfg) as (server, _):
        client = CRobLink("v1", 0, port=server.port, timeout=1.0)
        m = client.readSensors()
        assert (m.time, m.start, m.stop) == (0, False, True)
        viewer, vaddr, reply = register_viewer("127.0.0.1", server.port)
        assert reply.startswith(b'<Reply Status="Ok">\n\t<Parameters') and vaddr[1] != server.port
        viewer.sendto(b"<LabReq/>", vaddr)
        assert _recv_until(viewer, b"<Lab") == (lab_to_xml(cfg.lab, expand=True)).encode() + b"\0"
        viewer.sendto(b"<GridReq/>\0", vaddr)
        assert _recv_until(viewer, b"<Grid") == grid_to_xml(cfg.grid).encode() + b"\0"
        state = _recv_until(viewer, b"<Robot ").decode()
        assert re.match(r'<Robot Name="v1" Id="1" Time="0" Score="0" .*State="Stopped">\n\t<Position X="3" ', state)
        for _ in range(3):
            assert client.readSensors().time == 0  # stopped: Measures keep coming with Time 0
        viewer.sendto(b"<Start/>", vaddr)
        _measures_until(client, lambda m: m.time >= 3 and m.start)
        viewer.sendto(b"<Stop/>", vaddr)
        frozen = _measures_until(client, lambda m: m.stop).time
        assert [client.readSensors().time for _ in range(3)] == [frozen] * 3
        viewer.sendto(b'<Robot Id="1" Removed="Yes"/>', vaddr)
        assert wait_until(lambda: not server.robots)
        client.sock.settimeout(0.1)
        drained = 0
        try:
            while drained < 1000:
                client.sock.recv(4096)
                drained += 1
        except TimeoutError:
            pass  # removed: no more Measures
        viewer.sendto(b"<Reset/>", vaddr)
        _recv_until(viewer, b"<Restart/>")
        assert server.sim.robots == {} and server.sim.time == 0
        again = CRobLink("v2", 0, port=server.port)  # registration works again after Reset
        assert again.status == 0
        again.close()
        client.close()
        viewer.close()


def test_two_robots_in_two_slots_talk_and_a_third_is_refused(tmp_path: Path) -> None:
    cfg = c4_config(tmp_path, sync=True, autostart=True, autostart_robots=2, exit_on_finish=True, grace_s=0.0)
    log = tmp_path / "two.log"
    cfg = replace(cfg, grid=two_slot_grid(), params=cfg.params.replace(sim_time=30), log_path=str(log))
    with serving(cfg) as (server, thread):
        a = CRobLink("a", 0, port=server.port)
        refused = CRobLink("c", 1, port=server.port)  # slot 1 is taken
        assert refused.status == -1 and refused.raw_reply == REPLY_REFUSED.encode() + b"\0"
        b = CRobLink("b", 0, port=server.port)
        assert sorted(server.sim.robots) == [1, 2]
        heard: dict[str, list[tuple[int, str]]] = {"a": [], "b": []}
        ma, mb = _measures_until(a, lambda m: m.start), _measures_until(b, lambda m: m.start)
        while True:
            assert ma.time == mb.time
            heard["a"] += ma.messages
            heard["b"] += mb.messages
            if ma.time >= 30:
                break
            a.driveMotors(0.1, 0.1)
            b.driveMotors(0.05, 0.05)
            if ma.time == 3:
                a.say("hello from a")
            ma, mb = a.readSensors(), b.readSensors()
        assert heard["a"] == heard["b"] == [(1, "hello from a")]
        r1, r2 = server.sim.robots[1], server.sim.robots[2]
        assert (round(r1.y), round(r2.y)) == (11, 13) and r1.x > r2.x > 3.0  # slot 1 drove faster
        thread.join(5)
        for c in (a, b, refused):
            c.close()
    infos = ET.parse(log).getroot().findall("LogInfo")
    assert len(infos) == 31 and all([r.get("Id") for r in i.findall("Robot")] == ["1", "2"] for i in infos)


def test_garbage_traffic_does_not_disturb_a_run(tmp_path: Path) -> None:
    def run(name: str, garbage: bool) -> dict[int, tuple[str, str, str]]:
        log = tmp_path / f"{name}.log"
        cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log))
        cfg = replace(cfg, params=cfg.params.without_noise().replace(sim_time=80))
        with serving(cfg) as (server, thread):
            client = CRobLink(name, 0, port=server.port)
            attacker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            public = ("127.0.0.1", server.port)
            private = ("127.0.0.1", client.port)
            junk = [b"\xff\xfe\x00", b"<Actions", b'<Actions LeftMotor="nan"/>', b"x" * 2000, b"<Foo/>", b"<Start/>"]
            junk += [b"<Actions>" + b"<Say>a</Say>" * 100 + b"</Actions>", b"<!DOCTYPE a><Actions/>", b"", b"\0" * 9]

            def noise(t: int) -> None:
                if garbage and t % 5 == 0:
                    for data in junk:
                        client.sock.sendto(data, private)
                        attacker.sendto(data, public)
                    attacker.sendto(b'<Robot Name="z" Id="99"/>', public)
                    attacker.sendto(b"<Robot" + b" " * 1100 + b"/>", public)
                    attacker.sendto(b"<LabReq/>", private)  # not from the robot's address: dropped

            assert _drive(client, 80, noise) == list(range(81))
            thread.join(5)
            if garbage:
                assert server.complain.total > 50
            client.close()
            attacker.close()
        return _log_poses(log)

    assert run("garbage", True) == run("clean", False)


def test_dead_agent_does_not_stall_a_sync_run(tmp_path: Path) -> None:
    cfg = c4_config(tmp_path, sync=True, sync_timeout_ms=2, autostart=True, exit_on_finish=True, grace_s=0.0)
    cfg = replace(cfg, params=cfg.params.replace(sim_time=100))
    with serving(cfg) as (server, thread):
        client = CRobLink("dead", 0, port=server.port)
        client.close()  # vanishes: later Measures bounce (ICMP port unreachable)
        began = time.monotonic()
        thread.join(10)
        assert not thread.is_alive() and server.sim.time == 100
        assert time.monotonic() - began < 5


def test_cli_subprocess_sync_autostart_run_ends_by_itself(tmp_path: Path) -> None:
    from ciberrato_gym.resources import preset

    param = tmp_path / "short.xml"
    param.write_text(preset("rmi-2425", "C4")[2].read_text().replace('SimTime="5000"', 'SimTime="60"'))
    cmd = [sys.executable, "-m", "ciberrato_gym", "serve", "--port", "0", "--sync", "--autostart", "--grace", "0"]
    cmd += ["--param", str(param), "--gps", "--log", str(tmp_path / "cli.log"), "--seed", "3"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        line = proc.stderr.readline()
        match = re.search(r"listening on 127\.0\.0\.1:(\d+) \(sync, autostart\)", line)
        assert match, line
        client = CRobLink("cli", 0, port=int(match.group(1)))
        assert 'GPS="On"' in client.raw_reply.decode()
        assert _drive(client, 60) == list(range(61))
        assert client.measures.gpsReady
        assert proc.wait(10) == 0
        client.close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        proc.stderr.close()
    assert (tmp_path / "cli.log").read_text().endswith("</Log>\n")


def test_cli_refuses_impossible_setups(tmp_path: Path) -> None:
    from ciberrato_gym.server.cli import main

    assert main(["--port", "0", "--lab", str(tmp_path / "nope.xml")]) == 2
    assert main(["--port", "0", "--autostart", "--robots", "3"]) == 2  # the C4 grid has one slot
    assert main(["--port", "0", "--log", str(tmp_path / "no" / "such.log")]) == 2


def test_sync_settle_catches_a_second_datagram_of_the_same_answer(tmp_path: Path) -> None:
    log = tmp_path / "settle.log"
    cfg = c4_config(tmp_path, sync=True, sync_settle_ms=30, autostart=True, exit_on_finish=True, grace_s=0.0)
    cfg = replace(cfg, log_path=str(log), params=cfg.params.replace(sim_time=6))
    with serving(cfg) as (server, thread):
        client = CRobLink("two", 0, port=server.port)
        while (t := client.readSensors().time) < 6:
            client.driveMotors(0.1, 0.1)
            if t == 3:
                time.sleep(0.005)
                client.send('<Actions VisitingLed="On"/>')
        thread.join(5)
        client.close()
    root = ET.parse(log).getroot()
    action = root.find("LogInfo[@Time='3']/Robot/Action")
    assert action.get("VisitingLed") == "On" and action.get("LeftMotor") == "0.1"


# §14: the real simulator, rmi-2425 C2, all noises 0, GPS/compass/beacon on, glibc GPS offset.
# t: (x, y, dir, IR0..IR3, compass, beacon0, ground, collision)
GOLDEN = {
    0: (3, 11, 0, 0.4, 2.1, 2.1, 0.6, 0, -90, 0, False),
    1: (3.075, 11, 0, 0.4, 2.1, 2.1, 0.6, 0, 180, 0, False),
    2: (3.1875, 11, 0, 0.4, 2.1, 2.1, 0.6, 0, 180, 0, False),
    5: (3.60469, 11, 0, 0.5, 2.1, 2.1, 0.6, 0, 180, -1, False),
    10: (4.35015, 11, 0, 0.6, 0.4, 0.4, 0.6, 0, 180, -1, False),
    12: (4.46235, 11.0037, 14.3239, 0.8, 0.4, 0.4, 0.9, 14, 166, -1, False),
    15: (4.49286, 11.0149, 46.1947, 0.8, 1.9, 0.2, 1.7, 46, 134, -1, False),
    20: (4.67659, 11.3729, 80.0462, 0.5, 2.8, 1.1, 1.0, 80, 112, -1, False),
    30: (4.80601, 12.8136, 85.9379, 1.5, 1.0, 0.9, 0.4, 86, 139, -1, False),
    34: (4.84848, 13.412, 85.9433, 11.2, 2.9, 2.2, 0.3, 86, 147, -1, False),
    35: (4.84848, 13.412, 85.9435, 11.2, 2.9, 2.2, 0.3, 86, 147, -1, True),
}


def _golden_command(t: int) -> tuple[float, float]:
    return (0.15, 0.15) if t < 10 else (-0.1, 0.1) if t < 15 else (0.05, 0.15) if t < 20 else (0.15, 0.15)


def test_golden_vectors_of_the_real_simulator_through_the_server(tmp_path: Path) -> None:
    from ciberrato_gym.constants import GLIBC_DEFAULT_GPS_OFFSET
    from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
    from ciberrato_gym.resources import preset

    lab, grid, param = preset("rmi-2425", "C2")
    params = parse_params(param).without_noise().replace(gps=True, compass_sensor=True, beacon_sensor=True)
    log = tmp_path / "golden.log"
    cfg = replace(
        c4_config(tmp_path, sync=True, autostart=True, log_path=str(log), gps_offset=GLIBC_DEFAULT_GPS_OFFSET),
        lab=parse_lab(lab), grid=parse_grid(grid), params=params.replace(sim_time=40), exit_on_finish=True, grace_s=0,
    )  # fmt: skip
    seen = {}
    with serving(cfg) as (server, thread):
        client = CRobLink("golden", 0, port=server.port)
        while (m := client.readSensors()).time < 40:
            seen[m.time] = m
            client.driveMotors(*_golden_command(m.time))
        thread.join(5)
        client.close()
    assert (seen[0].x, seen[0].y) == (843.2, 405.4)
    poses = _log_poses(log)
    for t, (x, y, d, *ir, compass, beacon, ground, collision) in GOLDEN.items():
        m = seen[t]
        got = [float(v) for v in poses[t]]
        assert all(math.isclose(a, b, rel_tol=2e-5, abs_tol=2e-5) for a, b in zip(got, (x, y, d))), (t, got)
        assert (m.irSensor, m.compass, m.ground, m.collision) == (ir, compass, ground, collision), t
        assert m.beacon[0] == (True, beacon), t
