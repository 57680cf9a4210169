"""How a user's agent is started for one run, and stopped: its command, environment and working copy.

An agent is a *command*, run unmodified. Either it follows the official start-script contract
(spec §8.4: ``./run.sh -c 4 -p <pos> -r <name> -h <host> -f <base>``), and the contract's
arguments are appended to it, or it is a template whose ``{host}``, ``{port}``, ``{pos}``,
``{out}``, ``{name}`` and ``{challenge}`` placeholders (and ``{NAME}`` for every value a tuner
passes) are filled in per run. It runs in its own session (so its whole process group can be
killed), with stdin closed and stdout + stderr in one log file whose tail is kept.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..constants import DEFAULT_PORT

# The official start scripts' arguments (§8.4), appended to a command without placeholders.
CONTRACT = ("-c", "{challenge}", "-p", "{pos}", "-r", "{name}", "-h", "{host}", "-f", "{out}")
PLACEHOLDERS = ("host", "port", "pos", "out", "name", "challenge")
_PLACEHOLDER = re.compile(r"\{(\w+)\}")
DEFAULT_TIMEOUT_S = 120.0  # a C4 run of a Python agent takes seconds in sync mode; a hang is far beyond
DEFAULT_EXIT_WAIT_S = 3.0  # > pClient's 2 s receive time-out, after which such agents exit by themselves
TERM_WAIT_S = 1.0  # SIGTERM, then this long, then SIGKILL
TAIL_BYTES = 65536  # the end of the agent's output that is read for its last lines


@dataclass(frozen=True)
class AgentSpec:
    """An agent command and how to run it.

    ``command``: the argv template; ``env``: extra environment variables; ``copy``: a folder
    copied into every run's working directory (the agent then runs inside the copy, so files it
    writes next to itself stay private to the run); ``port``: the registration port it
    hard-codes (6000, as pClient and libRobSock); ``timeout_s``: the wall-time limit of a run;
    ``exit_wait_s``: how long it may take to exit once the run is over.
    """

    command: tuple[str, ...]
    env: Mapping[str, str] = field(default_factory=dict)
    copy: str | None = None
    label: str = "agent"
    robot_name: str = "grade"
    port: int = DEFAULT_PORT
    timeout_s: float = DEFAULT_TIMEOUT_S
    exit_wait_s: float = DEFAULT_EXIT_WAIT_S
    tail_lines: int = 20

    @property
    def takes_port(self) -> bool:
        """The command has a ``{port}`` placeholder: each server may then listen on any free port."""
        return any("{port}" in part for part in self.command)

    def argv(self, values: Mapping[str, object]) -> list[str]:
        """The command of one run: the template filled in, or the contract appended to it."""
        templated = any(_PLACEHOLDER.search(part) for part in self.command)
        parts = list(self.command) if templated else [*self.command, *CONTRACT]
        return [fill(part, values) for part in parts]


def fill(template: str, values: Mapping[str, object]) -> str:
    """``template`` with every ``{key}`` of ``values`` replaced; other braces are left as they are
    (an agent's own JSON argument stays intact)."""
    return _PLACEHOLDER.sub(lambda m: str(values[m.group(1)]) if m.group(1) in values else m.group(0), template)


def absolute_paths(command: Sequence[str], base: Path) -> tuple[str, ...]:
    """``command`` with every argument that names an existing file or folder under ``base`` made
    absolute, as the agent runs in another working directory (``./run.sh`` and ``python3 shim.py``
    keep working). Symbolic links are kept, not followed: ``venv/bin/python`` is a link to the
    base interpreter, and only through the link does it run in its virtual environment."""
    out = []
    for part in command:
        candidate = base / part
        relative = part and not Path(part).is_absolute() and "{" not in part
        out.append(os.path.abspath(candidate) if relative and candidate.exists() else part)
    return tuple(out)


def check_command(agent: AgentSpec) -> None:
    """Refuse, before any run, a command whose program cannot be found."""
    if not agent.command:
        raise ValueError("no agent command: give it after '--' (e.g. -- ./run.sh)")
    program = agent.command[0]
    if "{" in program:
        return
    where = Path(agent.copy) / program if agent.copy is not None and not Path(program).is_absolute() else Path(program)
    if shutil.which(program) is not None or (where.is_file() and os.access(where, os.X_OK)):
        return
    if where.is_file():
        raise ValueError(f"agent command {program!r} is not executable (chmod +x it, or start it with its interpreter)")
    raise ValueError(f"agent command {program!r}: no such program (give a path, or a program on PATH)")


def prepare_workdir(agent: AgentSpec, run_dir: Path) -> Path:
    """The agent's working directory for one run: ``run_dir``, or a fresh copy of ``agent.copy`` in it."""
    if agent.copy is None:
        return run_dir
    target = run_dir / Path(agent.copy).name
    shutil.copytree(agent.copy, target, ignore=shutil.ignore_patterns(".git", "__pycache__"), symlinks=True)
    return target


def start(argv: Sequence[str], cwd: Path, env: Mapping[str, str], log: Path) -> subprocess.Popen[bytes]:
    """Start the agent in a new session (its own process group), output to ``log``."""
    with open(log, "wb") as out:  # the child keeps its own copy of the descriptor
        return subprocess.Popen(
            list(argv),
            cwd=cwd,
            env={**os.environ, **env},
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )


def wait_exit(proc: subprocess.Popen[bytes], seconds: float) -> bool:
    """Wait up to ``seconds`` for the agent to exit; True if it did."""
    try:
        proc.wait(timeout=max(seconds, 0.0))
    except subprocess.TimeoutExpired:
        return False
    return True


def kill_group(proc: subprocess.Popen[bytes]) -> bool:
    """End the agent's whole process group (SIGTERM, then SIGKILL); True if its leader was still running."""
    alive = proc.poll() is None
    _signal_group(proc.pid, signal.SIGTERM)
    deadline = time.monotonic() + TERM_WAIT_S
    while proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    _signal_group(proc.pid, signal.SIGKILL)  # children that ignore SIGTERM, or outlived the leader
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=TERM_WAIT_S)
    return alive


def _signal_group(pgid: int, sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pgid, sig)


def tail(log: Path, lines: int) -> list[str]:
    """The last ``lines`` lines of the agent's output."""
    try:
        with open(log, "rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(f.tell() - TAIL_BYTES, 0))
            text = f.read().decode("utf-8", errors="replace")
    except OSError:
        return []
    return text.splitlines()[-lines:] if lines > 0 else []
