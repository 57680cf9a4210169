"""The UDP simulator: a :class:`~.session.Session` on a :class:`~.transport.Transport`, paced by a
:class:`~.clock.Clock`.

``run()`` loops: read every pending datagram, run one session cycle (spec §2.2), then wait for
the next ``CycleTime`` tick (real time) or, in sync mode, until every running robot has
finished answering its last Measures, at most the answer timeout. Reading while waiting is
what makes the answers arrive; the clock only says when to stop.
"""

from __future__ import annotations

import os
import socket
import threading
import time
from typing import TextIO

from ..physics.simulator import SimState, Simulator
from .clock import Clock
from .config import ServerConfig
from .defaults import SYNC_ANSWER_TIMEOUT_MS
from .session import Peer, Session
from .transport import Complaints, Transport

YIELDS_AFTER_DATAGRAM = 20  # /proc checks right after a datagram, each after a sched_yield

__all__ = ["Server", "ServerConfig"]


class Server:
    """A CiberRato simulator over UDP; ``run()`` until finished, ``shutdown()`` from another thread."""

    def __init__(self, config: ServerConfig, stderr: TextIO | None = None, sock: socket.socket | None = None) -> None:
        """``sock``: the public port already bound (``bind_public``), so that registrations sent
        while the world is built wait in the kernel's queue and are answered in the first cycle."""
        self.config = config
        self.complain = Complaints(stderr, quiet=config.quiet)
        timeout_ms = SYNC_ANSWER_TIMEOUT_MS if config.sync_timeout_ms is None else config.sync_timeout_ms
        now = time.monotonic()
        self.clock = Clock(
            sync=config.sync,
            period_s=config.params.cycle_time / 1000.0,
            answer_timeout_s=timeout_ms / 1000.0,
            silent_after_s=config.silent_after_s,
            settle_s=config.sync_settle_ms / 1000.0,
            now=now,
        )
        self.session = Session(config, self.complain, self.clock)  # the world is built here
        self.transport = Transport(config.host, sock, config.port, self.complain, self.session.register)
        self.session.attach(self.transport)
        # the session's own objects, never rebound by it: the world, the clients, the silent robots
        self.sim: Simulator = self.session.sim
        self.robots: dict[int, Peer] = self.session.robots
        self.viewers: list[Peer] = self.session.viewers
        self.silent: dict[int, int] = self.session.silent  # robot id -> the cycle since which it was silent
        self._stop = threading.Event()
        self._finished_at: float | None = None
        self._closed = False

    # --- what callers and tests read ---------------------------------------------------------

    @property
    def port(self) -> int:
        """The public registration port (useful with ``port=0``)."""
        return self.transport.port

    @property
    def cycles(self) -> int:
        """Steps performed since start-up."""
        return self.session.cycles

    @property
    def timeouts(self) -> int:
        """Sync cycles that waited the whole answer timeout."""
        return self.clock.timeouts

    @property
    def dropped_registrations(self) -> int:
        """Registrations that got no Reply (more came between two cycles than are kept)."""
        return self.session.dropped_registrations

    def summary(self) -> list[str]:
        """One line per robot (cycles, state, score, collisions), then the files written."""
        return self.session.summary()

    # --- run ---------------------------------------------------------------------------------

    def run(self) -> int:
        """Serve until shut down, the run finished (with ``exit_on_finish``) or ``max_seconds``."""
        began = time.monotonic()
        self.clock.resume(began)
        try:
            while not self._stop.is_set():
                self.cycle()
                if self._should_exit(began):
                    break
                self._wait()
        finally:
            self.close()
        return 0

    def cycle(self) -> None:
        """One simulator cycle with its network I/O (§2.2)."""
        self.transport.pump(0.0)
        self.session.cycle()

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
        self.session.close()
        self.transport.close()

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
        if self.clock.waits_for_answers(self.sim.state is SimState.RUNNING):
            self._wait_for_answers()
            self.clock.resume(time.monotonic())
            return
        tick = self.clock.tick(time.monotonic())
        while not self._stop.is_set() and (now := time.monotonic()) < tick:
            self.transport.pump(tick - now)

    def _wait_for_answers(self) -> None:
        """Sync mode: read until the clock says every robot has finished answering (or the timeout)."""
        clock, pump = self.clock, self.transport.pump
        deadline = clock.begin_wait(time.monotonic())
        robots = self.session.answering()  # only a cycle changes them
        yields = 0
        while not self._stop.is_set():
            now = time.monotonic()
            wake = clock.until_answered(robots, now, deadline)
            if wake is None:
                break
            if yields:  # just after a datagram: let the agent, maybe on this CPU, reach its recv
                yields -= 1
                os.sched_yield()
                heard = pump(0.0)
            else:
                heard = pump(wake - now)
            if heard:
                clock.heard()
                yields = YIELDS_AFTER_DATAGRAM
            elif not yields:
                clock.idle()
        clock.answer_done()
