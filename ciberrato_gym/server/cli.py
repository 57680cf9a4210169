"""``ciberrato-gym serve``: the official simulator's flags (§12) plus sync/autostart, into a Server.

The order is what makes the start race-free: the flags are checked (one line, exit 2) and the
public port is bound (``bind``; run as the ``ciberrato-gym`` command, by the launcher
:mod:`ciberrato_gym.launch`, before the package imports Gymnasium); then the slow part is built
(the core's imports, the lab, the scorer), ``listening`` is printed, and only then are the
``--agent`` commands started. A registration sent meanwhile waits in the kernel's queue and is
answered in the first cycle. Heavy modules are imported inside functions for that reason.
"""

from __future__ import annotations

import argparse
import errno
import math
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

from ..constants import DEFAULT_PORT, GLIBC_DEFAULT_GPS_OFFSET
from ..resources import DEFAULT_CHALLENGE, DEFAULT_YEAR, Challenge, challenge, labs_dir, official_challenges
from .defaults import AUTOSTART_ROBOTS, DEFAULT_HOST, GRACE_S, SYNC_ANSWER_TIMEOUT_MS, SYNC_SILENCE_S, WEB_PORT
from .listen import bind_public, reach_warning

if TYPE_CHECKING:
    from ..formats import SimParams
    from .agents import Agents
    from .server import Server, ServerConfig

MAX_PORT = 65535
PREFIX = "ciberrato-gym serve"
AGENT_POLL_S = 0.1


def build_parser() -> argparse.ArgumentParser:
    """serve's flags; every help text states the default (plain text: argparse prints it as is)."""
    ap = argparse.ArgumentParser(
        prog="ciberrato-gym serve",
        description="A drop-in CiberRato simulator over UDP (default: the RMI 2024/25 C4 preset, scoring 3).",
        allow_abbrev=False,
    )
    official = ap.add_argument_group("flags of the official simulator")
    official.add_argument("--lab", help="Lab XML (default: the param file's Lab, else the preset's)")
    official.add_argument("--grid", help="Grid XML (default: the param file's Grid, else the preset's)")
    official.add_argument("--param", help="Parameters XML (default: the preset's config)")
    official.add_argument("--log", help="write the log file (§10; default: no log)")
    official.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"registration port, 0 = any free port (default {DEFAULT_PORT})"
    )
    official.add_argument(
        "--scoring",
        type=int,
        choices=range(8),
        help="scoring mode 0-7 (default: a preset's official mode, e.g. 3 for C4; with your own files 0)",
    )
    official.add_argument("--gps", action="store_true", help="switch the GPS on (default: as the param file)")
    official.add_argument(
        "--beacon", action="store_true", help="switch the beacon sensor on (default: as the param file)"
    )
    official.add_argument("--compass", action="store_true", help="switch the compass on (default: as the param file)")
    official.add_argument(
        "--showactions", action="store_true", help="ShowActions in the written parameters (default: as the param file)"
    )
    official.add_argument(
        "--showgraph", type=int, metavar="ID", help="accepted and ignored, there is no GUI (default: none)"
    )
    ours = ap.add_argument_group("ciberrato-gym additions")
    ours.add_argument(
        "--challenge", metavar="NAME", help=f"an official challenge's files and mode (default {DEFAULT_CHALLENGE})"
    )
    ours.add_argument("--year", metavar="YEAR", help=f"the year of --challenge (default {DEFAULT_YEAR})")
    ours.add_argument(
        "--agent",
        action="append",
        metavar="CMD",
        help="start this agent command once listening (shell-split; {pos}, {port} are replaced); implies "
        "--autostart; repeat it, or give --robots N, for several robots (default: none, start your agent yourself)",
    )
    ours.add_argument(
        "--background",
        action="store_true",
        help="return once listening and serve on in the background: serve --background && agent (default: off)",
    )
    mode = ours.add_mutually_exclusive_group()
    mode.add_argument(
        "--sync", action="store_true", help="step as soon as every running robot has answered (default: off)"
    )
    mode.add_argument("--realtime", action="store_true", help="one cycle per CycleTime ms (the default)")
    ours.add_argument(
        "--sync-timeout",
        type=float,
        metavar="MS",
        help=f"sync: wait at most MS ms for an answer (default {SYNC_ANSWER_TIMEOUT_MS:g})",
    )
    ours.add_argument(
        "--sync-silence",
        type=float,
        default=SYNC_SILENCE_S,
        metavar="S",
        help=f"sync: stop waiting for a robot that has sent nothing for S s (default {SYNC_SILENCE_S:g})",
    )
    ours.add_argument(
        "--sync-settle",
        type=float,
        default=0.0,
        metavar="MS",
        help="sync: a robot has answered after a datagram and then MS ms without one (default 0: the /proc or "
        "clock rule instead)",
    )
    ours.add_argument(
        "--sync-proc",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="sync: ask /proc whether a local agent has finished answering (default: on)",
    )
    ours.add_argument(
        "--autostart", action="store_true", help="start the run when the robots have registered (default: off)"
    )
    ours.add_argument(
        "--robots",
        type=int,
        metavar="N",
        help=f"robots --autostart waits for (default: one per --agent command, else {AUTOSTART_ROBOTS})",
    )
    ours.add_argument(
        "--exit-on-finish",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="exit when the run has finished (default: on with --sync, --autostart or --agent, else off)",
    )
    ours.add_argument(
        "--grace",
        type=float,
        default=GRACE_S,
        metavar="S",
        help=f"seconds served after the finish (default {GRACE_S:g})",
    )
    ours.add_argument(
        "--max-seconds", type=float, metavar="S", help="exit after this wall time in any case (default: no limit)"
    )
    ours.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=f"address to bind; the original binds 0.0.0.0 (default {DEFAULT_HOST})",
    )
    ours.add_argument(
        "--seed", type=int, help="seed of every random draw, noise and GPS offset (default: a fresh one per run)"
    )
    ours.add_argument(
        "--gps-offset",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        help="fix the GPS offset (default: drawn in [0, 1000) per run, as the original)",
    )
    ours.add_argument(
        "--glibc-gps",
        action="store_true",
        help="the offset a fresh glibc simulator draws, {:g} {:g} (default: off)".format(*GLIBC_DEFAULT_GPS_OFFSET),
    )
    ours.add_argument("--quiet", action="store_true", help="no warnings on stderr (default: off)")
    ours.add_argument(
        "--web",
        type=int,
        nargs="?",
        const=WEB_PORT,
        metavar="PORT",
        help=f"watch the run in a browser on PORT (default: off; PORT default {WEB_PORT}; the web extra)",
    )
    return ap


