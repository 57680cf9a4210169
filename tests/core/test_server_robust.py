"""Hostile or broken peers (issue 24, issue 19): a robot that stops reading, viewers that
register and vanish, names and paths that need escaping, registration floods, a non-loopback
``--host``. Loopback only, ephemeral ports, bounded waits, no timed assert.
"""

from __future__ import annotations

import io
import socket
import threading
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink, register_viewer
from clients.harness import c4_config, serving, wait_until

from ciberrato_gym.formats import parse_params
from ciberrato_gym.formats.params import params_to_xml
from ciberrato_gym.logread import read_log
from ciberrato_gym.resources import preset
from ciberrato_gym.server import Server
from ciberrato_gym.server import session as server_module
from ciberrato_gym.server.transport import PENDING_CAP
from ciberrato_gym.server.listen import reach_warning
from ciberrato_gym.formats.xmlio import xml_attr
from ciberrato_gym.protocol import format_reply

SIM_TIME = 40


def _short(tmp: Path, **changes: object) -> object:
    cfg = c4_config(tmp, **changes)
    return replace(cfg, params=cfg.params.replace(sim_time=SIM_TIME))


# --- a robot that stops answering (issue 24 major 5, issue 19) -----------------------------------


@pytest.mark.parametrize("proc_rule", [True, False])
def test_a_robot_alive_but_not_reading_is_dropped_from_the_sync_wait_and_reported(
    tmp_path: Path, proc_rule: bool
) -> None:
    """The agent answers up to Measures 10, then blocks without reading (its thread lives).
    The whole --sync-timeout (here 60 s) would stall every cycle; --sync-silence ends it."""
    err = io.StringIO()
    cfg = _short(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, quiet=False,
                 sync_proc=proc_rule, sync_timeout_ms=60_000.0, silent_after_s=0.3)  # fmt: skip
    server = Server(cfg, stderr=err)
    loop = threading.Thread(target=server.run, daemon=True)
    release = threading.Event()

    def mute() -> None:
        client = CRobLink("mute", 0, port=server.port, timeout=20.0)
        while (t := client.readSensors().time) <= 10:
            client.driveMotors(0.1, 0.1)
            if t == 10:
                break
        release.wait(60)  # alive, not reading
        client.close()

    agent = threading.Thread(target=mute, daemon=True)
    loop.start()
    agent.start()
    try:
        loop.join(50)
        assert not loop.is_alive(), "the run stalled on the silent robot"
    finally:
        release.set()
        server.shutdown()
        loop.join(10)
        agent.join(10)
    assert server.sim.time == SIM_TIME and server.timeouts == 0
    notices = [line for line in err.getvalue().splitlines() if "silent since" in line]
    assert len(notices) == 1 and "robot 1 'mute' silent since cycle 10" in notices[0]
    assert any("robot 1: silent since cycle 10" in line for line in server.summary())


def test_a_robot_waiting_for_the_start_is_not_taken_for_silent(tmp_path: Path) -> None:
    """Silence counts from the Start: a robot idle for long before it is still waited for."""
    cfg = _short(tmp_path, sync=True, silent_after_s=0.2, exit_on_finish=False)
    with serving(cfg) as (server, _):
        client = CRobLink("patient", 0, port=server.port)
        assert client.readSensors().time == 0
        assert wait_until(lambda: server.cycles > 10, timeout=10)  # > 0.2 s of stopped cycles
        viewer, addr, _ = register_viewer("127.0.0.1", server.port)
        viewer.sendto(b"<Start/>", addr)
        times = []
        while (t := client.readSensors().time) < SIM_TIME:
            times.append(t)
            client.driveMotors(0.1, 0.1)
        client.close()
        viewer.close()
    running = sorted(set(t for t in times if t > 0))
    assert running == list(range(1, SIM_TIME))  # every running Measures seen: no cycle skipped
    assert not server.silent


# --- viewer links (issue 24 major 1) --------------------------------------------------------------


def test_a_viewer_that_registers_again_keeps_its_one_link(tmp_path: Path) -> None:
    with serving(c4_config(tmp_path)) as (server, _):
        viewer, addr, _ = register_viewer("127.0.0.1", server.port)
        for _ in range(5):
            viewer.sendto(b"<View/>", ("127.0.0.1", server.port))
            reply, again = viewer.recvfrom(65536)
            assert again == addr and b'Status="Ok"' in reply
        assert len(server.viewers) == 1
        viewer.close()


def test_one_shot_view_senders_do_not_lock_real_viewers_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(server_module, "VIEWER_IDLE_S", 0.0)  # the timeout, without waiting for it
    with serving(c4_config(tmp_path)) as (server, _):
        squatters = []
        for _ in range(server_module.MAX_VIEWERS):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind(("127.0.0.1", 0))
            s.sendto(b"<View/>", ("127.0.0.1", server.port))  # once, never read
            squatters.append(s)
        assert wait_until(lambda: len(server.viewers) == server_module.MAX_VIEWERS)
        viewer, _, reply = register_viewer("127.0.0.1", server.port)
        assert b'Status="Ok"' in reply and len(server.viewers) == server_module.MAX_VIEWERS
        viewer.close()
        for s in squatters:
            s.close()


