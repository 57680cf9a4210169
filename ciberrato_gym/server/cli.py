"""``ciberrato-gym serve``: the official simulator's flags (§12) plus sync/autostart, into a Server.

The order is what makes the start race-free: the flags are checked (one line, exit 2) and the
public port is bound (:mod:`.flags`; run as the ``ciberrato-gym`` command, by the launcher
:mod:`ciberrato_gym.launch`, before the package imports Gymnasium); then the files and the mode
are chosen (an unknown ``--challenge`` closes the port again) and the slow part is built
(the core's imports, the lab, the scorer), ``listening`` is printed, and only then are the
``--agent`` commands started. A registration sent meanwhile waits in the kernel's queue and is
answered in the first cycle. Heavy modules are imported inside functions for that reason.
"""

from __future__ import annotations

import argparse
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

from ..constants import GLIBC_DEFAULT_GPS_OFFSET
from ..resources import DEFAULT_CHALLENGE, DEFAULT_YEAR, Challenge, challenge, labs_dir, official_challenges
from .flags import MAX_PORT, adopt_early, bind, build_parser, check_flags, log_problem, say
from .listen import reach_warning

# build_parser and check_flags live in flags.py (imported before the bind); named here for callers of cli
__all__ = ["build_parser", "check_flags", "choose_setup", "config_from_args", "main"]

if TYPE_CHECKING:
    from ..formats import SimParams
    from .agents import Agents
    from .server import Server, ServerConfig

AGENT_POLL_S = 0.1


# --- which files, which mode ---------------------------------------------------------------------


@dataclass(frozen=True)
class Setup:
    """The files to load and the scoring mode, with where the mode came from (for the start-up line)."""

    param: Path
    lab: Path | None  # None: the param file's Lab, else the preset's
    grid: Path | None
    preset: Challenge
    scoring: int
    mode_note: str


def choose_setup(args: argparse.Namespace) -> Setup:
    """A preset (no --lab/--grid/--param, or --challenge) runs in its official mode unless
    --scoring says otherwise; the user's own files in mode 0, the simulator's default."""
    named = args.challenge is not None
    base = challenge(args.year or DEFAULT_YEAR, args.challenge or DEFAULT_CHALLENGE)
    lab0, grid0, config0 = base.paths()
    own = not named and any(x is not None for x in (args.lab, args.grid, args.param))
    lab = Path(args.lab) if args.lab else None
    grid = Path(args.grid) if args.grid else None
    param = Path(args.param) if args.param else config0
    if not own:
        lab, grid = lab or lab0, grid or grid0
    if args.scoring is not None:
        return Setup(param, lab, grid, base, args.scoring, "as --scoring says")
    if not own:
        return Setup(param, lab, grid, base, base.scoring, f"the official mode of {base.year} {base.name}")
    match = _official_lab(lab)
    note = "mode 0, the simulator's default"
    if match is not None and match.scoring != 0:
        note += f"; the start scripts pass --scoring {match.scoring} for {match.year} {match.name}"
    return Setup(param, lab, grid, base, 0, note)


def _official_lab(lab: Path | None) -> Challenge | None:
    """The official challenge whose lab file has exactly these bytes, if any."""
    if lab is None:
        return None
    try:
        data = lab.read_bytes()
    except OSError:
        return None
    for c in official_challenges().values():
        path = labs_dir() / c.lab
        if path.exists() and path.stat().st_size == len(data) and path.read_bytes() == data:
            return c
    return None


def load_params(args: argparse.Namespace, setup: Setup | None = None) -> tuple[SimParams, Path, Path]:
    """Parameters with the command-line overrides, and the lab and grid paths to load."""
    from ..formats import parse_params

    setup = setup or choose_setup(args)
    lab0, grid0, _ = setup.preset.paths()
    params = parse_params(setup.param)
    lab = setup.lab or Path(params.lab or lab0)
    grid = setup.grid or Path(params.grid or grid0)
    params = params.replace(
        lab=_written_name(lab),
        grid=_written_name(grid),
        gps=params.gps or args.gps,
        beacon_sensor=params.beacon_sensor or args.beacon,
        compass_sensor=params.compass_sensor or args.compass,
        show_actions=params.show_actions or args.showactions,
    )
    return params, lab, grid


def _written_name(path: Path) -> str:
    """The file name the Parameters carry: as given, or relative to the shipped labs (short,
    as pClient reads the whole Reply into 1024 bytes)."""
    try:
        return str(path.resolve().relative_to(labs_dir()))
    except ValueError:
        return str(path)


