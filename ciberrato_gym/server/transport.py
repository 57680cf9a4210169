"""The server's UDP sockets (spec §9.1) and its warnings on stderr.

:class:`Transport` holds the public registration port and one private socket per client
(:class:`Link`: robot or viewer; the Reply and all later traffic use it), reads whatever is
ready into the clients' inboxes as decoded messages (through :mod:`ciberrato_gym.protocol`,
which refuses datagrams over the input limits of §9.1) and hands registrations on. No game
rule lives here: :mod:`.session` decides what is said to whom. :class:`Complaints` prints
rate-limited warnings, so a flooding client cannot flood the terminal.
"""

from __future__ import annotations

import contextlib
import selectors
import socket
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, TextIO

from .. import protocol as P
from .answers import ProcessWatch
from .clock import Hearing
from .listen import bind_public

RECV_BYTES = 4096  # larger than every input limit, so oversized datagrams are seen and refused
PENDING_CAP = 64  # parsed datagrams kept per client between two cycles (oldest dropped)
DRAIN_CAP = 256  # datagrams read from one socket per wake-up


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


class Link:
    """One client's private socket (§9.1): Reply and all later traffic use it."""

    def __init__(self, host: str, addr: tuple[str, int], parse: Callable[[bytes], Any], robot: bool) -> None:
        self.addr = addr
        self.parse = parse
        self.robot = robot
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, 0))
        self.sock.connect(addr)  # only this client's datagrams are read from it
        self.sock.setblocking(False)
        self.inbox: deque[Any] = deque(maxlen=PENDING_CAP)
        self.hearing = Hearing(time.monotonic())
        self.dropped = 0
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
            self.hearing.datagram(time.monotonic())

    def close(self) -> None:
        self.sock.close()
        if self.hearing.watch is not None:
            self.hearing.watch.close()


class Transport:
    """The public port, the clients' private sockets and one selector over them all."""

    def __init__(
        self,
        host: str,
        sock: socket.socket | None,
        port: int,
        complain: Callable[[str], None],
        registration: Callable[[P.Registration, tuple[str, int]], None],
    ) -> None:
        """``sock``: the public port already bound (``bind_public``), else ``host:port`` is bound
        now. ``registration`` is called with each decoded registration and its sender."""
        self.host, self.complain, self.registration = host, complain, registration
        self.sock = sock if sock is not None else bind_public(host, port)
        self.sock.setblocking(False)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.sock, selectors.EVENT_READ, None)

    @property
    def port(self) -> int:
        """The public registration port (useful with ``port=0``)."""
        return int(self.sock.getsockname()[1])

    def open(self, addr: tuple[str, int], robot: bool) -> Link:
        """A private socket for the client at ``addr``; a robot sends Actions, a viewer commands."""
        link = Link(self.host, addr, P.parse_actions if robot else P.parse_viewer_command, robot)
        self.sel.register(link.sock, selectors.EVENT_READ, link)
        return link

    def close_link(self, link: Link) -> None:
        self.sel.unregister(link.sock)
        link.close()

    def refuse(self, addr: tuple[str, int]) -> None:
        """The Refused Reply, from the public port (no private socket is made for a refusal)."""
        with contextlib.suppress(OSError):
            self.sock.sendto(P.encode(P.REPLY_REFUSED), addr)

    @staticmethod
    def watch(addr: tuple[str, int]) -> ProcessWatch | None:
        """A ``/proc`` watch on the local agent whose socket is ``addr``'s port, if one is found."""
        # this is the loop's thread: left out, as tests run agents in the server's process
        return ProcessWatch.for_port(addr[1], exclude=threading.get_native_id())

    def pump(self, timeout: float) -> bool:
        """Read whatever is ready (waiting at most ``timeout`` s) into the clients' inboxes; True if a
        robot's datagram was read."""
        robot_data = False
        for key, _ in self.sel.select(max(timeout, 0.0)):
            if key.data is None:
                self._read_registrations()
            else:
                key.data.drain(self.complain)
                robot_data = robot_data or key.data.robot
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
            self.registration(reg, addr)

    def close(self) -> None:
        """Close the public port and the selector (the links are closed one by one, first)."""
        self.sel.unregister(self.sock)
        self.sock.close()
        self.sel.close()
