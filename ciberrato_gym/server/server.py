"""The UDP simulator loop: one :class:`Simulator` cycle per tick in the order of spec §2.2.

Per cycle: read every pending datagram, hand actions to the core, note the log entry's first
half, check in registrations, run viewer commands, ``step()``, apply Start/Stop (they take
effect at the end of the cycle, as in the original), send Measures and viewer states, write
the log. Between cycles it waits for the next ``CycleTime`` tick (realtime) or, in sync mode,
until every running robot has finished answering its last Measures (the rule is in
:mod:`.answers`), at most the answer timeout.
"""

from __future__ import annotations

import contextlib
import os
import selectors
import socket
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from .. import protocol as P
from ..constants import DEFAULT_PORT
from ..formats.grid import Grid, grid_to_xml
from ..formats.lab import Lab, lab_to_xml
from ..formats.params import SimParams, params_to_xml
from ..physics.robot import Action, Measures, Robot, RobotState
from ..physics.simulator import RegistrationError, SimState, Simulator
from ..scoring.live import make_scorer
from ..scoring.reference import reference_file
from .answers import ProcessWatch, QuietPeriod, Verdict
from .defaults import AUTOSTART_ROBOTS, DEFAULT_HOST, GRACE_S, SYNC_ANSWER_TIMEOUT_MS, SYNC_SILENCE_S
from .listen import bind_public
from .log import LogWriter, action_line, record_body, record_head

RECV_BYTES = 4096  # larger than every input limit, so oversized datagrams are seen and refused
PENDING_CAP = 64  # parsed datagrams kept per client between two cycles (oldest dropped)
DRAIN_CAP = 256  # datagrams read from one socket per wake-up
MAX_VIEWERS = 8
NO_ROBOT_NOTICE_S = 5.0  # --autostart and still no robot after this long: say what is awaited
VIEWER_IDLE_S = 10.0  # a viewer silent this long gives its link to a new one when all are taken
PCLIENT_REPLY_BYTES = 1024  # pClient's recvfrom size for the Reply
ANSWERING_STATES = (RobotState.RUNNING, RobotState.RETURNING, RobotState.WAITING)  # must answer each Measures
POLL_FIRST_S, POLL_MAX_S = 0.00002, 0.004  # how often /proc is asked while an answer is owed
LOOPBACK_PREFIX = "127."
YIELDS_AFTER_DATAGRAM = 20  # /proc checks right after a datagram, each after a sched_yield


@dataclass
class ServerConfig:
    """Everything ``ciberrato-gym serve`` can be told (see ``docs/server.md``)."""

    lab: Lab
    grid: Grid
    params: SimParams
    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    scoring: int = 0
    loop_order: str | None = None  # the C1 turn order (§8.1); None: the mode's (scoring.modes.MODES)
    log_path: str | None = None
    sync: bool = False
    sync_timeout_ms: float | None = None  # None: SYNC_ANSWER_TIMEOUT_MS
    silent_after_s: float = SYNC_SILENCE_S  # sync mode stops waiting for a robot silent this long
    sync_settle_ms: float = 0.0  # > 0: a fixed quiet period after the last datagram replaces the rule
    sync_proc: bool = True  # ask /proc whether a local agent has finished answering
    autostart: bool = False
    autostart_robots: int = AUTOSTART_ROBOTS
    exit_on_finish: bool = False
    grace_s: float = GRACE_S
    max_seconds: float | None = None
    seed: int | None = None
    gps_offset: tuple[float, float] | None = None  # None: drawn per run, as the original
    workdir: Path = field(default_factory=Path.cwd)
    quiet: bool = False
    hold_start: bool = True  # sync mode: a Start before any robot is kept until the first one registers


class Complaints:
    """Rate-limited warnings on stderr: at most ``burst`` per ``interval`` seconds."""

    def __init__(
        self, stream: TextIO | None = None, burst: int = 10, interval: float = 5.0, quiet: bool = False
    ) -> None:
        self.stream, self.burst, self.interval, self.quiet = stream or sys.stderr, burst, interval, quiet
        self.total = 0
        self._window_start, self._in_window, self._suppressed = time.monotonic(), 0, 0

    def __call__(self, message: str) -> None:
        self.total += 1
        now = time.monotonic()
        if now - self._window_start >= self.interval:
            if self._suppressed:
                self._print(f"({self._suppressed} similar messages suppressed)")
            self._window_start, self._in_window, self._suppressed = now, 0, 0
        if self._in_window < self.burst:
            self._in_window += 1
            self._print(message)
        else:
            self._suppressed += 1

    def say(self, text: str) -> None:
        """A notice for the user (not rate-limited, silenced by ``--quiet``)."""
        self._print(text)

    def _print(self, text: str) -> None:
        if not self.quiet:
            print(f"ciberrato-gym serve: {text}", file=self.stream, flush=True)


