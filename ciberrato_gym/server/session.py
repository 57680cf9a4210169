"""One game session of the server: what happens in a cycle, in the order of spec §2.2, without
a socket.

A :class:`Session` takes decoded messages in (registrations, each robot's Actions and each
viewer's commands, in its clients' inboxes) and sends messages out through its clients'
``send``; its :class:`Ports` open and close the clients' private links. Per cycle: hand the
actions to the :class:`~ciberrato_gym.physics.simulator.Simulator`, note the log entry's first
half, check in registrations, run viewer commands (Start, Stop, LabReq, GridReq, Remove,
Reset), ``step()``, apply Start/Stop (they take effect at the end of the cycle, as in the
original, §2.3), send Measures and viewer states, write the log (§10). It also writes the
reference file at the first Start (§7.4) and keeps what the exit summary says.
:mod:`.transport` gives it real sockets; tests give it fake ones.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from .. import protocol as P
from ..formats.grid import grid_to_xml
from ..formats.lab import lab_to_xml
from ..formats.params import params_to_xml
from ..physics.robot import Action, Measures, Robot, RobotState
from ..physics.simulator import RegistrationError, SimState, Simulator
from ..scoring.live import make_scorer
from ..scoring.reference import reference_file
from .clock import ANSWERING_STATES, Clock, Hearing, Watch
from .config import ServerConfig
from .log import LogWriter, action_line, record_body, record_head
from .transport import PENDING_CAP

MAX_VIEWERS = 8
NO_ROBOT_NOTICE_S = 5.0  # --autostart and still no robot after this long: say what is awaited
VIEWER_IDLE_S = 10.0  # a viewer silent this long gives its link to a new one when all are taken
PCLIENT_REPLY_BYTES = 1024  # pClient's recvfrom size for the Reply
LOOPBACK_PREFIX = "127."


class Notices(Protocol):
    """Warnings (rate-limited) and notices for the user (:class:`~.transport.Complaints`)."""

    def __call__(self, message: str) -> None: ...

    def say(self, text: str) -> None: ...


class Peer(Protocol):
    """One client as the session sees it: decoded messages in, text out."""

    addr: tuple[str, int]
    inbox: deque[Any]  # decoded Actions (robot) or ViewerCommands (viewer), oldest first
    hearing: Hearing
    dropped: int  # datagrams dropped because the inbox was full
    refused: bool  # nobody listens at ``addr`` any more

    def send(self, text: str) -> None: ...


class Ports(Protocol):
    """Where the session's clients come from (:class:`~.transport.Transport`, or a fake)."""

    @property
    def port(self) -> int: ...

    def open(self, addr: tuple[str, int], robot: bool) -> Peer: ...

    def close_link(self, link: Any) -> None: ...

    def refuse(self, addr: tuple[str, int]) -> None: ...

    def watch(self, addr: tuple[str, int]) -> Watch | None: ...


