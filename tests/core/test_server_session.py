"""One game session (``ciberrato_gym.server.session``) driven by decoded messages, without a socket.

The messages in are parsed from the wire texts of spec §9 (registrations §9.2, Actions §9.3,
viewer commands §9.5); the messages out are what the session hands its clients, read back with
the protocol's parsers. Expectations: the cycle order and the Start/Stop timing of §2.2–§2.3,
the registration rules of §9.2, the viewer protocol of §9.5, the log of §10, the reference file
of §7.4 (against the real simulator's output), and the viewer-link and Start-before-any-robot
rules and the exit summary of docs/server.md. Time is injected: nothing sleeps.
"""

from __future__ import annotations

import io
import re
from collections import deque
from pathlib import Path
from typing import Any

from clients.harness import c4_config

from ciberrato_gym import protocol as P
from ciberrato_gym.formats import parse_grid, parse_lab
from ciberrato_gym.logread import read_log
from ciberrato_gym.physics.robot import Measures
from ciberrato_gym.physics.simulator import SimState
from ciberrato_gym.server.clock import Clock, Hearing
from ciberrato_gym.server.session import Session
from ciberrato_gym.server.transport import Complaints

ROBOT_ADDR = ("127.0.0.1", 40001)
VIEWER_ADDR = ("127.0.0.1", 40002)
START = b"<Start/>"
STOP = b"<Stop/>"
FORWARD = b'<Actions LeftMotor="0.1" RightMotor="0.1"/>'
MAX_VIEWERS = 8  # docs/server.md: at most 8 viewer links
VIEWER_IDLE_S = 10.0  # docs/server.md: a viewer silent this long gives way when all are taken


class FakePeer:
    """One client's link: decoded messages in, the texts sent to it recorded."""

    def __init__(self, addr: tuple[str, int], now: float) -> None:
        self.addr = addr
        self.inbox: deque[Any] = deque(maxlen=64)
        self.hearing = Hearing(now)
        self.dropped = 0
        self.refused = False
        self.sent: list[str] = []
        self.closed = False

    def send(self, text: str) -> None:
        self.sent.append(text)

    def measures(self) -> list[Measures]:
        return [P.parse_measures(P.encode(t)) for t in self.sent if t.startswith("<Measures")]


class FakePorts:
    """The session's ports without sockets: every link opened, closed or refused is noted."""

    port = 6000

    def __init__(self, clock: list[float]) -> None:
        self.clock = clock
        self.links: dict[tuple[str, int], FakePeer] = {}
        self.refused: list[tuple[str, int]] = []

    def open(self, addr: tuple[str, int], robot: bool) -> FakePeer:
        self.links[addr] = FakePeer(addr, self.clock[0])
        return self.links[addr]

    def close_link(self, link: FakePeer) -> None:
        link.closed = True

    def refuse(self, addr: tuple[str, int]) -> None:
        self.refused.append(addr)

    def watch(self, addr: tuple[str, int]) -> None:
        return None


class Game:
    """A session on the C4 preset with fake ports, a settable time and its stderr kept."""

    def __init__(self, tmp: Path, **changes: object) -> None:
        self.time = [100.0]
        self.config = c4_config(tmp, **changes)
        self.stderr = io.StringIO()
        clock = Clock(sync=self.config.sync, period_s=0.05, answer_timeout_s=1.0, silent_after_s=2.0)
        self.session = Session(self.config, Complaints(self.stderr), clock, now=lambda: self.time[0])
        self.ports = FakePorts(self.time)
        self.session.attach(self.ports)
        self.sim = self.session.sim

    def register(self, text: bytes, addr: tuple[str, int]) -> None:
        self.session.register(P.parse_registration(text), addr)

    def robot(self, name: str = "bot", addr: tuple[str, int] = ROBOT_ADDR) -> FakePeer:
        self.register(f'<Robot Name="{name}" Id="0"/>'.encode(), addr)
        self.session.cycle()
        return self.ports.links[addr]

    def viewer(self, addr: tuple[str, int] = VIEWER_ADDR) -> FakePeer:
        self.register(b"<View/>", addr)
        self.session.cycle()
        return self.ports.links[addr]

    def command(self, viewer: FakePeer, text: bytes) -> None:
        viewer.inbox.append(P.parse_viewer_command(text))

    def act(self, robot: FakePeer, text: bytes = FORWARD) -> None:
        robot.inbox.append(P.parse_actions(text))
        robot.hearing.datagram(self.time[0])


