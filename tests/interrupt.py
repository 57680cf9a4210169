"""Ctrl-C as a terminal sends it: the tuning commands' interruption tests start a command in its
own process group, wait until it has done some work, send SIGINT to the whole group, and collect
its exit status and stderr (tests/baselines/test_rl_racing.py, test_rl_tune_runs.py, test_tune_agent.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path


def interrupted(cmd: list[str], cwd: Path, env: dict[str, str], ready: Callable[[], bool], wait_s: float) -> tuple[int, str, int]:
    """Run ``cmd``; once ``ready()`` (within ``wait_s``), Ctrl-C its process group. Returns the
    exit status, stderr and the group's id (its leader's pid). Fails if the command ends, or
    never gets ready, first; kills what is left whatever happens."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,  # its own process group, as a terminal's foreground job
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    try:
        end = time.monotonic() + wait_s
        while not ready():
            assert time.monotonic() < end and proc.poll() is None, "no episode was run"
            time.sleep(0.1)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C sends: the main process and its workers
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, err, proc.pid
