"""``serve --web``: the live viewer in a child process, so the simulator loop keeps its core.

A viewer thread inside the server process would share the interpreter lock with the cycle
loop: measured on a 2-core machine, it made a 5000-cycle sync run 2.5 times slower. The child
is ``ciberrato-gym view --live`` on the server's port; it prints its URL first, and it exits
when its stdin closes, so it never outlives the server, however the server ends.
"""

from __future__ import annotations

import atexit
import subprocess
import sys
import threading
from typing import TextIO

START_TIMEOUT_S = 30.0


class ViewerProcess:
    """A running ``view --live`` child; ``url`` is its page, ``close()`` ends it."""

    def __init__(self, udp_host: str, udp_port: int, http_port: int, http_host: str = "127.0.0.1") -> None:
        target = "127.0.0.1" if udp_host in ("0.0.0.0", "") else udp_host
        cmd = [sys.executable, "-m", "ciberrato_gym", "view", "--live", f"{target}:{udp_port}"]
        cmd += ["--port", str(http_port), "--host", http_host, "--exit-with-stdin"]
        pipe = subprocess.PIPE
        self.proc = subprocess.Popen(cmd, stdin=pipe, stdout=pipe, stderr=pipe, text=True)
        assert self.proc.stdout is not None and self.proc.stderr is not None
        self.url = self.proc.stdout.readline().strip()
        if not self.url.startswith("http"):
            self.proc.wait(START_TIMEOUT_S)
            problem = self.proc.stderr.read().strip().splitlines()
            why = problem[-1].removeprefix("ciberrato-gym view: ") if problem else "the viewer did not start"
            raise RuntimeError(why)
        # pass the child's later messages on (and keep its pipe from filling up)
        threading.Thread(target=_forward, args=(self.proc.stderr,), name="viewer-stderr", daemon=True).start()
        atexit.register(self.close)

    def close(self) -> None:
        """Close the child's stdin (its cue to stop), then wait for it; kill it if it hangs."""
        if self.proc.poll() is None:
            if self.proc.stdin:
                self.proc.stdin.close()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)


def _forward(stream: TextIO) -> None:
    for line in stream:
        sys.stderr.write(line)
