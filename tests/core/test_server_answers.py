"""The sync rule's view of an agent's socket (``server/answers.py``): a Measures queued unread on
the agent's socket keeps the agent BUSY, whichever way the queue is read (the socket duplicated
with ``pidfd_getfd``, or ``/proc/net/udp``), and the watch leaves no descriptor behind."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Iterator

import pytest

from ciberrato_gym.server import answers

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/net/udp"), reason="Linux /proc only")

# A stand-in agent: binds a UDP socket, says its port, then reads one datagram per line it is sent on stdin.
AGENT = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
for _ in sys.stdin:
    s.recv(4096)
    print("read", flush=True)
"""


@pytest.fixture
def agent() -> Iterator[tuple[subprocess.Popen[str], int]]:
    proc = subprocess.Popen([sys.executable, "-c", AGENT], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    port = int(proc.stdout.readline())
    yield proc, port
    proc.kill()
    proc.wait(10)


def _send(port: int) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as out:
        out.sendto(b"<Measures Time='1'/>", ("127.0.0.1", port))


def _read_one(proc: subprocess.Popen[str]) -> None:
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("go\n")
    proc.stdin.flush()
    assert proc.stdout.readline().strip() == "read"


def _open_fds() -> set[str]:
    return set(os.listdir("/proc/self/fd"))


@pytest.mark.parametrize("duplicate", [True, False], ids=["pidfd_getfd", "proc-net-udp"])
def test_a_queued_measures_is_seen_until_the_agent_reads_it(
    agent: tuple[subprocess.Popen[str], int], duplicate: bool
) -> None:
    proc, port = agent
    owner = answers.find_owner(port)
    assert owner is not None and owner[0] == proc.pid
    watch = answers.ProcessWatch(owner[0], owner[1], fd=owner[2] if duplicate else None)
    try:
        assert watch._unread() is False
        _send(port)
        assert watch._unread() is True  # the Measures waits in the agent's queue
        _read_one(proc)
        assert watch._unread() is False
    finally:
        watch.close()


def test_the_duplicated_socket_is_closed_with_the_watch(agent: tuple[subprocess.Popen[str], int]) -> None:
    proc, port = agent
    before = _open_fds()
    watch = answers.ProcessWatch.for_port(port, exclude=None)
    assert watch is not None
    watch.close()
    assert _open_fds() == before


def test_an_agent_that_exits_with_a_datagram_queued_is_gone_not_busy(agent: tuple[subprocess.Popen[str], int]) -> None:
    proc, port = agent
    watch = answers.ProcessWatch.for_port(port, exclude=None)
    assert watch is not None
    try:
        _send(port)
        proc.kill()
        proc.wait(10)
        # the server's duplicate keeps the socket (and its queue) alive; the agent no longer holds it
        assert watch._unread() is False
        watch.snapshot()
        assert watch.verdict() is answers.Verdict.GONE
    finally:
        watch.close()