class _Link:
    """One client's private socket (§9.1): Reply and all later traffic use it."""

    def __init__(self, host: str, addr: tuple[str, int], parse: Callable[[bytes], Any]) -> None:
        self.addr = addr
        self.parse = parse
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, 0))
        self.sock.connect(addr)  # only this client's datagrams are read from it
        self.sock.setblocking(False)
        self.inbox: deque[Any] = deque(maxlen=PENDING_CAP)
        self.answers = 0  # valid datagrams since the last Measures
        self.answered_last = False  # it answered the Measures before the last one
        self.last_heard = time.monotonic()
        self.dropped = 0
        self.watch: ProcessWatch | None = None
        self.gone = False  # /proc saw the agent's process exit
        self.quiet: QuietPeriod | None = None  # robots: gaps inside answers are noted here
        self.last_cycle = 0  # the simulator's Time when its last datagram was applied
        self.silent_since: int | None = None  # the last cycle it was heard in, while it is silent
        self.refused = False  # the kernel said nobody listens there any more (ICMP unreachable)

    def send(self, text: str) -> None:
        try:
            self.sock.send(P.encode(text))
        except ConnectionRefusedError:  # ICMP port unreachable: the client's socket is closed
            self.refused = True
        except OSError:  # a full buffer: go on
            pass

    def drain(self, complain: Callable[[str], None]) -> None:
        for _ in range(DRAIN_CAP):
            try:
                data = self.sock.recv(RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionRefusedError:
                self.refused = True
                return
            except OSError:
                return
            try:
                item = self.parse(data)
            except P.ProtocolError as err:
                complain(f"ignored datagram from {self.addr[0]}:{self.addr[1]}: {err}")
                continue
            if len(self.inbox) == self.inbox.maxlen:
                self.dropped += 1
            self.inbox.append(item)
            now = time.monotonic()
            if self.answers and self.quiet is not None:
                self.quiet.gap(now - self.last_heard)
            self.answers += 1
            self.last_heard = now

    def close(self) -> None:
        self.sock.close()
        if self.watch is not None:
            self.watch.close()


class Server:
    """A CiberRato simulator over UDP; ``run()`` until finished, ``shutdown()`` from another thread."""

    def __init__(self, config: ServerConfig, stderr: TextIO | None = None, sock: socket.socket | None = None) -> None:
        """``sock``: the public port already bound (``bind_public``), so that registrations sent
        while the world is built wait in the kernel's queue and are answered in the first cycle."""
        self.config = config
        self.complain = Complaints(stderr, quiet=config.quiet)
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
        self.sock = sock if sock is not None else bind_public(config.host, config.port)
        self.sock.setblocking(False)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.sock, selectors.EVENT_READ, None)
        self.robots: dict[int, _Link] = {}
        self.viewers: list[_Link] = []
        self.registrations: deque[tuple[P.Registration, tuple[str, int]]] = deque(maxlen=PENDING_CAP)
        self.log: LogWriter | None = None
        self._log_done = False
        self._last_measures: dict[int, Measures] = {}
        self._stop = threading.Event()
        self._start_pending = self._stop_pending = self._autostarted = False
        self._resets = 0
        self._finished_at: float | None = None
        self._next_tick = time.monotonic()
        self.quiet = QuietPeriod()  # the clock rule's quiet period, shared by all robots
        self._poll = POLL_FIRST_S
        self.cycles = 0  # steps performed since start-up
        self.written: list[str] = []  # files written, for the summary
        self.timeouts = 0  # sync cycles that waited the whole answer timeout
        self._run_began: float | None = None  # wall time of the first Start, and of the end
        self._run_ended: float | None = None
        self._told_waiting = False
        self._closed = False
        self._held_start = False  # a Start that came before any robot (hold_start)
        self._run_resumed = time.monotonic()  # the last Start: silence is counted from it
        self.silent: dict[int, int] = {}  # robot id -> the cycle since which it was silent (summary)
        self.exited: dict[int, int] = {}  # robot id -> the cycle at which /proc saw its process exit
        self.dropped_registrations = 0
        self._told_dropped = False
        self._born = time.monotonic()
        self._told_no_robot = False

    @property
    def port(self) -> int:
        """The public registration port (useful with ``port=0``)."""
        return self.sock.getsockname()[1]

    # --- run ---------------------------------------------------------------------------------

    def run(self) -> int:
        """Serve until shut down, the run finished (with ``exit_on_finish``) or ``max_seconds``."""
        began = time.monotonic()
        self._next_tick = began
        try:
            while not self._stop.is_set():
                self.cycle()
                if self._should_exit(began):
                    break
                self._wait()
        finally:
            self.close()
        return 0

    def shutdown(self) -> None:
        self._stop.set()

    @property
    def stopping(self) -> bool:
        """``shutdown()`` was called (or the run loop has ended)."""
        return self._stop.is_set() or self._closed

    def close(self) -> None:
        """End the log and close every socket (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self.log is not None:
            self.log.close()
            self.log = None
        for link in [*self.robots.values(), *self.viewers]:
            self._forget(link)
        self.robots.clear()
        self.viewers.clear()
        self.sel.unregister(self.sock)
        self.sock.close()
        self.sel.close()

    def _should_exit(self, began: float) -> bool:
        now = time.monotonic()
        limit = self.config.max_seconds
        if limit is not None and now - began >= limit:
            return True
        if not (self.config.exit_on_finish and self.sim.state is SimState.FINISHED):
            self._finished_at = None
            return False
        if self._finished_at is None:
            self._finished_at = now
        return now - self._finished_at >= self.config.grace_s

    def _wait(self) -> None:
        if self.config.sync and self.sim.state is SimState.RUNNING:
            self._wait_for_answers()
            self._next_tick = time.monotonic()
            return
        now = time.monotonic()
        period = self.sim.params.cycle_time / 1000.0
        self._next_tick = max(self._next_tick + period, now)  # late: skip the missed ticks, do not burst
        while not self._stop.is_set() and (now := time.monotonic()) < self._next_tick:
            self._pump(self._next_tick - now)

    def _wait_for_answers(self) -> None:
        """Sync mode: read until every robot has finished answering, at most the answer timeout."""
        timeout = self.config.sync_timeout_ms
        deadline = time.monotonic() + (SYNC_ANSWER_TIMEOUT_MS if timeout is None else timeout) / 1000.0
        self._poll, yields = POLL_FIRST_S, 0
        while not self._stop.is_set():
            now = time.monotonic()
            wake = self._owed_until(now)
            if wake is None:
                break
            if now >= deadline:
                self.timeouts += 1
                break
            if yields:  # just after a datagram: let the agent, maybe on this CPU, reach its recv
                yields -= 1
                os.sched_yield()
                heard = self._pump(0.0)
            else:
                heard = self._pump(min(wake, deadline) - now)
            if heard:
                self._poll, yields = POLL_FIRST_S, YIELDS_AFTER_DATAGRAM
            elif not yields:
                self._poll = min(2.0 * self._poll, POLL_MAX_S)  # back off while the agent thinks
        self.quiet.answer_done()

    def _owed_until(self, now: float) -> float | None:
        """None if no robot owes an answer; else when to look again (or on the next datagram)."""
        wake: float | None = None
        for rid, link in self.robots.items():
            robot = self.sim.robots.get(rid)
            if robot is None or not self._waited_for(robot, link):
                continue
            until = self._answer_owed(link, now)
            if until is not None:
                wake = until if wake is None else min(wake, until)
        return wake

    @staticmethod
    def _waited_for(robot: Robot, link: _Link) -> bool:
        """Sync mode waits for the answers of a robot that must answer (Running, Returning,
        Waiting), and of a Finished one that still answers: its datagrams no longer move it, but
        its LEDs are logged (§10), so they must land in the cycle they answer. A Finished robot
        that sent nothing in answer to the Measures before is not waited for (its agent is done)."""
        if robot.state in ANSWERING_STATES:
            return True
        return robot.state is RobotState.FINISHED and link.answered_last

    def _answer_owed(self, link: _Link, now: float) -> float | None:
        """None if ``link`` has answered its last Measures, else when to look again (§2.2)."""
        if link.gone:
            return None
        if link.watch is not None:  # the /proc rule (never with --sync-settle)
            verdict = link.watch.verdict()
            if verdict is Verdict.GONE:
                link.watch.close()
                link.watch, link.gone = None, True  # its process has exited: never waited for again
                return None
            if verdict is Verdict.WAITING or self._is_silent(link, now):
                return None  # answered; or alive but not reading (issue 24): not waited for
            return now + self._poll
        if self._is_silent(link, now):
            return None  # silent for long: not waited for until it speaks again
        settle = self.config.sync_settle_ms / 1000.0  # > 0: the fixed quiet period of the command line
        quiet = settle if settle > 0 else self.quiet.seconds
        return None if link.answers and now - link.last_heard >= quiet else self._quiet_wake(link, now, quiet)

    def _is_silent(self, link: _Link, now: float) -> bool:
        """Nothing heard from ``link`` for ``silent_after_s``, counted from the last Start at the
        earliest (an agent waiting for the Start sends nothing, and is not silent then)."""
        return now - max(link.last_heard, self._run_resumed) >= self.config.silent_after_s

    @staticmethod
    def _quiet_wake(link: _Link, now: float, quiet: float) -> float:
        """When the quiet period after the last datagram ends (no datagram yet: on one, or the timeout)."""
        return link.last_heard + quiet if link.answers else now + 1.0

    def _pump(self, timeout: float) -> bool:
        """Read whatever is ready (waiting at most ``timeout`` s) into the clients' inboxes; True if a
        robot's datagram was read."""
        robot_data = False
        for key, _ in self.sel.select(max(timeout, 0.0)):
            if key.data is None:
                self._read_registrations()
            else:
                key.data.drain(self.complain)
                robot_data = robot_data or key.data.quiet is not None
        return robot_data

    def _read_registrations(self) -> None:
        for _ in range(DRAIN_CAP):
            try:
                data, addr = self.sock.recvfrom(RECV_BYTES)
            except OSError:
                return
            try:
                reg = P.parse_registration(data)
            except P.ProtocolError as err:
                self.complain(f"ignored registration from {addr[0]}:{addr[1]}: {err}")
                continue
            if len(self.registrations) == self.registrations.maxlen:
                self.dropped_registrations += 1  # the oldest waiting one gets no Reply
            self.registrations.append((reg, addr))

    # --- one cycle ---------------------------------------------------------------------------

    def cycle(self) -> None:
        """One simulator cycle with its network I/O (§2.2)."""
        self._pump(0.0)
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
            self._run_ended = time.monotonic()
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
        if time.monotonic() - self._born >= NO_ROBOT_NOTICE_S:
            self._told_no_robot = True
            self.complain.say(
                f"{len(self.robots)} of {cfg.autostart_robots} robot(s) registered after {NO_ROBOT_NOTICE_S:g} s; "
                f"waiting on {cfg.host}:{self.port} (an agent started before serve listened must be restarted)"
            )

    def _note_silence(self) -> None:
        """Say once that a running robot fell silent (or that its process exited), with its cycle."""
        now = time.monotonic()
        for rid, link in self.robots.items():
            robot = self.sim.robots.get(rid)
            if robot is None or robot.state not in ANSWERING_STATES:
                continue
            if link.gone and rid not in self.exited:
                self.exited[rid] = link.last_cycle
                last = link.last_cycle
                self.complain.say(f"robot {rid} {robot.name!r}: agent process exited (last heard at cycle {last})")
            elif link.silent_since is None and not link.gone and self._is_silent(link, now):
                link.silent_since = self.silent[rid] = link.last_cycle
                gap = self.config.silent_after_s
                self.complain.say(
                    f"robot {rid} {robot.name!r} silent since cycle {link.last_cycle} (nothing for {gap:g} s); "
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
            link.last_cycle = self.sim.time
            if link.silent_since is not None:
                link.silent_since = None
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

    def _check_in(self) -> None:
        while self.registrations:
            reg, addr = self.registrations.popleft()
            if reg.kind == "robot":
                self._register_robot(reg, addr)
            elif reg.kind == "view":
                self._register_viewer(addr)
            else:
                self.complain(f"refused a {reg.kind} registration from {addr[0]}:{addr[1]} (not supported)")
                self._refuse(addr)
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
            idle = min(self.viewers, key=lambda v: v.last_heard)
            if time.monotonic() - idle.last_heard < VIEWER_IDLE_S:
                self.complain(f"refused a view registration from {addr[0]}:{addr[1]} (at most {MAX_VIEWERS} viewers)")
                self._refuse(addr)
                return
            self.viewers.remove(idle)
            self._forget(idle)
        if link is None:
            link = self._link(addr, P.parse_viewer_command)
            self.viewers.append(link)
        link.last_heard = time.monotonic()  # a registration is a sign of life
        link.send(P.format_reply(self.sim.params, len(self.sim.lab.beacons)))
        if self.sim.state is SimState.INIT:
            self.sim.state = SimState.STOPPED  # §2.3: the first robot or viewer; a Start is accepted now
        self._open_log()

    def _free_gone_viewers(self) -> None:
        for link in [v for v in self.viewers if v.refused]:
            self.viewers.remove(link)
            self._forget(link)

    def _register_robot(self, reg: P.Registration, addr: tuple[str, int]) -> None:
        if not reg.name.strip():
            self.complain(f"refused a robot without a Name from {addr[0]}:{addr[1]} (<Robot Name=... Id=...>)")
            self._refuse(addr)
            return
        try:
            robot = self.sim.add_robot(reg.name, reg.robot_id, reg.ir_angles_deg)
        except (RegistrationError, ValueError) as err:
            self.complain(f"refused robot {reg.name!r} Id {reg.robot_id}: {err}")
            self._refuse(addr)
            return
        link = self._link(addr, P.parse_actions)
        link.quiet = self.quiet
        cfg = self.config
        if cfg.sync and cfg.sync_proc and cfg.sync_settle_ms <= 0 and addr[0].startswith(LOOPBACK_PREFIX):
            # this is the loop's thread: left out, as tests run agents in the server's process
            link.watch = ProcessWatch.for_port(addr[1], exclude=threading.get_native_id())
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

    def _refuse(self, addr: tuple[str, int]) -> None:
        with contextlib.suppress(OSError):
            self.sock.sendto(P.encode(P.REPLY_REFUSED), addr)

    def _link(self, addr: tuple[str, int], parse: Callable[[bytes], Any]) -> _Link:
        link = _Link(self.config.host, addr, parse)
        self.sel.register(link.sock, selectors.EVENT_READ, link)
        return link

    def _forget(self, link: _Link) -> None:
        self.sel.unregister(link.sock)
        link.close()

    def _view_commands(self) -> None:
        for link in list(self.viewers):
            while link.inbox:
                cmd: P.ViewerCommand = link.inbox.popleft()
                self._view_command(link, cmd)

    def _view_command(self, link: _Link, cmd: P.ViewerCommand) -> None:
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
            self._forget(link)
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
            self._run_resumed = time.monotonic()
            if first and self.sim.state is SimState.RUNNING:
                self._run_began = self._run_resumed
                self._write_reference_files()
        self._start_pending = self._stop_pending = False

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
            seconds = (self._run_ended or time.monotonic()) - self._run_began
            rate = f" ({self.sim.time / seconds:,.0f} cycles/s)" if seconds > 0 and self.sim.time else ""
            lines.append(f"{self.sim.time} cycles in {seconds:.2f} s of wall time{rate}")
        for rid, cycle in sorted(self.exited.items()):
            lines.append(f"robot {rid}: its agent's process exited during the run (last heard at cycle {cycle})")
        for rid, cycle in sorted(self.silent.items()):
            if rid not in self.exited:
                lines.append(f"robot {rid}: silent since cycle {cycle} (nothing for {self.config.silent_after_s:g} s)")
        if self.dropped_registrations:
            lines.append(f"{self.dropped_registrations} registration(s) got no Reply (too many at once)")
        if self.timeouts:
            lines.append(
                f"{self.timeouts} cycle(s) waited the whole --sync-timeout for an answer "
                "(an agent that is slow, dead, or never waits in a receive: see --sync-settle)"
            )
        lines.append("wrote " + ", ".join(self.written) if self.written else "wrote no files")
        return lines

    def _send_measures(self) -> None:
        for rid, link in list(self.robots.items()):
            robot = self.sim.robots.get(rid)
            if robot is None or robot.state is RobotState.REMOVED:
                self._forget(link)
                del self.robots[rid]
        for link in self.robots.values():  # before any send: two robots may share one process
            if link.watch is not None:
                link.watch.snapshot()
        for rid, link in self.robots.items():
            m = self.sim.measures(rid)
            self._last_measures[rid] = m
            link.answered_last, link.answers = link.answers > 0, 0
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