def _gps_offset(args: argparse.Namespace) -> tuple[float, float] | None:
    if args.glibc_gps:
        return GLIBC_DEFAULT_GPS_OFFSET
    return (args.gps_offset[0], args.gps_offset[1]) if args.gps_offset else None


def robots_wanted(args: argparse.Namespace) -> int:
    """Robots the run waits for: --robots, else one per --agent command, else 1."""
    if args.robots is not None:
        return int(args.robots)
    return max(1, len(args.agent or []))


def agent_commands(args: argparse.Namespace) -> list[str]:
    """One command per robot: the --agent commands, or the one command --robots times."""
    commands = list(args.agent or [])
    if len(commands) == 1:
        commands *= robots_wanted(args)
    return commands


def config_from_args(args: argparse.Namespace, setup: Setup | None = None) -> ServerConfig:
    from ..formats import parse_grid, parse_lab
    from .server import ServerConfig

    setup = setup or choose_setup(args)
    params, lab, grid = load_params(args, setup)
    autostart = args.autostart or bool(args.agent)
    exit_on_finish = args.exit_on_finish if args.exit_on_finish is not None else args.sync or autostart
    return ServerConfig(
        lab=parse_lab(lab),
        grid=parse_grid(grid),
        params=params,
        host=args.host,
        port=args.port,
        scoring=setup.scoring,
        loop_order=args.loop_order or setup.preset.loop_order,  # a preset's own, never its path's
        log_path=args.log,
        sync=args.sync,
        sync_timeout_ms=args.sync_timeout,
        silent_after_s=args.sync_silence,
        sync_settle_ms=args.sync_settle,
        sync_proc=args.sync_proc,
        autostart=autostart,
        autostart_robots=robots_wanted(args),
        exit_on_finish=exit_on_finish,
        grace_s=args.grace,
        max_seconds=args.max_seconds,
        seed=args.seed,
        gps_offset=_gps_offset(args),
        quiet=args.quiet,
    )


def check(config: ServerConfig) -> str | None:
    """A reason the run cannot work as asked (the config's own checks)."""
    if not 0 <= config.port <= MAX_PORT:
        return f"--port {config.port}: a port is 0..{MAX_PORT}"
    slots = len(config.grid.positions)
    if config.autostart and config.autostart_robots > slots:
        return f"--robots {config.autostart_robots}: the grid has only {slots} slot(s)"
    return log_problem(config.log_path)


# --- running ---------------------------------------------------------------------------------


def _fail(text: str, agents: Agents | None = None, sock: socket.socket | None = None) -> int:
    if agents is not None:
        agents.stop(wait=0.5)
    if sock is not None:
        sock.close()
    say(text)
    return 2


def _loop_order_problem(order: str | None) -> str | None:
    """Checked after the bind: the turn orders live with the C1 scorer, too heavy to import before it."""
    from ..scoring.control import TURN_ORDERS

    if order is None or order in TURN_ORDERS:
        return None
    return f"--loop-order {order}: one of {', '.join(TURN_ORDERS)}"


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    bound = adopt_early(argv) or bind(argv)  # the flags checked, the port bound (flags.py)
    if isinstance(bound, int):
        return bound
    try:
        setup = choose_setup(bound.args)
    except FileNotFoundError as err:  # an unknown --challenge
        return _fail(str(err), sock=bound.sock)
    problem = _loop_order_problem(bound.args.loop_order)
    if problem:
        return _fail(problem, sock=bound.sock)
    from .agents import Agents  # after the bind: it imports subprocess

    agents = Agents()
    try:
        return _start_and_serve(bound.args, setup, bound.sock, agents)
    finally:
        agents.stop(wait=0.5)  # also on Ctrl-C during the build, or any error: no agent is left behind


def _detach(server: Server) -> None:
    """``--background``: fork once the server is built; the parent leaves at once (status 0), so
    ``serve --background && agent`` starts the agent when a registration is answered within a
    cycle; the child serves on."""
    import os

    pid = os.fork()
    if pid == 0:
        return
    say(f"serving in the background (pid {pid}) on {server.config.host}:{server.port}")
    os._exit(0)  # the sockets, the log and the loop are the child's now


