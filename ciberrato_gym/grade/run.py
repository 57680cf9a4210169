"""One graded run of a user's agent: a sync server in this process, the agent as its subprocess.

:func:`run_episode` binds a :class:`~ciberrato_gym.server.Server` (sync mode, autostart, exit on
finish, the run's wall-time limit as ``max_seconds``) on its own loopback address 127.0.0.k and
the agent's fixed port (6000: real agents hard-code it; every 127.0.0.0/8 address reaches ``lo``
on Linux), or on any free port of 127.0.0.1 when the agent's command takes ``{port}``. Only then
is the agent started (bind first: its first registration cannot be lost), in a fresh working
directory. The run ends when the simulation does, when the agent is gone, or at the limit; the
agent then gets a moment to exit and its process group is killed. The grade is
:func:`ciberrato_gym.scoring.grading.grade_episode` on the robot's end and the files it wrote
(``<out>.map``, ``<out>.path``), as the env's tasks grade; a run that did not finish counts
SimTime cycles, as an env episode truncated at SimTime does (``sim_cycles``: those simulated).
"""

from __future__ import annotations

import errno
import shutil
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

from ..envs.tasks import challenge_base
from ..formats import parse_grid, parse_lab, parse_params
from ..physics.robot import Robot, RobotState
from ..physics.simulator import SimState
from ..resources import labs_dir
from ..scoring.grading import grade_episode, perfect
from ..server import Server, ServerConfig
from .agent import AgentSpec, kill_group, prepare_workdir, start, tail, wait_exit
from .episode import Episode
from .result import RunResult

LOOPBACK_FIRST, LOOPBACK_LAST = 2, 254  # 127.0.0.1 is left to whatever else runs on the machine
ANY_PORT_HOST = "127.0.0.1"
OUT_BASE = "solution"  # the contract's -f: the agent writes solution.map and solution.path
GRACE_S = 0.2  # served after SimTime: the agent reads its last Measures
WATCH_S = 0.02  # how often the agent's process is looked at during a run
SETTLE_CYCLES = 2  # cycles served after the agent exited: its last datagrams are read and applied
AGENT_LOG = "agent.log"

_FIELDS = {f.name for f in fields(RunResult)}
_preferred = 0  # this process's first loopback address (a campaign gives each worker its own)
_running: list[subprocess.Popen[bytes]] = []  # agents of this process, for kill_running()


def prefer_address(index: int) -> None:
    """Start the search for a free loopback address at 127.0.0.(2 + index) (a worker's own)."""
    global _preferred
    _preferred = index


_launch: dict[str, Any] = {"active": False, "held": None}  # an agent being started, and a stop held meanwhile


def when_launched(stop: Callable[[], None]) -> bool:
    """For a stop signal's handler: while an agent is being started and recorded (stopped then, it would be
    left running, unknown to :func:`kill_running`), keep ``stop`` for the moment it is recorded; True if kept."""
    if _launch["active"]:
        _launch["held"] = stop
        return True
    return False


def _launched() -> None:
    """The agent is recorded (or never started): a stop held meanwhile is carried out now."""
    _launch["active"] = False
    held, _launch["held"] = _launch["held"], None
    if held is not None:
        held()


def kill_running() -> None:
    """Kill the process groups of every agent this process is running (on SIGTERM)."""
    for proc in list(_running):
        kill_group(proc)


class _GradedServer(Server):
    """A Server that notes the cycle in which a robot first sent Finish (the run's time, §8.4)."""

    def __init__(self, config: ServerConfig) -> None:
        super().__init__(config)
        self.finish_cycle: int | None = None

    def cycle(self) -> None:
        super().cycle()
        if self.finish_cycle is None and any(r.state is RobotState.FINISHED for r in self.sim.robots.values()):
            self.finish_cycle = self.sim.time


def _hosts() -> list[str]:
    count = LOOPBACK_LAST - LOOPBACK_FIRST + 1
    return [f"127.0.0.{LOOPBACK_FIRST + (_preferred + k) % count}" for k in range(count)]


def bind_server(config: ServerConfig, agent: AgentSpec) -> _GradedServer:
    """The run's server, bound: on the first free 127.0.0.k at the agent's port, or on any free
    port of 127.0.0.1 for an agent that takes ``{port}``. Binding is exclusive, so two campaigns
    never share an address."""
    if agent.takes_port:
        return _GradedServer(replace(config, host=ANY_PORT_HOST, port=0))
    for host in _hosts():
        try:
            return _GradedServer(replace(config, host=host, port=agent.port))
        except OSError as err:
            if err.errno not in (errno.EADDRINUSE, errno.EADDRNOTAVAIL):
                raise
    raise OSError(
        errno.EADDRINUSE,
        f"no free loopback address 127.0.0.{LOOPBACK_FIRST}-{LOOPBACK_LAST} on port {agent.port} (on a system "
        "without the 127.0.0.0/8 route, give the agent the port with {port} in its command)",
    )


def _reply_name(path: str) -> str:
    """The file name the Reply's Parameters carry: short, as pClient reads the Reply into 1024 bytes."""
    try:
        return str(Path(path).resolve().relative_to(labs_dir()))
    except ValueError:
        return Path(path).name


