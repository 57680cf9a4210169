"""Attach to a running simulator as a Viewer (spec §9.5) and keep the state the page shows.

:class:`LiveHub` registers with ``<View/>`` at the simulator's public port, sends ``<LabReq/>``
and ``<GridReq/>`` to the port the Reply came from (§9.1), and then folds the per-cycle
``<Robot …><Position/></Robot>`` datagrams into the latest state and a trail per robot. It
adds the noise-free IR readings at each pose (the Viewer protocol carries none; §5.2 with
the default sensor angles), and forwards the page's Start and Stop as ``<Start/>`` and ``<Stop/>``, so it works against
``ciberrato-gym serve`` and the official simulator alike.

It trusts only the simulator it attached to: before the Reply, only a Reply from the target's
address; after it, only datagrams from the Reply's address and port (§9.1), so another sender
cannot redirect Start and Stop. A simulator with no robot sends viewers nothing, so silence
alone does not mean it is gone: after ``PROBE_S`` of silence the hub asks for the grid (a small
answer), and only when that goes unanswered for ``LOST_S`` does it register again, from the
same socket (a restarted simulator is picked up that way). The lab's World (for the IR rays) is
built on a worker thread, so a lab of many walls never stalls the page.

Pages are fed by :meth:`LiveHub.feed`: each browser gets the newest state at most once per
``min_interval`` (every cycle in realtime mode, about 30 frames/s when a sync-mode run goes
faster), and the trail points it has not seen yet, so throttling never loses trail.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import math
import socket
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any

from .. import protocol as P
from ..constants import DEFAULT_PORT, IR_DEFAULT_ANGLES_DEG
from ..formats import FormatError, parse_grid, parse_lab
from ..formats.params import SimParams
from ..physics.sensors import ir_distances, ir_ideal
from ..physics.world import World
from .scene import grid_json, lab_json, robot_json

MAX_FPS = 30.0  # pushes per second to one page when the simulator runs faster (sync mode)
RETRY_S = 1.0  # re-send <View/> (or the Lab/Grid requests) this often until answered
PROBE_S = 2.0  # no datagram for this long: ask for the grid, to learn whether the link still works
LOST_S = 6.0  # no datagram for this long, probes included: the link is gone, register again
KEEPALIVE_S = 10.0  # send something this often, so a server that drops silent viewers keeps us
MAX_TRAIL = 200_000  # points kept per robot
RECV_LIMIT = 65_535  # the largest datagram read
_VIEW = P.format_registration(P.Registration("view"))
_LAB_REQ = P.format_viewer_command(P.ViewerCommand("LabReq"))
_GRID_REQ = P.format_viewer_command(P.ViewerCommand("GridReq"))
RECV_BUFFER = 4 << 20  # bytes asked for (the kernel caps it at net.core.rmem_max)


def parse_target(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` (or ``HOST`` alone: port 6000) as (host, port); ValueError names the fault."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = (text, str(DEFAULT_PORT)) if not text.isdigit() else ("127.0.0.1", text)
    host = host.strip("[]") or "127.0.0.1"
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"{text!r}: the port must be a number 1..65535")
    return host, int(port)


@dataclass(eq=False)  # hashed by identity: pages live in a set
class _Page:
    """One browser's feed: a wake-up event and how much of each trail it has been sent."""

    event: asyncio.Event = field(default_factory=asyncio.Event)
    epoch: int = -1
    sent: dict[int, int] = field(default_factory=dict)


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, hub: LiveHub) -> None:
        self.hub = hub

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.hub.datagram(data, addr)

    def error_received(self, exc: Exception) -> None:  # ICMP port unreachable: nobody listens yet
        self.hub.set_status(f"no simulator at {self.hub.target[0]}:{self.hub.target[1]} yet ({exc.strerror})")  # type: ignore[attr-defined]


def local_address(target: str) -> str:
    """The address to listen on for ``target``: loopback for a loopback simulator, else the one
    local address the routing table would use to reach it (never every interface)."""
    if ipaddress.ip_address(target).is_loopback:
        return "127.0.0.1"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.connect((target, DEFAULT_PORT))  # a UDP connect sends nothing: it asks the routes
        return str(probe.getsockname()[0])