def _start_and_serve(args: argparse.Namespace, setup: Setup, sock: socket.socket, agents: Agents) -> int:
    built = _build(args, setup, sock)
    if isinstance(built, str):
        return _fail(built, agents, sock)
    server, config = built
    _announce(args, setup, config, server)
    if args.background:
        _detach(server)  # before --web: the viewer process is the serving child's (it ends with its stdin)
    viewer = _start_web(args, config, server)
    if isinstance(viewer, str):
        server.close()
        return _fail(viewer, agents)
    # The agents start once the server is built, so a registration is answered within a cycle
    # however loaded the machine (pClient gives its Reply 2 s): what is slow is already done.
    try:
        agents.start(agent_commands(args), server.port)
    except (OSError, ValueError) as err:
        server.close()
        return _fail(f"--agent: {err}", agents)
    return _serve(server, agents, config)


def _build(args: argparse.Namespace, setup: Setup, sock: socket.socket) -> tuple[Server, ServerConfig] | str:
    """The Server on the bound socket, or the one-line reason it cannot be built."""
    from ..formats import FormatError
    from .server import Server

    try:
        config = config_from_args(args, setup)
        problem = check(config)
        if problem:
            return problem
        unviewable = _lab_unviewable(config) if args.web is not None else None
        if unviewable:  # the browser viewer asked for could never draw the lab
            return f"--web: {unviewable}"
        return Server(config, sock=sock), config
    except (FormatError, FileNotFoundError) as err:
        return str(err)
    except ValueError as err:  # a lab the scoring mode cannot score (a beacon off the line network)
        return f"--scoring {setup.scoring}: {err}"


def _announce(args: argparse.Namespace, setup: Setup, config: ServerConfig, server: Server) -> None:
    how = "sync" if config.sync else "realtime"
    start = "autostart" if config.autostart else "waiting for a viewer's Start"
    if args.agent:
        start = f"autostart, starting {len(agent_commands(args))} agent(s)"
    say(f"listening on {config.host}:{server.port} ({how}, {start})")
    p = config.params
    mode = setup.mode_note if setup.mode_note.startswith("mode 0,") else f"mode {setup.scoring}, {setup.mode_note}"
    say(f"lab {p.lab}, grid {p.grid}, params {_written_name(setup.param)}; {mode}")
    warning = reach_warning(config.host)
    if warning:
        say(f"warning: {warning}")
    unviewable = None if args.web is not None or args.quiet else _lab_unviewable(config)
    if unviewable:
        say(f"warning: {unviewable}; viewers get no lab (agents and the log are not affected)")


def _lab_unviewable(config: ServerConfig) -> str | None:
    """Why a viewer cannot get the lab (its walls written out exceed one datagram), or None. Not
    an error without --web: the run, its agents and its log work without viewers."""
    from ..formats import FormatError
    from ..formats.lab import check_lab_fits_datagram

    try:
        check_lab_fits_datagram(config.lab, config.params.lab or "the lab")
    except FormatError as err:
        return str(err)
    return None


def _start_web(args: argparse.Namespace, config: ServerConfig, server: Server) -> str | None:
    if args.web is None:
        return None
    try:
        from ..web.spawn import ViewerProcess  # a child process: the cycle loop keeps its core

        url = ViewerProcess(config.host, server.port, args.web).url
    except (RuntimeError, OSError) as err:
        return f"--web {args.web}: {err}"
    say(f"viewer at {url}")
    return None


class _Signals:
    """SIGTERM and SIGHUP end the run as Ctrl-C does: the loop stops, the log is closed, the
    summary printed."""

    def __init__(self, server: Server) -> None:
        self.server, self.received = server, 0
        self._old = {sig: signal.signal(sig, self._handle) for sig in (signal.SIGTERM, signal.SIGHUP)}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.received = signum
        self.server.shutdown()

    def restore(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _watch_agents(agents: Agents, server: Server, grace: float) -> None:
    """Every agent gone (before the run, or during it): nothing drives the robots any more, so
    serve stops ``grace`` s later rather than run the remaining cycles on their last commands."""
    while not server.stopping:
        if agents.all_exited():
            time.sleep(grace)
            server.shutdown()
            return
        time.sleep(AGENT_POLL_S)


def _serve(server: Server, agents: Agents, config: ServerConfig) -> int:
    status = 0
    signals = _Signals(server)
    if agents.agents:
        threading.Thread(target=_watch_agents, args=(agents, server, config.grace_s), daemon=True).start()
    try:
        server.run()
    except KeyboardInterrupt:
        server.close()
        status = 130
    except ValueError as err:  # a lab the scoring mode cannot score (e.g. --scoring 1 without a loop)
        server.close()
        say(f"--scoring {config.scoring}: {err}")
        status = 2
    finally:
        signals.restore()
    if signals.received:
        status = 128 + signals.received
        say(f"stopped by {signal.Signals(signals.received).name}")
    agents.stop()
    for line in server.summary() + agents.summary():
        say(line)
    return status
