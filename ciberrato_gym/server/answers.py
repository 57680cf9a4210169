"""When has a robot finished answering a Measures? The sync mode's rule (``docs/server.md``).

The official simulator applies, at the start of step T+1, every Actions datagram received
since step T, in order (spec §2.2, §9.3). Real agents send one, two or three datagrams per
Measures (``setVisitingLed`` then ``driveMotors``), sometimes none, and may think for a while
before answering. Sync mode must step only once the answer is complete, so it asks:

* **the kernel** (:class:`ProcessWatch`), for an agent on this Linux host: its socket is
  found in ``/proc/net/udp``, its process through ``/proc/*/fd``. The agent has finished
  answering Measures T when its socket holds no unread datagram, one of its threads has run
  since T was sent and now waits in a receive again (``recvfrom``, ``poll``, ``select``…),
  and no thread is runnable, sleeping (``nanosleep``: a planning pause) or otherwise busy
  after running in this cycle.
  An agent that reads without acting, or reads twice, is then seen waiting at once; one
  that thinks is seen busy. A process that has exited is done.
* **the clock** (:class:`QuietPeriod`), for agents elsewhere or when ``/proc`` cannot tell:
  the answer is complete when at least one datagram arrived and then nothing for a quiet
  period, learned from the gaps seen inside answers (4 x the largest recent gap, at least
  the floor).

Either way the server stops waiting after the answer timeout.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import platform
from dataclasses import dataclass
from enum import Enum

try:  # POSIX only: elsewhere the watch is never made (no /proc)
    import fcntl
    import termios
except ImportError:  # pragma: no cover - Windows
    fcntl = termios = None  # type: ignore[assignment]

QUIET_FLOOR_S = 0.005  # the shortest quiet period of the clock rule
QUIET_CAP_S = 0.1  # the longest one
QUIET_FACTOR = 4.0  # quiet period = factor x the largest recent gap inside an answer
GAP_DECAY = 0.99  # per answer: old large gaps fade out over some hundred cycles

# x86_64 and aarch64 syscall numbers: waiting for input, and sleeping
_WAIT_SYSCALLS = {
    "x86_64": {0, 7, 19, 23, 45, 47, 232, 270, 271, 281, 299, 441},  # read poll readv select recvfrom recvmsg
    # epoll_wait pselect6 ppoll epoll_pwait recvmmsg epoll_pwait2
    "aarch64": {22, 63, 65, 72, 73, 207, 212, 243, 441},  # epoll_pwait read readv pselect6 ppoll recvfrom recvmsg
}
_SLEEP_SYSCALLS = {"x86_64": {35, 230}, "aarch64": {101, 115}}  # nanosleep, clock_nanosleep
_LOCK_SYSCALLS = {"x86_64": {202, 449}, "aarch64": {98, 449}}  # futex, futex_waitv


class Verdict(Enum):
    """What ``/proc`` says about an agent process."""

    WAITING = "waiting"  # it has answered and waits for the next Measures
    BUSY = "busy"  # still reading, thinking or sending
    GONE = "gone"  # the process has exited


def _udp_inode(port: int) -> str | None:
    """The inode of the IPv4 UDP socket bound to local ``port`` (any local address)."""
    suffix = f":{port:04X}"
    try:
        with open("/proc/net/udp") as f:
            lines = f.readlines()[1:]
    except OSError:
        return None
    for line in lines:
        cols = line.split()
        if len(cols) > 9 and cols[1].endswith(suffix):
            return cols[9]
    return None


def find_owner(port: int) -> tuple[int, str, int] | None:
    """The PID of the local process whose UDP socket is bound to ``port``, the socket's inode and
    its file descriptor number in that process; or None."""
    inode = _udp_inode(port)
    if inode is None or inode == "0":
        return None
    target = f"socket:[{inode}]"
    own = str(os.getpid())
    pids = [own] + [p for p in os.listdir("/proc") if p.isdigit() and p != own]
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                if os.readlink(f"/proc/{pid}/fd/{fd}") == target:
                    return int(pid), inode, int(fd)
            except OSError:
                continue
    return None


_SYS_PIDFD_GETFD = 438  # the same number on x86_64 and aarch64 (Linux ≥ 5.6)


class _OwnFd:
    """A file descriptor this process opened (``fd``, None once closed or never opened)."""

    fd: int | None = None

    def close(self) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = None


class _SocketQueue(_OwnFd):
    """The agent's own socket, duplicated into the server with ``pidfd_getfd``, so that its receive
    queue is one ``FIONREAD`` (about 2 µs) instead of a parse of ``/proc/net/udp`` (about 60 µs, half
    of a sync cycle's wait). Where the kernel or its permissions refuse, ``fd`` stays None and the
    watch reads ``/proc/net/udp`` as before. The duplicate is close-on-exec and is closed with the watch.
    """

    def __init__(self, pid: int, fd: int) -> None:
        self.fd: int | None = None
        self._link, self._inode_text = f"/proc/{pid}/fd/{fd}", ""
        self._buf = bytearray(4)
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            pidfd = os.pidfd_open(pid)
            try:
                dup = libc.syscall(_SYS_PIDFD_GETFD, pidfd, fd, 0)
            finally:
                os.close(pidfd)
            if dup >= 0:
                self.fd = dup
                self._inode_text = os.readlink(self._link)

    def unread(self) -> bool | None:
        """Is a datagram queued unread on the agent's socket (False once the agent has closed it)?
        None: cannot tell (no duplicate)."""
        if self.fd is None:
            return None
        try:
            fcntl.ioctl(self.fd, termios.FIONREAD, self._buf)
        except OSError:
            return None
        if self._buf == b"\0\0\0\0":
            return False
        try:  # something is queued: is the agent still holding the socket, or has it closed it
            # (our duplicate keeps a closed socket's queue alive: the agent will never read it)?
            return os.readlink(self._link) == self._inode_text
        except OSError:
            return False


class _ProcFile(_OwnFd):
    """A ``/proc`` file kept open and re-read with ``pread`` (ten times cheaper than reopening)."""

    def __init__(self, path: str) -> None:
        self.fd: int | None = None
        with contextlib.suppress(OSError):
            self.fd = os.open(path, os.O_RDONLY)

    def read(self) -> str | None:
        if self.fd is None:
            return None
        try:
            return os.pread(self.fd, 4096, 0).decode("ascii", "replace")
        except OSError:
            self.close()
            return None


def _thread_status(text: str) -> tuple[str, int]:
    """(state letter, voluntary + involuntary context switches) from a ``status`` file."""
    at = text.find("State:")
    state = text[at + 6 : at + 9].strip()[:1] if at >= 0 else "?"
    switches = 0
    for key in ("\nvoluntary_ctxt_switches:", "\nnonvoluntary_ctxt_switches:"):
        at = text.find(key)
        if at >= 0:
            end = text.find("\n", at + len(key))
            switches += int(text[at + len(key) : end if end >= 0 else None])
    return state, switches


def _syscall_number(call: str | None) -> int | None:
    """The syscall a blocked thread is in (``/proc/…/syscall``); None while it runs."""
    number = call.split()[0] if call else "running"
    return int(number) if number.lstrip("-").isdigit() else None


class _Thread:
    """One thread's ``status`` and ``syscall`` files, its switch count at the snapshot, and
    whether it was parked (anywhere but in a receive) at the snapshot: a helper, not the reader."""

    def __init__(self, base: str) -> None:
        self.status, self.syscall = _ProcFile(f"{base}/status"), _ProcFile(f"{base}/syscall")
        self.before = -1
        self.parked = False

    def close(self) -> None:
        self.status.close()
        self.syscall.close()


class ProcessWatch:
    """Watches one agent process's threads through ``/proc`` (Linux only).

    ``exclude`` is the server's own thread id, for agents that run in the server's process.
    """

    def __init__(self, pid: int, inode: str, exclude: int | None = None, fd: int | None = None) -> None:
        self.pid, self.exclude = pid, exclude
        self._inode = f" {inode} "
        self._udp = _ProcFile("/proc/net/udp")
        self._queue = _SocketQueue(pid, fd) if fd is not None else None
        # in the server's own process a thread waiting on a lock may wait for the interpreter
        # lock the server holds: it is busy. Elsewhere a lock waiter is a helper thread (a JVM's).
        self.own = pid == os.getpid()
        self.arch = platform.machine()
        self._threads: dict[str, _Thread] = {}

    @classmethod
    def for_port(cls, port: int, exclude: int | None) -> ProcessWatch | None:
        if platform.machine() not in _WAIT_SYSCALLS or not os.path.exists("/proc/net/udp"):
            return None
        owner = find_owner(port)
        if owner is None:
            return None
        watch = cls(owner[0], owner[1], exclude, fd=owner[2])
        watch.snapshot()
        if any(t.syscall.read() is not None for t in watch._threads.values()):
            return watch
        watch.close()
        return None

    def _refresh_threads(self) -> None:
        try:
            tids = set(os.listdir(f"/proc/{self.pid}/task"))
        except OSError:
            tids = set()
        tids.discard(str(self.exclude))
        for tid in set(self._threads) - tids:
            self._threads.pop(tid).close()
        for tid in tids - set(self._threads):
            self._threads[tid] = _Thread(f"/proc/{self.pid}/task/{tid}")

    def snapshot(self) -> None:
        """Note every thread's context-switch count: call just before sending a Measures."""
        self._refresh_threads()
        waits = _WAIT_SYSCALLS[self.arch]
        for thread in self._threads.values():
            text = thread.status.read()
            thread.before = _thread_status(text)[1] if text is not None else -1
            # Not blocked in a receive now (asleep, on a lock, or running on a loaded machine):
            # not the thread that will read these Measures, so a helper.
            thread.parked = _syscall_number(thread.syscall.read()) not in waits

    def _unread(self) -> bool:
        """Is a datagram (the Measures) still queued, unread, on the agent's socket?"""
        queued = self._queue.unread() if self._queue is not None else None
        if queued is not None:
            return queued
        table = self._udp.read()
        at = table.find(self._inode) if table else -1
        if table is None or at < 0:
            return False  # the socket is closed
        line = table[table.rfind("\n", 0, at) + 1 : at].split()
        return len(line) > 4 and line[4].partition(":")[2].strip("0") != ""  # tx_queue:rx_queue

    def verdict(self) -> Verdict:
        """Has the process finished answering the Measures sent after the last snapshot?"""
        if not self._threads and not os.path.isdir(f"/proc/{self.pid}/task"):
            return Verdict.GONE
        waiting, alive = False, False
        for thread in self._threads.values():
            kind = self._kind(thread)
            if kind == "busy":
                return Verdict.BUSY
            alive = alive or kind != "gone"
            waiting = waiting or kind == "waiting"
        if not alive and not os.path.isdir(f"/proc/{self.pid}/task"):
            return Verdict.GONE
        # the socket table last: it is the dearest read, and only a waiting agent needs it
        return Verdict.WAITING if waiting and not self._unread() else Verdict.BUSY

    def _kind(self, thread: _Thread) -> str:
        """'busy', 'waiting' (blocked in a receive again since the snapshot), 'idle' (neutral: asleep
        all along, or a helper) or 'gone'."""
        status = thread.status.read()
        if status is None:
            return "gone"
        state, switches = _thread_status(status)
        if state in ("R", "D", "T", "t"):
            return "busy"
        if state in ("Z", "X"):
            return "gone"
        ran = switches != thread.before
        nr = _syscall_number(thread.syscall.read())
        if nr is None:
            return "busy"  # it woke up between the two reads
        if nr in _WAIT_SYSCALLS[self.arch]:
            return "waiting" if ran else "idle"  # not run: not (yet) woken, or waiting for something else
        if thread.parked and nr in _SLEEP_SYSCALLS[self.arch] | _LOCK_SYSCALLS[self.arch]:
            # not waiting for the Measures when they went out, asleep or on a lock now: a helper
            # thread that wakes now and then (an audio or progress-bar timer), not the agent thinking
            return "idle"
        if nr in _SLEEP_SYSCALLS[self.arch]:
            return "busy"  # a planning pause
        if nr in _LOCK_SYSCALLS[self.arch] and not self.own:
            return "idle"  # a helper thread parked on a lock; whoever holds it is running
        return "busy" if ran else "idle"  # e.g. blocked writing its output; else a helper thread asleep

    def close(self) -> None:
        for thread in self._threads.values():
            thread.close()
        self._threads.clear()
        self._udp.close()
        if self._queue is not None:
            self._queue.close()


@dataclass
class QuietPeriod:
    """The clock rule's quiet period, learned from the gaps between datagrams of one answer."""

    floor_s: float = QUIET_FLOOR_S
    largest_gap_s: float = 0.0

    @property
    def seconds(self) -> float:
        return min(max(self.floor_s, QUIET_FACTOR * self.largest_gap_s), QUIET_CAP_S)

    def gap(self, seconds: float) -> None:
        """A gap seen between two datagrams that answered the same Measures."""
        self.largest_gap_s = max(self.largest_gap_s, seconds)

    def answer_done(self) -> None:
        self.largest_gap_s *= GAP_DECAY