def test_all_viewer_slots_busy_and_fresh_refuses_a_ninth(tmp_path: Path) -> None:
    with serving(c4_config(tmp_path)) as (server, _):
        viewers = [register_viewer("127.0.0.1", server.port)[0] for _ in range(server_module.MAX_VIEWERS)]
        extra, _, reply = register_viewer("127.0.0.1", server.port)
        assert b"Refused" in reply
        for v in [*viewers, extra]:
            v.close()


def test_a_closed_viewer_frees_its_link(tmp_path: Path) -> None:
    """Once something is sent to a viewer whose socket is closed, the kernel says so (ICMP) and
    the link is freed."""
    with serving(c4_config(tmp_path)) as (server, _):
        viewer, _, _ = register_viewer("127.0.0.1", server.port)
        client = CRobLink("seen", 0, port=server.port)  # viewers get a state per robot per cycle
        viewer.close()
        assert wait_until(lambda: not server.viewers, timeout=10)
        client.close()


# --- escaping (issue 24 major 3) ------------------------------------------------------------------


@pytest.mark.parametrize("text", ["R&D/C4-lab.xml", 'a "quoted" <name>', "it's & <ok>", "ünï ✓", ""])
def test_xml_attr_round_trips(text: str) -> None:
    assert ET.fromstring(f'<a v="{xml_attr(text)}"/>').get("v") == text


def test_a_robot_name_that_needs_escaping_round_trips_through_viewer_and_log(tmp_path: Path) -> None:
    log = tmp_path / "esc.log"
    name = 'R&D "bot" <1>'
    cfg = _short(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log))
    with serving(cfg) as (server, thread):
        viewer, _, _ = register_viewer("127.0.0.1", server.port)
        client = CRobLink(xml_attr(name), 0, port=server.port)
        assert server.sim.robots[1].name == name
        state = viewer.recv(65536)
        assert ET.fromstring(state.rstrip(b"\0")).get("Name") == name
        while client.readSensors().time < SIM_TIME:
            client.driveMotors(0.1, 0.1)
        thread.join(20)
        client.close()
        viewer.close()
    assert read_log(log).entries[0][1][0].name == name


def test_a_reply_with_a_lab_path_that_needs_escaping_parses_as_pclient_reads_it() -> None:
    params = parse_params(preset()[2]).replace(lab="R&D/C4-lab.xml", grid='g "1".xml')
    assert 'Lab="R&amp;D/C4-lab.xml"' in params_to_xml(params, 1)  # the log header's Parameters too
    data = (format_reply(params, 1) + "\0").encode()
    reply = ET.fromstring(data[:-1])  # pClient drops the last byte
    assert reply.find("Parameters").get("Lab") == "R&D/C4-lab.xml"  # type: ignore[union-attr]
    assert reply.find("Parameters").get("Grid") == 'g "1".xml'  # type: ignore[union-attr]


# --- floods and --host (issue 24 minor, major 6) -------------------------------------------------


def test_a_registration_flood_is_said_once(tmp_path: Path) -> None:
    """Two floods, each larger than what waits between two cycles, queued in the kernel before
    the cycle that reads them (so no timing decides whether registrations are dropped)."""
    err = io.StringIO()
    server = Server(c4_config(tmp_path, quiet=False), stderr=err)
    flood = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    flood.bind(("127.0.0.1", 0))
    try:
        for _ in range(2):
            for k in range(4 * PENDING_CAP):
                flood.sendto(f'<Robot Name="f{k}" Id="99"/>'.encode(), ("127.0.0.1", server.port))
            server.cycle()
        assert server.dropped_registrations > 0
    finally:
        flood.close()
        server.close()
    assert err.getvalue().count("registrations came faster than they are answered") == 1
    assert any("got no Reply" in line for line in server.summary())


def test_a_non_loopback_host_is_warned_about() -> None:
    assert reach_warning("127.0.0.1") is None and reach_warning("localhost") is None
    warning = reach_warning("0.0.0.0")
    assert warning is not None and "not a loopback address" in warning and "all its interfaces" in warning
    assert "192.0.2.7" in (reach_warning("192.0.2.7") or "")


def test_autostart_without_a_robot_says_once_what_it_waits_for(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(server_module, "NO_ROBOT_NOTICE_S", 0.0)  # the delay, without waiting for it
    err = io.StringIO()
    server = Server(c4_config(tmp_path, quiet=False, autostart=True), stderr=err)
    loop = threading.Thread(target=server.run, daemon=True)
    loop.start()
    try:
        assert wait_until(lambda: server.cycles > 5)
    finally:
        server.shutdown()
        loop.join(10)
    assert err.getvalue().count("0 of 1 robot(s) registered") == 1


def test_a_served_reply_and_log_carry_a_lab_path_with_an_ampersand(tmp_path: Path) -> None:
    """Issue 24 major 3 end to end: the Reply a robot gets and the log's header parse, and say
    the path as given."""
    log = tmp_path / "amp.log"
    cfg = _short(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log))
    cfg = replace(cfg, params=cfg.params.replace(lab="R&D/C4-lab.xml"))
    with serving(cfg) as (server, thread):
        client = CRobLink("amp", 0, port=server.port)  # parses the Reply as pClient does
        assert client.status == 0
        reply = ET.fromstring(client.raw_reply[:-1])
        assert reply.find("Parameters").get("Lab") == "R&D/C4-lab.xml"  # type: ignore[union-attr]
        while client.readSensors().time < SIM_TIME:
            client.driveMotors(0.1, 0.1)
        thread.join(20)
        client.close()
    assert read_log(log).params.lab == "R&D/C4-lab.xml"
