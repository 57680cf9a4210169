"""``ciberrato-gym grade``: grade your own agent, unmodified, over many mazes and seeds (docs/grade.md).

    ciberrato-gym grade --maze test --episodes 3 --jobs 2 --out runs.jsonl --png runs.png -- ./run.sh
    ciberrato-gym grade --report hand=a.jsonl tuned=b.jsonl --png compare.png

A command without placeholders is started as the official start scripts start an agent
(``-c 4 -p 1 -r grade -h 127.0.0.k -f <run dir>/solution``); one with ``{host}``, ``{port}``,
``{pos}``, ``{out}``, ``{name}`` or ``{challenge}`` is filled in instead.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import sys
from pathlib import Path
from typing import NoReturn

from ..errors import EXIT_USAGE, check_output_path
from ..formats import FormatError
from . import result as results
from .agent import DEFAULT_EXIT_WAIT_S, DEFAULT_TIMEOUT_S, AgentSpec, absolute_paths, check_command
from .campaign import run_campaign
from .episode import plan
from .summary import statuses, table

DESCRIPTION = "Grade your own agent, unmodified, over many mazes and seeds (docs/grade.md)."
DEFAULT_MAZE = "rmi-2425-C4"
DEFAULT_OUT = "grade.jsonl"
MAX_PORT = 65535
_ENV_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class _Parser(argparse.ArgumentParser):
    """Bad flags end in one line (and exit 2), as every other bad input of the command line."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {message} (ciberrato-gym grade --help)", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def add_agent_arguments(group: argparse._ArgumentGroup, name: str, tail: int) -> None:
    """The flags that say how the agent is started and stopped (``grade`` and ``tune-agent``)."""
    group.add_argument("--agent", metavar="CMD", help="the agent command as one string (instead of '-- CMD ...')")
    group.add_argument("--env", action="append", default=[], metavar="NAME=VALUE", help="an agent variable")
    group.add_argument("--copy", type=Path, metavar="DIR", help="run the agent in a copy of DIR per run")
    group.add_argument("--label", help="the agent's name in the results (default: its program's)")
    group.add_argument("--name", default=name, help=f"robot name, the agent's -r (default {name})")
    group.add_argument("--port", type=int, default=6000, help="the port the agent registers on (default 6000)")
    limit = f"wall-time limit of a run, then the agent is killed (default {DEFAULT_TIMEOUT_S:g})"
    group.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, help=limit)
    wait = f"seconds the agent may take to exit after a run (default {DEFAULT_EXIT_WAIT_S:g})"
    group.add_argument("--exit-wait", type=float, default=DEFAULT_EXIT_WAIT_S, help=wait)
    group.add_argument(
        "--tail", type=int, default=tail, help=f"lines of the agent's output kept per run (default {tail})"
    )


def check_agent_arguments(args: argparse.Namespace) -> None:
    """One-line errors for the flags of :func:`add_agent_arguments`."""
    if not args.timeout > 0:
        raise ValueError(f"--timeout {args.timeout}: must be more than 0 seconds")
    if args.exit_wait < 0 or args.tail < 0:
        raise ValueError("--exit-wait and --tail cannot be negative")
    if not 1 <= args.port <= MAX_PORT:
        raise ValueError(f"--port {args.port}: a UDP port is 1..{MAX_PORT}")
    if args.copy is not None and not args.copy.is_dir():
        raise FormatError(str(args.copy), "--copy needs a folder")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="ciberrato-gym grade", description=DESCRIPTION, allow_abbrev=False,
                 usage="%(prog)s [options] -- COMMAND [ARGS...]  |  %(prog)s --report FILE... [--png PNG]")  # fmt: skip
    mazes = ap.add_argument_group("the runs")
    mazes.add_argument("--maze", default=DEFAULT_MAZE,
                       help="lab file, folder, maze name, official challenge (rmi-2122-C3 ...), 'named', 'test' or"
                            f" 'train' (default {DEFAULT_MAZE})")  # fmt: skip
    mazes.add_argument("--episodes", type=int, default=1, help="seeds per maze (default 1)")
    mazes.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    mazes.add_argument("--grid", type=Path, help="grid for every maze (default: each lab's own)")
    mazes.add_argument("--param", type=Path, help="config for every maze (default: the challenge's official one)")
    mazes.add_argument("--scoring", type=int, choices=range(8), help="scoring mode (default: the challenge's, §8.5.1)")
    mazes.add_argument("--pos", type=int, default=1, help="the robot's grid slot, the agent's -p (default 1)")
    add_agent_arguments(ap.add_argument_group("the agent"), name="grade", tail=20)
    out = ap.add_argument_group("the campaign")
    out.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at once (default: the cores)")
    out.add_argument(
        "-o", "--out", type=Path, default=Path(DEFAULT_OUT), help=f"results: a JSON line a run ({DEFAULT_OUT})"
    )
    out.add_argument("--resume", action="store_true", help="skip the runs --out already holds")
    out.add_argument("--keep", type=Path, metavar="DIR", help="keep every run's folder (output, map, path) in DIR")
    out.add_argument("--png", type=Path, help="plot the cycles per maze into this PNG")
    out.add_argument("--no-progress", action="store_true", help="no progress bar")
    out.add_argument("--report", nargs="+", metavar="[LABEL=]FILE",
                     help="run nothing: summarise (and --png plot) these results files, one box per file")  # fmt: skip
    return ap