# --- checking the flags (before binding anything) ------------------------------------------------


def _numbers(args: argparse.Namespace) -> list[tuple[str, float | None, str]]:
    """(flag, value, rule) of every numeric flag; rule is one of ``>0``, ``>=0``, ``port``, ``any``."""
    offset = args.gps_offset or (None, None)
    return [
        ("--port", args.port, "port"),
        ("--web", args.web, "port"),
        ("--robots", args.robots, ">0"),
        ("--sync-timeout", args.sync_timeout, ">0"),
        ("--sync-silence", args.sync_silence, ">0"),
        ("--sync-settle", args.sync_settle, ">=0"),
        ("--grace", args.grace, ">=0"),
        ("--max-seconds", args.max_seconds, ">0"),
        ("--seed", args.seed, ">=0"),
        ("--gps-offset", offset[0], "any"),
        ("--gps-offset", offset[1], "any"),
    ]


def check_flags(args: argparse.Namespace) -> str | None:
    """The first numeric flag out of its range, as one line; None if all are fine."""
    for flag, value, rule in _numbers(args):
        if value is None:
            continue
        if not math.isfinite(value):
            return f"{flag} {value}: not a finite number"
        if rule == "port" and not 0 <= value <= MAX_PORT:
            return f"{flag} {value:g}: a port is 0..{MAX_PORT}"
        if rule == ">0" and value <= 0:
            return f"{flag} {value:g}: must be greater than 0"
        if rule == ">=0" and value < 0:
            return f"{flag} {value:g}: must be 0 or more"
    agents = args.agent or []
    if len(agents) > 1 and args.robots is not None and args.robots != len(agents):
        return f"--robots {args.robots} with {len(agents)} --agent commands: give one command, or one per robot"
    if args.year is not None and args.challenge is None:
        return "--year needs --challenge (e.g. --challenge C1 --year rmi-2425)"
    return None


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
    return _log_problem(config.log_path)