def test_a_registered_robot_gets_the_reply_then_measures_every_cycle_at_time_0(tmp_path: Path) -> None:
    game = Game(tmp_path)
    assert game.sim.state is SimState.INIT
    game.register(b'<Robot Name="bot" Id="0"></Robot>', ROBOT_ADDR)
    assert ROBOT_ADDR not in game.ports.links  # checked in during the next cycle (§2.2 step 3)
    game.session.cycle()
    robot = game.ports.links[ROBOT_ADDR]
    reply = P.parse_reply(P.encode(robot.sent[0]))
    assert reply.ok and reply.params is not None and reply.params.sim_time == game.config.params.sim_time
    assert game.sim.state is SimState.STOPPED  # §2.3: the first robot takes INIT to STOPPED
    assert sorted(game.sim.robots) == [1]  # Id 0: the first free grid slot (§9.2)
    for _ in range(3):
        game.session.cycle()
    assert [m.time for m in robot.measures()] == [0, 0, 0, 0]  # every cycle, while STOPPED too
    assert not any(m.start for m in robot.measures())


def test_refused_registrations_get_the_refused_reply_and_no_link(tmp_path: Path) -> None:
    game = Game(tmp_path)
    game.robot("first")
    game.register(b'<Robot Name="taken" Id="1"/>', ("127.0.0.1", 40011))  # slot 1 is taken
    game.register(b'<Robot Name="far" Id="2"/>', ("127.0.0.1", 40012))  # the C4 grid has one slot
    game.register(b'<Robot Name="" Id="0"/>', ("127.0.0.1", 40013))  # no name
    game.session.cycle()
    assert game.ports.refused == [("127.0.0.1", 40011), ("127.0.0.1", 40012), ("127.0.0.1", 40013)]
    assert sorted(game.ports.links) == [ROBOT_ADDR]


def test_a_viewer_start_is_seen_at_time_0_and_the_first_move_is_time_1(tmp_path: Path) -> None:
    game = Game(tmp_path)
    viewer, robot = game.viewer(), game.robot()
    assert P.parse_reply(P.encode(viewer.sent[0])).ok
    game.command(viewer, START)
    game.session.cycle()
    last = robot.measures()[-1]
    assert (last.time, last.start) == (0, True)  # §2.3: that step still sends Time=0, with Start="On"
    assert game.sim.state is SimState.RUNNING
    game.session.cycle()
    assert robot.measures()[-1].time == 1


def test_an_action_is_applied_in_the_next_move_and_persists(tmp_path: Path) -> None:
    game = Game(tmp_path, autostart=True)
    robot = game.robot()  # --autostart: running at the end of this cycle
    assert game.sim.state is SimState.RUNNING
    bot = game.sim.robots[1]
    game.session.cycle()
    still = (bot.x, bot.y)
    assert still == (3.0, 11.0)  # no input yet: no move (the C4 start, §7.3)
    game.act(robot)  # the answer to Measures 1
    game.session.cycle()
    assert robot.measures()[-1].time == 2 and bot.left.input == 0.1 and bot.right.input == 0.1
    moved = bot.x
    assert moved > still[0]  # facing east (Dir 0): the move of Time 2 used it
    game.session.cycle()  # no datagram: the last inputs are reused (§2.2)
    assert bot.x > moved


def test_stop_pauses_the_clock_and_measures_keep_coming(tmp_path: Path) -> None:
    game = Game(tmp_path, autostart=True)
    viewer, robot = game.viewer(), game.robot()
    game.session.cycle()
    game.command(viewer, STOP)
    game.session.cycle()
    assert game.sim.state is SimState.STOPPED
    paused = game.sim.time
    for _ in range(3):
        game.session.cycle()
    assert game.sim.time == paused and [m.time for m in robot.measures()[-3:]] == [paused] * 3
    game.command(viewer, START)
    game.session.cycle()
    game.session.cycle()
    assert game.sim.time == paused + 1


def test_viewers_get_the_lab_the_grid_and_one_state_per_robot_each_cycle(tmp_path: Path) -> None:
    game = Game(tmp_path)
    viewer = game.viewer()
    game.robot("watched")
    game.command(viewer, b"<LabReq/>")
    game.command(viewer, b"<GridReq/>")
    viewer.sent.clear()
    game.session.cycle()
    lab, grid = parse_lab(viewer.sent[0]), parse_grid(viewer.sent[1])
    assert lab.beacons == game.config.lab.beacons and len(lab.walls) == len(game.config.lab.walls)
    assert grid.positions == game.config.grid.positions
    states = [t for t in viewer.sent[2:] if t.startswith("<Robot")]
    assert len(states) == 1
    time, record = P.parse_viewer_robot(P.encode(states[0]))
    assert (time, record.name, record.id, record.pose[:2]) == (0, "watched", 1, (3.0, 11.0))


def test_remove_stops_a_robots_measures(tmp_path: Path) -> None:
    game = Game(tmp_path)
    viewer, robot = game.viewer(), game.robot()
    game.command(viewer, b'<Robot Id="1" Removed="Yes"/>')
    sent = len(robot.sent)
    game.session.cycle()
    assert robot.closed and not game.session.robots  # §2.2 step 6: no Measures to a removed robot
    assert len(robot.sent) == sent