def split_command(argv: list[str]) -> tuple[list[str], list[str]]:
    """(grade's own arguments, the agent command after the first ``--``)."""
    if "--" in argv:
        cut = argv.index("--")
        return argv[:cut], argv[cut + 1 :]
    return argv, []


def _env(pairs: list[str]) -> dict[str, str]:
    env = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not _ENV_NAME.fullmatch(name):
            raise ValueError(f"--env {pair!r}: expected NAME=VALUE")
        env[name] = value
    return env


def _label(command: tuple[str, ...]) -> str:
    """The agent's default label: the first file its program is given (``shim.py``), else the program."""
    named = next((part for part in command[1:] if Path(part).is_file()), command[0])
    return Path(named).name


def _check(args: argparse.Namespace) -> None:
    positive = {"--jobs": args.jobs, "--episodes": args.episodes, "--pos": args.pos}
    for flag, value in positive.items():
        if value < 1:
            raise ValueError(f"{flag} {value}: must be at least 1")
    check_agent_arguments(args)
    if args.keep is not None:
        if not args.keep.parent.is_dir():
            raise FormatError(str(args.keep), f"--keep: the folder {args.keep.parent} does not exist")
        args.keep.mkdir(exist_ok=True)
    check_output_path(args.out, "--out")
    check_output_path(args.png, "--png", (".png",))


def agent_from_args(args: argparse.Namespace, command: list[str]) -> AgentSpec:
    """The agent of the command line, its program checked."""
    if args.agent is not None and command:
        raise ValueError("give the agent command either with --agent or after '--', not both")
    parts = shlex.split(args.agent) if args.agent is not None else command
    if args.copy is None:  # the agent runs in another folder: files named relative to here are made absolute
        parts = list(absolute_paths(parts, Path.cwd()))
    spec = AgentSpec(
        command=tuple(parts),
        env=_env(args.env),
        copy=str(args.copy.resolve()) if args.copy is not None else None,
        label=args.label or (_label(tuple(parts)) if parts else "agent"),
        robot_name=args.name,
        port=args.port,
        timeout_s=args.timeout,
        exit_wait_s=args.exit_wait,
        tail_lines=args.tail,
    )
    check_command(spec)
    return spec


def report(specs: list[str], png: Path | None) -> int:
    """``--report``: the table of every results file, and one plot with a box per file."""
    check_output_path(png, "--png", (".png",))
    groups = []
    for spec in specs:
        label, sep, name = spec.partition("=")
        path = Path(name if sep else spec)
        groups.append((label if sep else path.stem, results.read(path)))
    for label, records in groups:
        print(f"\n{label}: {statuses(records) if records else 'no runs'}")
        if records:
            print(table(records))
    if png is not None:
        from .plot import plot

        plot(groups, png)
        print(f"\nwrote {png}")
    return 0


def main(argv: list[str] | None = None) -> int:
    own, command = split_command(list(sys.argv[1:] if argv is None else argv))
    args = build_parser().parse_args(own)
    if args.report:
        if command or args.agent:
            raise ValueError("--report runs nothing: give no agent command with it")
        return report(args.report, args.png)
    _check(args)
    agent = agent_from_args(args, command)
    episodes = plan(args.maze, args.episodes, args.seed, args.pos, args.grid, args.param, args.scoring)
    outcome = run_campaign(agent, episodes, args.out, args.jobs, args.resume, keep=args.keep,
                           progress=not args.no_progress)  # fmt: skip
    if outcome.interrupted:
        print(f"interrupted ({outcome.interrupted}): {len(outcome.records)} of {len(episodes)} runs are in {args.out}; "
              "the same command with --resume runs the rest", file=sys.stderr)  # fmt: skip
        return outcome.exit_status
    records = outcome.records
    print(f"{statuses(records)} (results in {args.out})" if records else "no runs")
    if records:
        print(table(records))
    if args.png is not None and records:
        from .plot import plot

        plot([(agent.label, records)], args.png)
        print(f"wrote {args.png}")
    return 0
