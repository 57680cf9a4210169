"""The live viewer's UDP link (spec §9.1, §9.5) against hostile and quiet simulators.

A fake simulator made of plain loopback sockets plays the official protocol: it answers
``<View/>`` from a private port, as §9.1 says every accepted client is answered. The tests
check that only that simulator is believed, that a simulator with no robot (which sends
viewers nothing) is not taken for a lost one, that a lost link is registered again from the
same socket, and that a lab of many walls does not stall the hub. Time constants are
shortened through the module, so every test ends in a few seconds.
"""

from __future__ import annotations

import asyncio
import socket
import threading
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from pathlib import Path

import pytest
from clients.harness import c4_config, serving

from ciberrato_gym.formats.lab import Lab
from ciberrato_gym.physics.simulator import SimState
from ciberrato_gym.server import Server
from ciberrato_gym.web import live
from ciberrato_gym.web.live import LiveHub, local_address

REPLY_OK = b'<Reply Status="Ok">\n\t<Parameters SimTime="100" CycleTime="50"/>\n</Reply>\n\0'
GRID = b'<Grid><Position X="3" Y="11" Dir="0"/></Grid>\0'
LAB = b'<Lab Name="fake" Width="28" Height="14"></Lab>\0'
ROBOT = b'<Robot Name="r" Id="1" Time="{t}" Score="0" ArrivalTime="0" ReturningTime="0" Collisions="0" ' \
        b'Collision="False" VisitedMask="0" State="Running"><Position X="{x}" Y="11" Dir="0"/></Robot>\0'  # fmt: skip
BOUND_S = 5.0  # no wait in these tests is longer