class Session:
    """The simulator, its clients and its files; ``attach`` the ports, then ``cycle()``."""

    ports: Ports

    def __init__(
        self,
        config: ServerConfig,
        complain: Notices,
        clock: Clock,
        now: Callable[[], float] = time.monotonic,
    ) -> None:
        self.config, self.complain, self.clock, self.now = config, complain, clock, now
        # Built with the grid so that a lab the mode cannot score (no loop in modes 1/4/7, a
        # beacon off the line network in mode 6) is refused now, not at the Start (§8.5.2, §8.5.6).
        scorer = make_scorer(config.scoring, config.lab, config.params, grid=config.grid, order=config.loop_order)
        self._slot1_reference = reference_file(config.scoring, config.lab, config.grid)  # reused at the Start
        # line_sensor=True: the original computes (and flips, §5.7) the line sensor in every lab
        self.sim = Simulator(
            config.lab,
            config.grid,
            config.params,
            seed=config.seed,
            gps_offset=config.gps_offset,
            scorer=scorer,
            line_sensor=True,
        )
        self.robots: dict[int, Peer] = {}
        self.viewers: list[Peer] = []
        self.registrations: deque[tuple[P.Registration, tuple[str, int]]] = deque(maxlen=PENDING_CAP)
        self.log: LogWriter | None = None
        self._log_done = False
        self._last_measures: dict[int, Measures] = {}
        self._start_pending = self._stop_pending = self._autostarted = False
        self._resets = 0
        self.cycles = 0  # steps performed since start-up
        self.written: list[str] = []  # files written, for the summary
        self._run_began: float | None = None  # wall time of the first Start, and of the end
        self._run_ended: float | None = None
        self._told_waiting = False
        self._held_start = False  # a Start that came before any robot (hold_start)
        self.silent: dict[int, int] = {}  # robot id -> the cycle since which it was silent (summary)
        self.exited: dict[int, int] = {}  # robot id -> the cycle at which /proc saw its process exit
        self.dropped_registrations = 0
        self._told_dropped = False
        self._born = now()
        self._told_no_robot = False

    def attach(self, ports: Ports) -> None:
        self.ports = ports

    def register(self, reg: P.Registration, addr: tuple[str, int]) -> None:
        """A decoded registration from ``addr``: checked in at the next cycle (§2.2 step 3)."""
        if len(self.registrations) == self.registrations.maxlen:
            self.dropped_registrations += 1  # the oldest waiting one gets no Reply
        self.registrations.append((reg, addr))

    def answering(self) -> list[tuple[RobotState, Hearing]]:
        """Each robot's state and what was heard from it, for the sync clock (both change only in a
        cycle: the list holds while the server waits for answers)."""
        robots = self.sim.robots
        return [(robots[rid].state, link.hearing) for rid, link in self.robots.items() if rid in robots]

    def close(self) -> None:
        """End the log and close every client's link."""
        if self.log is not None:
            self.log.close()
            self.log = None
        for link in [*self.robots.values(), *self.viewers]:
            self.ports.close_link(link)
        self.robots.clear()
        self.viewers.clear()

    # --- one cycle ---------------------------------------------------------------------------

    def cycle(self) -> None:
        """One simulator cycle on the messages already in the inboxes (§2.2)."""
        arrived = self._queue_actions()
        heads = self._log_heads() if self.log is not None and self.sim.state is SimState.RUNNING else None
        was_running = self.sim.state is SimState.RUNNING
        self._check_in()
        self._view_commands()
        self.sim.step()
        self.cycles += 1
        self._apply_buttons()
        self._send_measures()
        self._send_views()
        self._write_log(heads, arrived, was_running)
        if was_running and self.sim.state is SimState.FINISHED:
            self._run_ended = self.now()
        if self.sim.state is SimState.RUNNING:
            self._note_silence()
        self._note_dropped_registrations()
        self._note_no_robot()

    def _note_no_robot(self) -> None:
        """Once: --autostart has waited ``NO_ROBOT_NOTICE_S`` for a robot (an agent started too early,
        before the port was bound, has lost its one registration)."""
        cfg = self.config
        if self._told_no_robot or not cfg.autostart or self._autostarted or self.sim.time:
            return
        if self.now() - self._born >= NO_ROBOT_NOTICE_S:
            self._told_no_robot = True
            self.complain.say(
                f"{len(self.robots)} of {cfg.autostart_robots} robot(s) registered after {NO_ROBOT_NOTICE_S:g} s; "
                f"waiting on {cfg.host}:{self.ports.port} (an agent started before serve listened must be restarted)"
            )

    def _note_silence(self) -> None:
        """Say once that a running robot fell silent (or that its process exited), with its cycle."""
        now = self.now()
        for rid, link in self.robots.items():
            robot = self.sim.robots.get(rid)
            if robot is None or robot.state not in ANSWERING_STATES:
                continue
            heard = link.hearing
            if heard.gone and rid not in self.exited:
                self.exited[rid] = heard.last_cycle
                last = heard.last_cycle
                self.complain.say(f"robot {rid} {robot.name!r}: agent process exited (last heard at cycle {last})")
            elif heard.silent_since is None and not heard.gone and self.clock.is_silent(heard, now):
                heard.silent_since = self.silent[rid] = heard.last_cycle
                gap = self.config.silent_after_s
                self.complain.say(
                    f"robot {rid} {robot.name!r} silent since cycle {heard.last_cycle} (nothing for {gap:g} s); "
                    "it is not waited for until it speaks again"
                )

    def _note_dropped_registrations(self) -> None:
        if self.dropped_registrations and not self._told_dropped:
            self._told_dropped = True
            self.complain.say(
                f"registrations came faster than they are answered: {self.dropped_registrations} got no Reply "
                f"(at most {PENDING_CAP} wait between two cycles; said once)"
            )

    def _queue_actions(self) -> dict[int, set[str]]:
        """Hand every robot's datagrams to the core; returns, per robot that sent any, the LEDs set."""
        arrived: dict[int, set[str]] = {}
        for rid, link in self.robots.items():
            if not link.inbox:
                continue
            leds = arrived.setdefault(rid, set())
            heard = link.hearing
            heard.last_cycle = self.sim.time
            if heard.silent_since is not None:
                heard.silent_since = None
                self.silent.pop(rid, None)
                self.complain.say(f"robot {rid} speaks again at cycle {self.sim.time}")
            while link.inbox:
                action: Action = link.inbox.popleft()
                leds.update(name for attr, name in P.LED_FIELDS if getattr(action, attr) is not None)
                self.sim.queue_action(rid, action)
            if link.dropped:
                self.complain(f"robot {rid} flooded the server: {link.dropped} datagrams dropped")
                link.dropped = 0
        return arrived

    # --- check-in ----------------------------------------------------------------------------

    def _check_in(self) -> None:
        while self.registrations:
            reg, addr = self.registrations.popleft()
            if reg.kind == "robot":
                self._register_robot(reg, addr)
            elif reg.kind == "view":
                self._register_viewer(addr)
            else:
                self.complain(f"refused a {reg.kind} registration from {addr[0]}:{addr[1]} (not supported)")
                self.ports.refuse(addr)
        cfg = self.config
        if cfg.autostart and not self._autostarted and len(self.robots) >= cfg.autostart_robots:
            self._autostarted = self._start_pending = True
        if self._held_start and self.robots:
            self._held_start, self._start_pending = False, True
            self.complain.say("the Start that came before any robot now starts the run")

    def _register_viewer(self, addr: tuple[str, int]) -> None:
        """One link per address: a re-registration gets the Reply again from its existing link; a
        link whose client is gone (ICMP unreachable) is freed; when all are taken, the one silent
        longest (at least ``VIEWER_IDLE_S``) gives way, so one-shot ``<View/>`` senders cannot lock
        real viewers out."""
        self._free_gone_viewers()
        link = next((v for v in self.viewers if v.addr == addr), None)
        if link is None and len(self.viewers) >= MAX_VIEWERS:
            idle = min(self.viewers, key=lambda v: v.hearing.last_heard)
            if self.now() - idle.hearing.last_heard < VIEWER_IDLE_S:
                self.complain(f"refused a view registration from {addr[0]}:{addr[1]} (at most {MAX_VIEWERS} viewers)")
                self.ports.refuse(addr)
                return
            self.viewers.remove(idle)
            self.ports.close_link(idle)
        if link is None:
            link = self.ports.open(addr, robot=False)
            self.viewers.append(link)
        link.hearing.last_heard = self.now()  # a registration is a sign of life
        link.send(P.format_reply(self.sim.params, len(self.sim.lab.beacons)))
        if self.sim.state is SimState.INIT:
            self.sim.state = SimState.STOPPED  # §2.3: the first robot or viewer; a Start is accepted now
        self._open_log()

    def _free_gone_viewers(self) -> None:
        for link in [v for v in self.viewers if v.refused]:
            self.viewers.remove(link)
            self.ports.close_link(link)

    def _register_robot(self, reg: P.Registration, addr: tuple[str, int]) -> None:
        if not reg.name.strip():
            self.complain(f"refused a robot without a Name from {addr[0]}:{addr[1]} (<Robot Name=... Id=...>)")
            self.ports.refuse(addr)
            return
        try:
            robot = self.sim.add_robot(reg.name, reg.robot_id, reg.ir_angles_deg)
        except (RegistrationError, ValueError) as err:
            self.complain(f"refused robot {reg.name!r} Id {reg.robot_id}: {err}")
            self.ports.refuse(addr)
            return
        link = self.ports.open(addr, robot=True)
        link.hearing.quiet = self.clock.quiet
        cfg = self.config
        if cfg.sync and cfg.sync_proc and cfg.sync_settle_ms <= 0 and addr[0].startswith(LOOPBACK_PREFIX):
            link.hearing.watch = self.ports.watch(addr)
        self.robots[robot.id] = link
        reply = P.format_reply(self.sim.params, len(self.sim.lab.beacons))
        if len(reply) >= PCLIENT_REPLY_BYTES:
            self.complain(f"the Reply is {len(reply)} bytes: pClient reads only {PCLIENT_REPLY_BYTES} (long Lab path?)")
        link.send(reply)
        self._open_log()
        if not cfg.autostart and self.sim.state is SimState.STOPPED and not self._told_waiting:
            self._told_waiting = True
            how = "a Viewer's Start button, or restart with --autostart"
            self.complain.say(f"robot {robot.id} {robot.name!r} registered; waiting for Start ({how})")

    # --- viewer commands ---------------------------------------------------------------------

    def _view_commands(self) -> None:
        for link in list(self.viewers):
            while link.inbox:
                cmd: P.ViewerCommand = link.inbox.popleft()
                self._view_command(link, cmd)

    def _view_command(self, link: Peer, cmd: P.ViewerCommand) -> None:
        if cmd.kind == "Start":
            if self.config.sync and self.config.hold_start and not self.robots and self.sim.time == 0:
                self._hold_start()
            else:
                self._start_pending = True
        elif cmd.kind == "Stop":
            self._stop_pending = True
        elif cmd.kind == "LabReq":
            link.send(lab_to_xml(self.sim.lab, expand=True))
        elif cmd.kind == "GridReq":
            link.send(grid_to_xml(self.sim.grid))
        elif cmd.kind == "Remove":
            self.sim.remove_robot(cmd.robot_id)
        elif cmd.kind == "Reset":
            self._reset()

    def _hold_start(self) -> None:
        """Sync mode, a Start before any robot: kept until the first robot registers, so the clock
        does not race through the run with nobody to drive (issue 19). In real time the run starts,
        as in the original, and a robot that registers later is refused."""
        if not self._held_start:
            self._held_start = True
            self.complain.say("Start before any robot registered: the run starts when the first robot registers")

    def _reset(self) -> None:
        """Remove all robots (their clients stop receiving Measures), redraw GPS, tell viewers."""
        self._resets += 1
        seed = None if self.config.seed is None else self.config.seed + self._resets
        self.sim.reset(seed)
        for link in self.robots.values():
            self.ports.close_link(link)
        self.robots.clear()
        self._last_measures.clear()
        if self.log is not None:  # the original opens a file dialog here; we end the log instead
            self.log.close()
            self.log = None
        self._start_pending = self._stop_pending = self._autostarted = self._held_start = False
        for viewer in self.viewers:
            viewer.send(P.RESTART)

    def _apply_buttons(self) -> None:
        if self._stop_pending:
            self.sim.stop()
        if self._start_pending and self.sim.state is SimState.STOPPED:
            first = self.sim.time == 0
            self.sim.start()
            now = self.now()
            self.clock.started(now)
            if first and self.sim.state is SimState.RUNNING:
                self._run_began = now
                self._write_reference_files()
        self._start_pending = self._stop_pending = False

    # --- files and the summary -----------------------------------------------------------------

    def _write_reference_files(self) -> None:
        """mapping.out (``--scoring`` 2, 5) or planning.out (3, 6), as the robot first runs (§7.4),
        from the first registered robot's grid slot."""
        if not self.robots:
            return
        first = min(self.robots)
        slot = self.sim.grid.positions[first - 1]
        made = (
            self._slot1_reference if first == 1 else reference_file(self.config.scoring, self.sim.lab, (slot.x, slot.y))
        )
        if made is None:
            return
        name, text = made
        path = self.config.workdir / name
        try:
            path.write_text(text)
        except OSError as err:
            self.complain(f"cannot write {name}: {err}")
            return
        if str(path) not in self.written:  # for the exit summary
            self.written.append(str(path))

    def summary(self) -> list[str]:
        """One line per robot (cycles, state, score, collisions), then the files written."""
        lines = [
            f"robot {r.id} {r.name!r}: {self.sim.time} cycles, {r.state.value}, score {r.score.score}, "
            f"{r.collisions} collision{'' if r.collisions == 1 else 's'}"
            for r in sorted(self.sim.robots.values(), key=lambda r: r.id)
        ]
        if not lines:
            lines.append("no robot registered")
        if self._run_began is not None:
            seconds = (self._run_ended or self.now()) - self._run_began
            rate = f" ({self.sim.time / seconds:,.0f} cycles/s)" if seconds > 0 and self.sim.time else ""
            lines.append(f"{self.sim.time} cycles in {seconds:.2f} s of wall time{rate}")
        for rid, cycle in sorted(self.exited.items()):
            lines.append(f"robot {rid}: its agent's process exited during the run (last heard at cycle {cycle})")
        for rid, cycle in sorted(self.silent.items()):
            if rid not in self.exited:
                lines.append(f"robot {rid}: silent since cycle {cycle} (nothing for {self.config.silent_after_s:g} s)")
        if self.dropped_registrations:
            lines.append(f"{self.dropped_registrations} registration(s) got no Reply (too many at once)")
        if self.clock.timeouts:
            lines.append(
                f"{self.clock.timeouts} cycle(s) waited the whole --sync-timeout for an answer "
                "(an agent that is slow, dead, or never waits in a receive: see --sync-settle)"
            )
        lines.append("wrote " + ", ".join(self.written) if self.written else "wrote no files")
        return lines

    # --- messages out --------------------------------------------------------------------------

    def _send_measures(self) -> None:
        for rid, link in list(self.robots.items()):
            robot = self.sim.robots.get(rid)
            if robot is None or robot.state is RobotState.REMOVED:
                self.ports.close_link(link)
                del self.robots[rid]
        for link in self.robots.values():  # before any send: two robots may share one process
            if link.hearing.watch is not None:
                link.hearing.watch.snapshot()
        for rid, link in self.robots.items():
            m = self.sim.measures(rid)
            self._last_measures[rid] = m
            link.hearing.measures_sent()
            link.send(P.format_measures(m))

    def _send_views(self) -> None:
        self._free_gone_viewers()
        if not self.viewers:
            return
        states = [P.format_viewer_robot(r, self.sim.time) for r in self.sim.active_robots()]
        for viewer in self.viewers:
            for text in states:
                viewer.send(text)

    # --- the log -----------------------------------------------------------------------------

    def _open_log(self) -> None:
        path = self.config.log_path
        if path is None or self.log is not None or self._log_done:
            return
        self._log_done = True
        p = self.sim.params
        header = params_to_xml(p, len(self.sim.lab.beacons)) + lab_to_xml(self.sim.lab, expand=True)
        try:
            self.log = LogWriter(path, header + grid_to_xml(self.sim.grid))
            self.written.append(str(path))
        except OSError as err:
            self.complain(f"cannot open the log {path}: {err}")

    def _sorted_robots(self) -> list[Robot]:
        return sorted(self.sim.active_robots(), key=lambda r: r.id)

    def _log_heads(self) -> tuple[int, list[_Head]]:
        """The first half of this cycle's entry: pose, scores, state, compass before the move."""
        last = self._last_measures
        rows = [_Head(r.id, record_head(r), last.get(r.id), r.compass, r.state) for r in self._sorted_robots()]
        return self.sim.time, rows

    def _write_log(
        self, heads: tuple[int, list[_Head]] | None, arrived: dict[int, set[str]], was_running: bool
    ) -> None:
        if self.log is None:
            return
        if heads is not None:
            cycle, rows = heads
            records = []
            for h in rows:
                robot = self.sim.robots[h.robot_id]
                action = action_line(robot, arrived[h.robot_id]) if h.robot_id in arrived else ""
                records.append(h.text + action + record_body(h.measures, h.compass, robot))
            self.log.entry(cycle, records)
        if was_running and self.sim.state is SimState.FINISHED:  # the final entry, without Action
            states = {h.robot_id: h.state for h in heads[1]} if heads else {}
            records = [
                record_head(r, states.get(r.id)) + record_body(self._last_measures.get(r.id), r.compass, r)
                for r in self._sorted_robots()
            ]
            self.log.entry(self.sim.time, records)


@dataclass(frozen=True)
class _Head:
    """One robot's log record as it stood before the move."""

    robot_id: int
    text: str
    measures: Measures | None
    compass: int
    state: RobotState