class _Watch(threading.Thread):
    """Ends the run early once the agent is gone: nothing it could still do can change the grade
    (a robot that has not finished can no longer send Finish). It waits ``SETTLE_CYCLES`` more
    cycles first, so that the datagrams the agent sent before it exited (its Finish) are applied."""

    def __init__(self, server: _GradedServer, proc: subprocess.Popen[bytes]) -> None:
        super().__init__(name="grade-watch", daemon=True)
        self.server, self.proc = server, proc
        self.done = threading.Event()
        self.stopped_run = False

    def run(self) -> None:
        gone_at: int | None = None
        while not self.done.wait(WATCH_S):
            if self.proc.poll() is None:
                continue
            gone_at = self.server.cycles if gone_at is None else gone_at
            if self.server.cycles >= gone_at + SETTLE_CYCLES:
                self.stopped_run = True
                self.server.shutdown()
                return


def run_episode(
    agent: AgentSpec,
    episode: Episode,
    env_vars: Mapping[str, str] | None = None,
    *,
    root: str | Path | None = None,
    keep: str | Path | None = None,
) -> RunResult:
    """Run ``agent`` once on ``episode`` and grade it. ``env_vars`` (a tuner's trial values) go
    to the agent's environment and fill ``{NAME}`` placeholders of its command. The run's
    working directory is a temporary folder under ``root``, deleted afterwards unless ``keep``
    names a folder to keep it in (the agent's output, map and path files)."""
    values = {str(k): str(v) for k, v in (env_vars or {}).items()}
    run_dir = Path(tempfile.mkdtemp(prefix="run-", dir=root))
    try:
        return _run(agent, episode, values, run_dir)
    finally:
        if keep is not None:
            target = Path(keep) / f"{Path(episode.lab).stem}-s{episode.seed}-p{episode.pos}"
            shutil.rmtree(target, ignore_errors=True)
            shutil.move(str(run_dir), target)
        else:
            shutil.rmtree(run_dir, ignore_errors=True)


def _run(agent: AgentSpec, episode: Episode, values: dict[str, str], run_dir: Path) -> RunResult:
    lab, grid = parse_lab(episode.lab), parse_grid(episode.grid)
    params = parse_params(episode.params).replace(lab=_reply_name(episode.lab), grid=_reply_name(episode.grid))
    config = ServerConfig(
        lab, grid, params, scoring=episode.scoring, sync=True, autostart=True, exit_on_finish=True,
        grace_s=GRACE_S, max_seconds=agent.timeout_s, seed=episode.seed, workdir=run_dir, quiet=True,
    )  # fmt: skip
    server = bind_server(config, agent)
    host, port = server.config.host, server.port
    out = run_dir / OUT_BASE
    fills = {"host": host, "port": port, "pos": episode.pos, "out": out, "name": agent.robot_name,
             "challenge": episode.number, **values}  # fmt: skip
    log = run_dir / AGENT_LOG
    base = RunResult(agent.label, episode.maze, episode.lab, episode.seed, episode.pos, episode.challenge,
                     episode.scoring, host, port, "ok", values=values)  # fmt: skip
    began = time.monotonic()
    _launch["active"] = True
    try:
        proc = start(agent.argv(fills), prepare_workdir(agent, run_dir), {**agent.env, **values}, log)
        _running.append(proc)
    except OSError as err:
        server.close()
        base.status, base.output_tail = "no_start", [f"cannot start {agent.argv(fills)[0]!r}: {err}"]
        return base
    finally:
        _launched()
    try:
        watch = _Watch(server, proc)
        watch.start()
        try:
            server.run()
        finally:
            watch.done.set()
            watch.join()
        gone_during_run = proc.poll() is not None
        timed_out = server.sim.state is not SimState.FINISHED and not watch.stopped_run
        if not timed_out:
            wait_exit(proc, agent.exit_wait_s)
        base.killed = kill_group(proc)
    finally:
        _running.remove(proc)
    base.wall_s = round(time.monotonic() - began, 3)
    base.exit_code = None if base.killed else proc.returncode
    base.output_tail = tail(log, agent.tail_lines)
    base.status = _status(timed_out, gone_during_run, proc.returncode, bool(server.sim.robots))
    _grade(base, server, episode, out)
    return base


def _status(timed_out: bool, gone_during_run: bool, code: int | None, registered: bool) -> str:
    if timed_out:
        return "timeout"
    if gone_during_run and code != 0:
        return "crash"
    return "ok" if registered else "no_robot"


def _robot(server: _GradedServer, pos: int) -> Robot | None:
    robots = server.sim.robots
    return robots.get(pos) or (robots[min(robots)] if robots else None)


def _read(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None


def _grade(result: RunResult, server: _GradedServer, episode: Episode, out: Path) -> None:
    """Fill in the official grade: the robot's end and the files it handed in (§8.1–8.4)."""
    robot = _robot(server, episode.pos)
    slot = server.sim.grid.positions[(robot.id if robot else episode.pos) - 1]
    start_xy = (slot.x, slot.y)
    finished = robot is not None and robot.state is RobotState.FINISHED
    map_ref, path_ref = episode.references(server.sim.lab, start_xy)
    grade = grade_episode(
        finished=finished,
        position=(robot.x, robot.y) if robot else start_xy,
        start=start_xy,
        collisions=robot.collisions if robot else 0,
        cycles=server.finish_cycle if finished and server.finish_cycle is not None else server.sim.params.sim_time,
        map_reference=map_ref,
        path_reference=path_ref,
        map_text=_read(out.with_suffix(".map")) if map_ref is not None else None,
        path_text=_read(out.with_suffix(".path")) if path_ref is not None else None,
        script=episode.script,
    )
    for key, value in grade.items():
        if key in _FIELDS:  # path_max is always 1 (§8.3): not kept
            setattr(result, key, value)
    result.score = robot.score.score if robot else 0
    result.state = robot.state.value if robot else None
    result.sim_cycles = server.sim.time
    result.perfect = perfect(grade) if challenge_base(episode.challenge) == "C4" else None
