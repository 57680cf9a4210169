"""``serve --agent CMD``: the agent processes that ``serve`` starts itself, once its port is bound.

Each command is split as a shell would (``shlex``) and run in its own process group, so that
the end of the run stops the agent and everything it started. ``{pos}`` and ``{port}`` in a
command become the robot's grid slot (1, 2, …) and the registration port. The agent's output
(stdout and stderr) is passed on to serve's stdout, and its last lines are kept for the summary.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TextIO

TAIL_LINES = 5  # agent output lines kept for the summary
STOP_WAIT_S = 2.0  # after SIGTERM, before SIGKILL


def expand(command: str, pos: int, port: int) -> list[str]:
    """The argv of ``command``: shell-split, ``{pos}`` and ``{port}`` replaced; ValueError if it is
    empty or badly quoted."""
    try:
        argv = shlex.split(command)
    except ValueError as err:
        raise ValueError(f"--agent {command!r}: {err}") from None
    if not argv:
        raise ValueError("--agent '': an empty command")
    return [a.replace("{pos}", str(pos)).replace("{port}", str(port)) for a in argv]


@dataclass
class Agent:
    """One running agent command."""

    number: int
    command: str
    proc: subprocess.Popen[str]
    tail: deque[str] = field(default_factory=lambda: deque(maxlen=TAIL_LINES))
    stopped_by_serve: bool = False
    reader: threading.Thread | None = None

    def exited(self) -> bool:
        return self.proc.poll() is not None

    def status(self) -> str:
        code = self.proc.poll()
        if code is None:
            return "still running"
        if self.stopped_by_serve:
            return "stopped by serve at the end of the run"
        if code < 0:
            with contextlib.suppress(ValueError):
                return f"killed by {signal.Signals(-code).name}"
            return f"killed by signal {-code}"
        return f"exit status {code}"


class Agents:
    """The ``--agent`` processes of one serve run."""

    def __init__(self, out: TextIO | None = None) -> None:
        self.out = out or sys.stdout
        self.agents: list[Agent] = []
        self._stopped = False

    def start(self, commands: Sequence[str], port: int, cwd: str | None = None) -> None:
        """Start every command (the k-th is robot ``{pos}`` k); OSError if one cannot be run."""
        env = dict(os.environ, PYTHONUNBUFFERED="1")  # a Python agent's output as it prints it
        for k, command in enumerate(commands, start=1):
            argv = expand(command, k, port)
            proc = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                text=True, errors="replace", cwd=cwd, env=env, start_new_session=True,
            )  # fmt: skip
            agent = Agent(k, command, proc)
            agent.reader = threading.Thread(target=self._relay, args=(agent,), name=f"agent-{k}", daemon=True)
            agent.reader.start()
            self.agents.append(agent)

    def _relay(self, agent: Agent) -> None:
        assert agent.proc.stdout is not None
        for line in agent.proc.stdout:
            agent.tail.append(line.rstrip("\n"))
            with contextlib.suppress(OSError, ValueError):
                self.out.write(line)
                self.out.flush()

    def all_exited(self) -> bool:
        return bool(self.agents) and all(a.exited() for a in self.agents)

    def stop(self, wait: float = STOP_WAIT_S) -> None:
        """SIGTERM each agent's process group, SIGKILL what is left after ``wait`` s (once)."""
        if self._stopped:
            return
        self._stopped = True
        for agent in self.agents:
            if not agent.exited():
                agent.stopped_by_serve = True
                self._signal(agent, signal.SIGTERM)
        deadline = time.monotonic() + wait
        for agent in self.agents:
            with contextlib.suppress(subprocess.TimeoutExpired):
                agent.proc.wait(max(deadline - time.monotonic(), 0.0))
            self._signal(agent, signal.SIGKILL)  # the group: also what the agent started
            with contextlib.suppress(subprocess.TimeoutExpired):
                agent.proc.wait(1.0)
            if agent.reader is not None:
                agent.reader.join(1.0)

    @staticmethod
    def _signal(agent: Agent, sig: signal.Signals) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(agent.proc.pid, sig)

    def summary(self) -> list[str]:
        """Per agent: its command, how it ended, and its last output lines."""
        lines = []
        for agent in self.agents:
            lines.append(f"agent {agent.number} ({agent.command}): {agent.status()}")
            lines += [f"  agent {agent.number}| {text}" for text in agent.tail]
        return lines