def test_reset_removes_the_robots_and_tells_the_viewers(tmp_path: Path) -> None:
    game = Game(tmp_path)
    viewer, robot = game.viewer(), game.robot()
    game.command(viewer, b"<Reset/>")
    game.session.cycle()
    assert robot.closed and not game.sim.robots
    assert "<Restart/>" in viewer.sent  # §9.5: on reset viewers receive <Restart/>
    again = game.robot("again", ("127.0.0.1", 40003))  # the slot is free again
    assert P.parse_reply(P.encode(again.sent[0])).ok


def test_a_full_run_logs_every_running_step_and_the_summary_says_it(tmp_path: Path) -> None:
    log = tmp_path / "run.log"
    params = c4_config(tmp_path).params.replace(sim_time=5)
    game = Game(tmp_path, autostart=True, log_path=str(log), params=params)
    robot = game.robot()  # started at wall time 100 s
    for step in range(6):
        if step in (0, 2):  # answers to Measures 0 and 2
            game.act(robot)
        game.time[0] += 0.1
        game.session.cycle()
    assert game.sim.state is SimState.FINISHED
    game.session.cycle()
    assert [m.time for m in robot.measures()[-3:]] == [5, 5, 5]  # after FINISHED: the same Time (§2.2)
    game.session.close()
    entries = read_log(log).entries
    assert [t for t, _ in entries] == [0, 1, 2, 3, 4, 5]  # every step while RUNNING, and SimTime's
    assert [rows[0].action is not None for _, rows in entries] == [True, False, True, False, False, False]
    assert log.read_text().endswith("</Log>\n")
    summary = game.session.summary()
    assert re.fullmatch(r"robot 1 'bot': 5 cycles, \w+, score -?\d+, \d+ collisions?", summary[0])
    assert summary[1] == "5 cycles in 0.50 s of wall time (10 cycles/s)"
    assert summary[-1] == f"wrote {log}"


def test_the_first_start_writes_the_reference_file(tmp_path: Path, shared_dir: Path) -> None:
    game = Game(tmp_path, autostart=True, scoring=3)
    game.robot()
    expected = (shared_dir / "reference-outputs" / "rmi-2425-C4-planning.out").read_text()
    assert (tmp_path / "planning.out").read_text() == expected  # §7.4, as the real simulator wrote it
    assert game.session.summary()[-1] == f"wrote {tmp_path / 'planning.out'}"


def test_sync_mode_keeps_a_start_that_comes_before_any_robot(tmp_path: Path) -> None:
    game = Game(tmp_path, sync=True)
    viewer = game.viewer()
    game.command(viewer, START)
    for _ in range(3):
        game.session.cycle()
    assert game.sim.state is SimState.STOPPED and game.sim.time == 0
    game.robot()
    assert game.sim.state is SimState.RUNNING  # started in the cycle the first robot registered
    assert "the run starts when the first robot registers" in game.stderr.getvalue()


def test_real_time_starts_without_robots_and_refuses_a_late_one(tmp_path: Path) -> None:
    game = Game(tmp_path)
    viewer = game.viewer()
    game.command(viewer, START)
    game.session.cycle()
    game.session.cycle()
    assert game.sim.state is SimState.RUNNING and game.sim.time == 1
    game.register(b'<Robot Name="late" Id="0"/>', ROBOT_ADDR)
    game.session.cycle()
    assert game.ports.refused == [ROBOT_ADDR]  # §9.2: registrations are locked while running


def test_a_ninth_viewer_is_refused_until_one_has_been_silent_for_10_s(tmp_path: Path) -> None:
    game = Game(tmp_path)
    viewers = []
    for k in range(MAX_VIEWERS):  # registered one second apart
        game.time[0] += 1.0
        viewers.append(game.viewer(("127.0.0.1", 41000 + k)))
    game.time[0] += 1.0
    again = game.viewer(("127.0.0.1", 41000))  # the same address: the same link, the Reply again
    assert again is viewers[0] and len(again.sent) == 2 and len(game.session.viewers) == MAX_VIEWERS
    late = ("127.0.0.1", 42000)
    game.register(b"<View/>", late)
    game.session.cycle()
    assert game.ports.refused == [late]  # the quietest (the second) was heard 8 s ago
    game.time[0] = viewers[1].hearing.last_heard + VIEWER_IDLE_S + 0.5
    game.register(b"<View/>", late)
    game.session.cycle()
    assert late in game.ports.links and len(game.session.viewers) == MAX_VIEWERS
    assert [v.closed for v in viewers] == [k == 1 for k in range(MAX_VIEWERS)]  # the one silent longest
