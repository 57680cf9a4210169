"""``ciberrato-gym serve``: the official simulator's flags (§12) plus sync/autostart, into a Server."""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path

from ..constants import DEFAULT_PORT, GLIBC_DEFAULT_GPS_OFFSET
from ..formats import FormatError, SimParams, parse_grid, parse_lab, parse_params
from ..resources import labs_dir, preset
from .server import Server, ServerConfig

MAX_PORT = 65535


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="ciberrato-gym serve",
        description="A drop-in CiberRato simulator over UDP (default: the RMI 2024/25 C4 preset).",
        allow_abbrev=False,
    )
    official = ap.add_argument_group("flags of the official simulator")
    official.add_argument("--lab", help="Lab XML (default: the param file's Lab, else the C4 preset)")
    official.add_argument("--grid", help="Grid XML (default: the param file's Grid, else the C4 preset)")
    official.add_argument("--param", help="Parameters XML (default: the C4 preset config)")
    official.add_argument("--log", help="write the log file (§10)")
    official.add_argument("--port", type=int, default=DEFAULT_PORT, help="registration port (0 = any free port)")
    official.add_argument("--scoring", type=int, default=0, choices=range(8), help="scoring mode (§8)")
    official.add_argument("--gps", action="store_true", help="switch the GPS on")
    official.add_argument("--beacon", action="store_true", help="switch the beacon sensor on")
    official.add_argument("--compass", action="store_true", help="switch the compass on")
    official.add_argument("--showactions", action="store_true", help="ShowActions in the written parameters")
    official.add_argument("--showgraph", type=int, metavar="ID", help="accepted and ignored (no GUI)")
    ours = ap.add_argument_group("ciberrato-gym additions")
    mode = ours.add_mutually_exclusive_group()
    mode.add_argument("--sync", action="store_true", help="step as soon as every running robot has answered")
    mode.add_argument("--realtime", action="store_true", help="one cycle per CycleTime ms (the default)")
    ours.add_argument("--sync-timeout", type=float, metavar="MS", help="sync: wait at most MS for an answer (1000)")
    ours.add_argument(
        "--sync-silence", type=float, default=2.0, metavar="S", help="sync: stop waiting for a robot silent S s (2)"
    )
    ours.add_argument(
        "--sync-settle", type=float, default=0.0, metavar="MS", help="sync: answered = MS without a datagram (auto)"
    )
    ours.add_argument(
        "--sync-proc",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="sync: ask /proc whether a local agent has finished answering (default on)",
    )
    ours.add_argument("--autostart", action="store_true", help="start the run when the robots have registered")
    ours.add_argument("--robots", type=int, default=1, metavar="N", help="--autostart waits for N robots (1)")
    ours.add_argument(
        "--exit-on-finish",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="exit when the run has finished (default: on with --sync or --autostart)",
    )
    ours.add_argument("--grace", type=float, default=1.0, metavar="S", help="seconds served after the finish (1)")
    ours.add_argument("--max-seconds", type=float, metavar="S", help="exit after this wall time in any case")
    ours.add_argument("--host", default="127.0.0.1", help="address to bind (the original binds 0.0.0.0)")
    ours.add_argument("--seed", type=int, help="seed of every random draw (noise, GPS offset)")
    ours.add_argument("--gps-offset", type=float, nargs=2, metavar=("X", "Y"), help="fix the GPS offset")
    ours.add_argument(
        "--glibc-gps", action="store_true", help="the offset a fresh glibc simulator draws (840.188, 394.383)"
    )
    ours.add_argument("--quiet", action="store_true", help="no warnings on stderr")
    ours.add_argument(
        "--web", type=int, nargs="?", const=8000, metavar="PORT", help="watch the run in a browser (8000; web extra)"
    )
    return ap


def load_params(args: argparse.Namespace) -> tuple[SimParams, Path, Path]:
    """Parameters with the command-line overrides, and the lab and grid paths to load."""
    lab0, grid0, config0 = preset()
    params = parse_params(args.param or config0)
    lab = Path(args.lab or params.lab or lab0)
    grid = Path(args.grid or params.grid or grid0)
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


def config_from_args(args: argparse.Namespace) -> ServerConfig:
    params, lab, grid = load_params(args)
    exit_on_finish = args.exit_on_finish if args.exit_on_finish is not None else args.sync or args.autostart
    return ServerConfig(
        lab=parse_lab(lab),
        grid=parse_grid(grid),
        params=params,
        host=args.host,
        port=args.port,
        scoring=args.scoring,
        log_path=args.log,
        sync=args.sync,
        sync_timeout_ms=args.sync_timeout,
        silent_after_s=args.sync_silence,
        sync_settle_ms=args.sync_settle,
        sync_proc=args.sync_proc,
        autostart=args.autostart,
        autostart_robots=max(1, args.robots),
        exit_on_finish=exit_on_finish,
        grace_s=args.grace,
        max_seconds=args.max_seconds,
        seed=args.seed,
        gps_offset=_gps_offset(args),
        quiet=args.quiet,
    )


def check(config: ServerConfig) -> str | None:
    """A reason the run cannot work as asked, found before binding."""
    if not 0 <= config.port <= MAX_PORT:
        return f"--port {config.port}: a UDP port is 0..{MAX_PORT}"
    slots = len(config.grid.positions)
    if config.autostart and config.autostart_robots > slots:
        return f"--robots {config.autostart_robots}: the grid has only {slots} slot(s)"
    if config.log_path is not None and not Path(config.log_path).resolve().parent.is_dir():
        return f"--log {config.log_path}: the folder does not exist"
    return None


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        config = config_from_args(args)
        problem = check(config)
        if problem:
            print(f"ciberrato-gym serve: {problem}", file=sys.stderr)
            return 2
        server = Server(config)
    except (FormatError, FileNotFoundError) as err:
        print(f"ciberrato-gym serve: {err}", file=sys.stderr)
        return 2
    except ValueError as err:  # a lab the scoring mode cannot score (a beacon off the line network)
        print(f"ciberrato-gym serve: --scoring {args.scoring}: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"ciberrato-gym serve: {_bind_problem(args.host, args.port, err)}", file=sys.stderr)
        return 2
    how = "sync" if config.sync else "realtime"
    start = "autostart" if config.autostart else "waiting for a viewer's Start"
    where = f"{config.host}:{server.port}"
    print(f"ciberrato-gym serve: listening on {where} ({how}, {start})", file=sys.stderr, flush=True)
    if args.web is not None:
        try:
            from ..web.spawn import ViewerProcess  # a child process: the cycle loop keeps its core

            url = ViewerProcess(config.host, server.port, args.web).url
        except (RuntimeError, OSError) as err:
            server.close()
            print(f"ciberrato-gym serve: --web {args.web}: {err}", file=sys.stderr)
            return 2
        print(f"ciberrato-gym serve: viewer at {url}", file=sys.stderr, flush=True)
    status = 0
    try:
        server.run()
    except KeyboardInterrupt:
        server.close()
        status = 130
    except ValueError as err:  # a lab the scoring mode cannot score (e.g. --scoring 1 without a loop)
        print(f"ciberrato-gym serve: --scoring {config.scoring}: {err}", file=sys.stderr, flush=True)
        status = 2
    for line in server.summary():
        print(f"ciberrato-gym serve: {line}", file=sys.stderr, flush=True)
    return status


def _bind_problem(host: str, port: int, err: OSError) -> str:
    if err.errno == errno.EADDRINUSE:
        return f"port {port} on {host} is taken (another simulator or server is running?); give another --port"
    return f"cannot bind {host}:{port}: {err.strerror or err}"