def _log_problem(log: str | None) -> str | None:
    if log is not None and not Path(log).resolve().parent.is_dir():
        return f"--log {log}: the folder does not exist"
    return None


# --- running ---------------------------------------------------------------------------------


def _say(text: str) -> None:
    print(f"{PREFIX}: {text}", file=sys.stderr, flush=True)


def _fail(text: str, agents: Agents | None = None, sock: socket.socket | None = None) -> int:
    if agents is not None:
        agents.stop(wait=0.5)
    if sock is not None:
        sock.close()
    _say(text)
    return 2


@dataclass
class Bound:
    """The checked flags, the files and mode, and the public port bound: all that comes before
    the slow imports."""

    argv: list[str]
    args: argparse.Namespace
    setup: Setup
    sock: socket.socket


_early: Bound | None = None  # bound by the launcher (bind_early), adopted by main


def bind(argv: list[str]) -> Bound | int:
    """Check the flags and bind the public port; or the exit status (2) after one line."""
    args = build_parser().parse_args(argv)
    problem = check_flags(args) or _log_problem(args.log)
    if problem:
        return _fail(problem)
    try:
        setup = choose_setup(args)
    except FileNotFoundError as err:
        return _fail(str(err))
    try:
        sock = bind_public(args.host, args.port)  # first: registrations queue from now on
    except OSError as err:
        return _fail(_bind_problem(args.host, args.port, err))
    return Bound(list(argv), args, setup, sock)


def bind_early(argv: list[str]) -> None:
    """The launcher's step (:mod:`ciberrato_gym.launch`), before the package's heavy imports:
    ``bind``, kept for ``main`` with the same arguments. Bad flags end the process here."""
    global _early
    bound = bind(argv)
    if isinstance(bound, int):
        raise SystemExit(bound)
    _early = bound


def _adopt_early(argv: list[str]) -> Bound | None:
    """The port the launcher bound for these arguments, if any (taken once)."""
    global _early
    bound, _early = _early, None
    if bound is not None and bound.argv != argv:
        bound.sock.close()  # bound for another command line: not this run's
        return None
    return bound


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    bound = _adopt_early(argv) or bind(argv)
    if isinstance(bound, int):
        return bound
    from .agents import Agents  # after the bind: it imports subprocess

    agents = Agents()
    try:
        return _start_and_serve(bound.args, bound.setup, bound.sock, agents)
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
    _say(f"serving in the background (pid {pid}) on {server.config.host}:{server.port}")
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
    _say(f"listening on {config.host}:{server.port} ({how}, {start})")
    p = config.params
    mode = setup.mode_note if setup.mode_note.startswith("mode 0,") else f"mode {setup.scoring}, {setup.mode_note}"
    _say(f"lab {p.lab}, grid {p.grid}, params {_written_name(setup.param)}; {mode}")
    warning = reach_warning(config.host)
    if warning:
        _say(f"warning: {warning}")
    unviewable = None if args.web is not None or args.quiet else _lab_unviewable(config)
    if unviewable:
        _say(f"warning: {unviewable}; viewers get no lab (agents and the log are not affected)")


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
    _say(f"viewer at {url}")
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
        _say(f"--scoring {config.scoring}: {err}")
        status = 2
    finally:
        signals.restore()
    if signals.received:
        status = 128 + signals.received
        _say(f"stopped by {signal.Signals(signals.received).name}")
    agents.stop()
    for line in server.summary() + agents.summary():
        _say(line)
    return status


def _bind_problem(host: str, port: int, err: OSError) -> str:
    if err.errno == errno.EADDRINUSE:
        return f"port {port} on {host} is taken (another simulator or server is running?); give another --port"
    return f"cannot bind {host}:{port}: {err.strerror or err}"