class LiveHub:
    """The live run as the page sees it; all methods run on one asyncio loop.

    ``bind`` is the local address to listen on (default :func:`local_address` of the target).
    """

    def __init__(self, host: str, port: int, bind: str | None = None) -> None:
        self.target = (host, port)
        self.bind = bind
        self.peer: tuple[str, int] | None = None  # the simulator's private port for this viewer
        self.params: SimParams | None = None
        self.lab: dict[str, Any] | None = None
        self.world: World | None = None  # for the IR rays drawn at live poses; built off the loop
        self.grid: list[dict[str, float]] | None = None
        self.robots: dict[int, dict[str, Any]] = {}
        self.trails: dict[int, list[list[float]]] = {}
        self.time = 0
        self.status = f"connecting to the simulator at {host}:{port}"
        self.connected = False
        self.epoch = 0  # bumped when the scene changes or the run restarts: pages start over
        self.pages: set[_Page] = set()
        self.cycles = 0  # cycles seen (for tests and the status line)
        self.ignored = 0  # datagrams dropped because they came from someone else
        self.registrations = 0  # <View/> datagrams sent
        self._transport: asyncio.DatagramTransport | None = None
        self._last_heard = 0.0
        self._last_sent = 0.0
        self._lab_xml: bytes | None = None  # the lab the World is (being) built from
        self._awaiting: set[str] = set()  # "Lab", "Grid": asked for since the last Reply
        self._building = False
        self._task: asyncio.Task | None = None
        self._loop: asyncio.AbstractEventLoop | None = None

    # --- the UDP side ---------------------------------------------------------------------

    async def start(self) -> None:
        loop = self._loop = asyncio.get_running_loop()
        host, port = self.target
        info = await loop.getaddrinfo(host, port, family=socket.AF_INET, type=socket.SOCK_DGRAM)
        self.target = info[0][4][:2]  # type: ignore[assignment]
        local = self.bind or local_address(self.target[0])
        self._transport, _ = await loop.create_datagram_endpoint(lambda: _Protocol(self), local_addr=(local, 0))
        with contextlib.suppress(OSError):  # room for the cycles of a sync run while the loop is busy
            self._transport.get_extra_info("socket").setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECV_BUFFER)
        self._task = asyncio.ensure_future(self._keep_attached())

    @property
    def local(self) -> tuple[str, int] | None:
        """The address this hub listens on (its one socket, kept for its whole life)."""
        return None if self._transport is None else self._transport.get_extra_info("sockname")[:2]

    def close(self) -> None:
        if self._task is not None:
            self._task.cancel()
        if self._transport is not None:
            self._transport.close()

    async def _keep_attached(self) -> None:
        """Register until answered, fetch lab and grid, probe a silent link, re-register if lost."""
        while True:
            now = time.monotonic()
            quiet = now - self._last_heard
            if self.peer is not None and quiet > LOST_S:
                self.peer = None
                self.set_status("the simulator stopped answering; waiting for it to come back", connected=False)
            if self.peer is None:
                self.registrations += 1
                self._send(_VIEW, self.target)
            elif "Lab" in self._awaiting:
                self._send(_LAB_REQ, self.peer)
            elif "Grid" in self._awaiting or quiet > PROBE_S or now - self._last_sent > KEEPALIVE_S:
                self._send(_GRID_REQ, self.peer)  # the grid, or proof that the link still works
            await asyncio.sleep(RETRY_S if self.peer is None or self._awaiting else 0.5)

    def _send(self, text: str, addr: tuple[str, int]) -> None:
        if self._transport is not None:
            self._last_sent = time.monotonic()
            with contextlib.suppress(OSError):
                self._transport.sendto(P.encode(text), addr)

    def command(self, kind: str) -> str | None:
        """Send the page's ``start`` or ``stop``; returns why it could not be sent."""
        tags = {"start": "Start", "stop": "Stop"}
        if kind not in tags:
            return f"unknown command {kind!r}"
        if self.peer is None:
            return "not connected to a simulator"
        self._send(P.format_viewer_command(P.ViewerCommand(tags[kind])), self.peer)
        return None

    def _trusted(self, addr: tuple[str, int]) -> bool:
        """Attached: only the simulator's private port. Registering: only the simulator's host."""
        if self.peer is not None:
            return (addr[0], addr[1]) == self.peer
        return addr[0] == self.target[0]

    def datagram(self, data: bytes, addr: tuple[str, int]) -> None:
        if not self._trusted(addr):
            self.ignored += 1
            return
        try:
            root = P.decode(data, RECV_LIMIT)
        except P.ProtocolError:
            return  # not ours to judge: a viewer ignores what it cannot read
        handler = self._handlers.get(root.tag)
        if handler is None or (self.peer is None and root.tag != "Reply"):
            return
        self._last_heard = time.monotonic()
        try:
            handler(self, root, (addr[0], addr[1]))  # an IPv4 address is a pair
        except (FormatError, ValueError) as err:
            self.set_status(f"ignored a bad <{root.tag}> from the simulator: {err}")

    def _on_reply(self, root: ET.Element, addr: tuple[str, int]) -> None:
        if self.peer is not None:
            return  # attached already: a late answer to a repeated <View/>
        reply = P.read_reply(root)
        if not reply.ok:
            self.set_status("the simulator refused the viewer (too many viewers?)", connected=False)
            return
        self.params = reply.params
        self.peer = addr
        self._awaiting = {"Lab", "Grid"}
        self._send(_LAB_REQ, addr)
        self._send(_GRID_REQ, addr)
        self.set_status(f"attached to the simulator at {self.target[0]}:{self.target[1]}", connected=True)

    def _on_lab(self, root: ET.Element, addr: tuple[str, int]) -> None:
        self._awaiting.discard("Lab")
        xml = ET.tostring(root)
        if xml == self._lab_xml and self.lab is not None:
            return  # the same lab again (an answer to a repeated LabReq): nothing to redraw
        lab = parse_lab(xml, "the simulator's <Lab>")
        self.lab, self.world, self._lab_xml = lab_json(lab), None, xml
        self._build_world()
        self._restart()

    def _build_world(self) -> None:
        """Build the newest lab's World on a daemon thread, one build at a time; the IR rays
        appear when it is ready (a World's build grows with the walls; the page must not wait)."""
        if self._building or self._loop is None:
            return
        self._building = True
        xml, loop = self._lab_xml, self._loop

        def build() -> None:
            try:
                world: World | None = World(parse_lab(xml, "the simulator's <Lab>"))  # type: ignore[arg-type]
            except (FormatError, ValueError):
                world = None
            with contextlib.suppress(RuntimeError):  # the loop closed while building
                loop.call_soon_threadsafe(self._world_built, xml, world)

        threading.Thread(target=build, name="live-world", daemon=True).start()

    def _world_built(self, xml: bytes | None, world: World | None) -> None:
        self._building = False
        if xml == self._lab_xml:
            self.world = world
            self._wake()
        else:  # a newer lab arrived meanwhile: build that one
            self._build_world()

    def _on_grid(self, root: ET.Element, addr: tuple[str, int]) -> None:
        self._awaiting.discard("Grid")
        grid = grid_json(parse_grid(ET.tostring(root), "the simulator's <Grid>"))
        if grid != self.grid:  # a probe's answer is the same grid: keep the trails
            self.grid = grid
            self._restart()

    def _on_restart(self, root: ET.Element, addr: tuple[str, int]) -> None:
        self.robots.clear()
        self._restart()

    def _on_robot(self, root: ET.Element, addr: tuple[str, int]) -> None:
        self.time, record = P.read_viewer_robot(root)
        state = robot_json(record)
        self.robots[state["id"]] = state
        trail = self.trails.setdefault(state["id"], [])
        point = [state["x"], state["y"]]
        if (not trail or trail[-1] != point) and len(trail) < MAX_TRAIL:
            trail.append(point)
        self.cycles += 1
        self._wake()

    _handlers: dict[str, Callable[[LiveHub, ET.Element, tuple[str, int]], None]] = {
        "Reply": _on_reply,
        "Lab": _on_lab,
        "Grid": _on_grid,
        "Restart": _on_restart,
        "Robot": _on_robot,
    }

    def set_status(self, text: str, connected: bool | None = None) -> None:
        self.status = text
        if connected is not None:
            self.connected = connected
        self._wake()

    def _restart(self) -> None:
        self.trails.clear()
        self.epoch += 1
        self._wake()

    def _wake(self) -> None:
        for page in self.pages:
            page.event.set()

    # --- the page side ----------------------------------------------------------------------

    @property
    def min_interval(self) -> float:
        """Seconds between two pushes: one cycle (realtime) but not faster than MAX_FPS."""
        cycle = (self.params.cycle_time if self.params else 50) / 1000.0
        return min(1.0 / MAX_FPS, 0.9 * cycle)

    def scene(self) -> dict[str, Any] | None:
        if self.lab is None:
            return None
        p = self.params or SimParams()
        return {"lab": self.lab, "grid": self.grid or [], "simTime": p.sim_time, "cycleTime": p.cycle_time}

    def message(self, page: _Page) -> dict[str, Any]:
        """What ``page`` has not seen: everything after a restart, else the news."""
        fresh = page.epoch != self.epoch
        if fresh:
            page.epoch, page.sent = self.epoch, {}
        trail = {}
        for rid, points in self.trails.items():
            start = page.sent.get(rid, 0)
            if len(points) > start:
                trail[rid] = points[start:]
                page.sent[rid] = len(points)
        msg = {
            "type": "init" if fresh else "update",
            "status": self.status,
            "connected": self.connected,
            "t": self.time,
            "robots": self._with_ir([self.robots[k] for k in sorted(self.robots)]),
            "trail": trail,
        }
        if fresh:
            msg["scene"] = self.scene()  # type: ignore[assignment]
        return msg

    def _with_ir(self, robots: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """Copies of the robot states with the ideal IR values 1/d at their poses (§5.2)."""
        if self.world is None:
            return robots
        angles = [math.radians(a) for a in IR_DEFAULT_ANGLES_DEG]
        out = []
        for r in robots:
            others = [(o["x"], o["y"]) for o in robots if o is not r]
            dists = ir_distances(self.world, r["x"], r["y"], math.radians(r["dir"]), angles, others)
            ir = [ir_ideal(d) for d in dists]
            out.append({**r, "ir": ir})
        return out

    async def feed(self, send: Callable[[dict[str, Any]], Awaitable[None]]) -> None:
        """Push updates to one page through ``send`` until it fails (the page went away)."""
        page = _Page()
        self.pages.add(page)
        try:
            while True:
                page.event.clear()
                await send(self.message(page))
                await asyncio.sleep(self.min_interval)
                await page.event.wait()
        finally:
            self.pages.discard(page)
