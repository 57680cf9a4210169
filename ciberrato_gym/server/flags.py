"""serve's flags, checked, and its public port bound: what comes before anything slow (stdlib only).

``bind`` parses and checks the flags (one line, exit 2) and binds the registration port. Run as
the ``ciberrato-gym`` command, the launcher (:mod:`ciberrato_gym.launch`) calls it through
``bind_early`` before the package imports Gymnasium, and ``cli.main`` adopts the socket. So this
module imports only the standard library and the package's import-free ``constants``,
``defaults`` and ``listen``: every import here delays the bind of every ``serve``. For that
reason the help texts name the preset's challenge and year as text (``resources`` imports
dataclasses); a test holds them to ``resources.DEFAULT_CHALLENGE`` and ``DEFAULT_YEAR``.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import socket
import sys

from ..constants import DEFAULT_PORT, GLIBC_DEFAULT_GPS_OFFSET
from .defaults import AUTOSTART_ROBOTS, DEFAULT_HOST, DEFAULT_WEB_PORT, GRACE_S, SYNC_ANSWER_TIMEOUT_MS, SYNC_SILENCE_S
from .listen import bind_public

MAX_PORT = 65535
PREFIX = "ciberrato-gym serve"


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
    ours.add_argument("--challenge", metavar="NAME", help="an official challenge's files and mode (default C4)")
    ours.add_argument("--year", metavar="YEAR", help="the year of --challenge (default rmi-2425)")
    ours.add_argument(
        "--loop-order",
        metavar="ORDER",
        help="--scoring 1's turn order, 2122 or 2425 (§8.1; default: the challenge's, else 2425)",
    )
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
        const=DEFAULT_WEB_PORT,
        metavar="PORT",
        help=f"watch the run in a browser on PORT (default: off; PORT default {DEFAULT_WEB_PORT}; the web extra)",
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


def log_problem(log: str | None) -> str | None:
    """The --log file's folder does not exist (checked before the bind)."""
    if log is not None and not os.path.isdir(os.path.dirname(os.path.abspath(log))):
        return f"--log {log}: the folder does not exist"
    return None


def say(text: str) -> None:
    print(f"{PREFIX}: {text}", file=sys.stderr, flush=True)


def fail(text: str) -> int:
    """One line on stderr; the exit status of bad input (2)."""
    say(text)
    return 2


class Bound:
    """The checked flags and the public port bound: all that comes before the slow imports."""

    def __init__(self, argv: list[str], args: argparse.Namespace, sock: socket.socket) -> None:
        self.argv, self.args, self.sock = argv, args, sock


_early: Bound | None = None  # bound by the launcher (bind_early), adopted by cli.main


def bind(argv: list[str]) -> Bound | int:
    """Check the flags and bind the public port; or the exit status (2) after one line."""
    args = build_parser().parse_args(argv)
    problem = check_flags(args) or log_problem(args.log)
    if problem:
        return fail(problem)
    try:
        sock = bind_public(args.host, args.port)  # first: registrations queue from now on
    except OSError as err:
        return fail(bind_problem(args.host, args.port, err))
    return Bound(list(argv), args, sock)


def bind_early(argv: list[str]) -> None:
    """The launcher's step (:mod:`ciberrato_gym.launch`), before the package's heavy imports:
    ``bind``, kept for ``cli.main`` with the same arguments. Bad flags end the process here."""
    global _early
    bound = bind(argv)
    if isinstance(bound, int):
        raise SystemExit(bound)
    _early = bound


def adopt_early(argv: list[str]) -> Bound | None:
    """The port the launcher bound for these arguments, if any (taken once)."""
    global _early
    bound, _early = _early, None
    if bound is not None and bound.argv != argv:
        bound.sock.close()  # bound for another command line: not this run's
        return None
    return bound


def bind_problem(host: str, port: int, err: OSError) -> str:
    if err.errno == errno.EADDRINUSE:
        return f"port {port} on {host} is taken (another simulator or server is running?); give another --port"
    return f"cannot bind {host}:{port}: {err.strerror or err}"
