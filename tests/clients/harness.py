"""Test harness for the UDP server: a Server on an ephemeral 127.0.0.1 port in a thread,
always shut down and joined within a time bound, plus small file helpers."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from ciberrato_gym.formats import Grid, Position, parse_grid, parse_lab, parse_params
from ciberrato_gym.physics.simulator import SimState
from ciberrato_gym.resources import preset
from ciberrato_gym.server import Server, ServerConfig

JOIN_TIMEOUT = 10.0


def c4_config(tmp: Path, **changes: object) -> ServerConfig:
    """The shipped RMI 2024/25 C4 preset on an ephemeral port, quiet, files in ``tmp``."""
    lab, grid, param = preset("rmi-2425", "C4")
    params = parse_params(param).replace(lab="rmi-2425/C4-lab.xml", grid="rmi-2425/C4-grid.xml")
    cfg = ServerConfig(parse_lab(lab), parse_grid(grid), params, port=0, quiet=True, workdir=tmp, seed=1)
    return replace(cfg, **changes)


def two_slot_grid() -> Grid:
    """Two start slots side by side in the C4 start corridor (2 units apart, facing east)."""
    return Grid((Position(3.0, 11.0, 0.0), Position(3.0, 13.0, 0.0)))


class TracingServer(Server):
    """A Server that notes every robot's exact pose and collision count after every running cycle."""

    def __init__(self, config: ServerConfig) -> None:
        super().__init__(config)
        self.trace: dict[int, tuple[tuple[float, float, float, int], ...]] = {}

    def cycle(self) -> None:
        super().cycle()
        if self.sim.robots and self.sim.state in (SimState.RUNNING, SimState.FINISHED):
            robots = sorted(self.sim.robots.items())
            self.trace[self.sim.time] = tuple((r.x, r.y, r.theta, r.collisions) for _, r in robots)


@contextmanager
def serving(config: ServerConfig, server_class: type[Server] = Server) -> Iterator[tuple[Server, threading.Thread]]:
    """Run ``config`` in a thread; on exit shut it down and join it (bounded)."""
    server = server_class(config)
    thread = threading.Thread(target=server.run, name="ciberrato-server", daemon=True)
    thread.start()
    try:
        yield server, thread
    finally:
        server.shutdown()
        thread.join(JOIN_TIMEOUT)
        assert not thread.is_alive(), "server thread did not stop"


def wait_until(predicate: Callable[[], bool], timeout: float = 5.0, step: float = 0.005) -> bool:
    """Poll ``predicate`` until true or ``timeout`` s have passed."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(step)
    return predicate()