@pytest.fixture(autouse=True)
def quick(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(live, "RETRY_S", 0.1)
    monkeypatch.setattr(live, "PROBE_S", 0.2)
    monkeypatch.setattr(live, "LOST_S", 1.5)


def _udp() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    return sock


class FakeSimulator:
    """A public port and a private port per viewer (§9.1); answers only when ``answering``."""

    def __init__(self) -> None:
        self.public, self.private = _udp(), _udp()
        self.port = self.public.getsockname()[1]
        self.answering = True
        self.views: list[tuple[str, int]] = []  # who sent <View/>, in order
        self.commands: list[bytes] = []  # what reached the private port
        self.viewer: tuple[str, int] | None = None

    def pump(self) -> None:
        for sock in (self.public, self.private):
            while True:
                try:
                    data, addr = sock.recvfrom(65535)
                except BlockingIOError:
                    break
                self._handle(sock, data.rstrip(b"\0"), addr)

    def _handle(self, sock: socket.socket, data: bytes, addr: tuple[str, int]) -> None:
        if sock is self.public and data.startswith(b"<View"):
            self.views.append(addr)
            self.viewer = addr
            if self.answering:
                self.private.sendto(REPLY_OK, addr)
        elif sock is self.private:
            self.commands.append(data)
            if not self.answering:
                return
            if data.startswith(b"<GridReq"):
                self.private.sendto(GRID, addr)
            elif data.startswith(b"<LabReq"):
                self.private.sendto(LAB, addr)

    def close(self) -> None:
        self.public.close()
        self.private.close()


async def until(predicate: Callable[[], bool], sim: FakeSimulator | None = None, what: str = "") -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + BOUND_S
    while not predicate():
        if loop.time() > end:
            pytest.fail(f"timed out waiting for {what}")
        if sim is not None:
            sim.pump()
        await asyncio.sleep(0.01)


async def pumping(sim: FakeSimulator, seconds: float) -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + seconds
    while loop.time() < end:
        sim.pump()
        await asyncio.sleep(0.01)


@asynccontextmanager
async def attached() -> AsyncIterator[tuple[LiveHub, FakeSimulator]]:
    sim = FakeSimulator()
    hub = LiveHub("127.0.0.1", sim.port)
    await hub.start()
    try:
        await until(lambda: hub.connected and hub.grid is not None and hub.lab is not None, sim, "attachment")
        yield hub, sim
    finally:
        hub.close()
        sim.close()


def test_a_spoofed_reply_from_another_port_is_ignored() -> None:
    async def scenario() -> None:
        async with attached() as (hub, sim):
            peer = hub.peer
            spoofer = _udp()
            try:
                assert hub.local is not None
                spoofer.sendto(REPLY_OK, hub.local)
                spoofer.sendto(ROBOT.replace(b"{t}", b"7").replace(b"{x}", b"9"), hub.local)
                await until(lambda: hub.ignored >= 2, sim, "the spoofed datagrams")
            finally:
                spoofer.close()
            assert hub.peer == peer and hub.robots == {} and hub.time == 0
            assert hub.command("start") is None
            await until(lambda: b"<Start/>" in sim.commands, sim, "Start at the simulator")

    asyncio.run(scenario())


def test_before_the_reply_only_the_simulator_host_is_believed() -> None:
    async def scenario() -> None:
        sim = FakeSimulator()
        sim.answering = False
        hub = LiveHub("127.0.0.1", sim.port)
        await hub.start()
        try:
            await until(lambda: bool(sim.views), sim, "a registration")
            assert hub.local is not None
            # a robot state before any Reply: not a simulator's answer, not believed
            sim.private.sendto(ROBOT.replace(b"{t}", b"1").replace(b"{x}", b"3"), hub.local)
            await pumping(sim, 0.1)
            assert hub.peer is None and hub.robots == {}
        finally:
            hub.close()
            sim.close()

    asyncio.run(scenario())


def test_a_simulator_with_no_robot_is_not_taken_for_lost() -> None:
    """It sends viewers nothing: the hub probes with <GridReq/> and stays attached (one link)."""

    async def scenario() -> None:
        async with attached() as (hub, sim):
            await pumping(sim, 3 * live.LOST_S)
            assert len(sim.views) == 1 and hub.connected and hub.peer is not None
            assert b"<GridReq/>" in sim.commands[2:]  # probes after the first Lab and Grid requests
            assert hub.command("start") is None  # Start works although no robot ever registered
            await until(lambda: b"<Start/>" in sim.commands, sim, "Start at the simulator")

    asyncio.run(scenario())


def test_a_lost_simulator_is_registered_again_from_the_same_socket() -> None:
    async def scenario() -> None:
        async with attached() as (hub, sim):
            local = hub.local
            sim.answering = False
            await until(lambda: not hub.connected, sim, "the hub to notice the silence")
            assert "stopped answering" in hub.status and hub.command("start") == "not connected to a simulator"
            sim.answering = True
            await until(lambda: hub.connected, sim, "the hub to attach again")
            assert len(sim.views) == 2 and sim.views[0] == sim.views[1] == local

    asyncio.run(scenario())


def test_a_repeated_grid_answer_keeps_the_trails() -> None:
    async def scenario() -> None:
        async with attached() as (hub, sim):
            assert hub.local is not None
            for t in (1, 2, 3):
                sim.private.sendto(ROBOT.replace(b"{t}", str(t).encode()).replace(b"{x}", str(t).encode()), hub.local)
            await until(lambda: hub.time == 3, sim, "three cycles")
            epoch = hub.epoch
            sim.private.sendto(GRID, hub.local)
            await pumping(sim, 0.2)
            assert hub.epoch == epoch and hub.trails[1] == [[1.0, 11.0], [2.0, 11.0], [3.0, 11.0]]

    asyncio.run(scenario())


def test_a_lab_of_many_walls_does_not_stall_the_hub(monkeypatch: pytest.MonkeyPatch) -> None:
    """The issue's 20 KB ``<Lab>`` datagram (a Row of 20,000 ``|``): its World took 59 s to build
    on the event loop. Now the World is built on a thread (here one that never ends on its own),
    and robot states keep being read meanwhile. A lab the formats refuse is reported instead."""
    release = threading.Event()
    building: list[int] = []

    class SlowWorld:
        def __init__(self, lab: Lab) -> None:
            building.append(len(lab.walls))
            if len(lab.walls) > 1000:  # the fake simulator's own small lab is built at once
                release.wait(BOUND_S)
            self.lab = lab

    monkeypatch.setattr(live, "World", SlowWorld)
    big = f'<Lab Name="rows" Width="28" Height="14"><Row Pos="0" Pattern="{"|" * 20_000}"/></Lab>\0'.encode()

    async def scenario() -> None:
        async with attached() as (hub, sim):
            assert hub.local is not None and len(big) > 20_000
            await until(lambda: hub.world is not None, sim, "the small lab's World")
            sim.private.sendto(big, hub.local)
            sim.private.sendto(ROBOT.replace(b"{t}", b"4").replace(b"{x}", b"5"), hub.local)
            await until(lambda: hub.time == 4, sim, "the robot state after the big lab")
            if "ignored a bad <Lab>" not in hub.status:  # accepted: its World is still building
                assert hub.lab is not None and hub.lab["name"] == "rows" and hub.world is None
                assert hub.message(live._Page())["robots"][0]["ir"] is None  # no rays until it is built
            release.set()

    try:
        asyncio.run(scenario())
    finally:
        release.set()


def test_the_hub_listens_on_loopback_for_a_loopback_simulator() -> None:
    assert local_address("127.0.0.1") == "127.0.0.1" and local_address("127.3.4.5") == "127.0.0.1"

    async def scenario() -> None:
        async with attached() as (hub, _):
            assert hub.local is not None and hub.local[0] == "127.0.0.1"

    asyncio.run(scenario())


async def _attach_quietly(server: Server, then: Callable[[LiveHub], Awaitable[None]]) -> LiveHub:
    hub = LiveHub("127.0.0.1", server.port)
    await hub.start()
    try:
        await until(lambda: hub.grid is not None and hub.connected, None, "attachment")
        await asyncio.sleep(2 * live.LOST_S)  # no robot: the server sends this viewer nothing
        assert hub.connected and hub.registrations == 1
        await then(hub)
    finally:
        hub.close()
    return hub


def test_a_server_with_no_robot_keeps_one_viewer_link(tmp_path: Path) -> None:
    async def nothing(hub: LiveHub) -> None:
        pass

    with serving(c4_config(tmp_path)) as (server, _):
        hub = asyncio.run(_attach_quietly(server, nothing))
        assert len(server.viewers) == 1
    assert hub.lab is not None and hub.lab["name"] == "RMI-2425 C4 Lab"


def test_start_works_against_a_server_with_no_robot(tmp_path: Path) -> None:
    """§2.3: INIT -> STOPPED when the first robot or viewer registers; Start then runs."""
    with serving(c4_config(tmp_path)) as (server, _):

        async def start(hub: LiveHub) -> None:
            assert hub.command("start") is None
            await until(lambda: server.sim.state is SimState.RUNNING, None, "the run to start")

        asyncio.run(_attach_quietly(server, start))
