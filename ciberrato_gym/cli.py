"""The ``ciberrato-gym`` command line: one sub-command per job, each a module's ``main``.

Sub-commands are resolved lazily, so ``ciberrato-gym replay`` does not import the server.
Every sub-command runs through :func:`ciberrato_gym.errors.guarded`: bad input ends in one
``error: …`` line and exit 2, Ctrl-C in one line and exit 130; ``--debug`` shows the traceback.
A reader that stops early (``ciberrato-gym rollout --list-policies | head -1``) ends the command
quietly, as it ends any Unix tool.

Every command, here and in the baselines, spells a flag of the same meaning the same way:
``--param FILE`` (a parameters XML), ``--jobs N`` (processes at once), ``-o/--out PATH`` (what it
writes). A renamed flag's old spelling (:data:`RENAMED_FLAGS`) still works, hidden from ``--help``
(:func:`keep_old_spelling`), so existing scripts keep running; ``tests/core/test_cli_convention.py``
walks every parser.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Any

from . import __version__
from .errors import EXIT_PIPE as EXIT_PIPE  # the status a closed pipe ends a command with
from .errors import guarded, quiet_on_closed_pipe, split_debug

# name -> (module, function, one-line help)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "rollout": ("ciberrato_gym.rollout", "main", "run an episode of any task with any policy and grade it"),
    "replay": ("ciberrato_gym.replay", "main", "replay a reference trace; --check compares it"),
    "fidelity": ("ciberrato_gym.fidelity", "main", "replay every reference trace and log (docs/fidelity.md)"),
    "bench": ("ciberrato_gym.bench", "main", "measure env steps/s and reset time"),
    "reference": ("ciberrato_gym.scoring.cli", "reference_main", "write mapping.out / planning.out for a lab"),
    "score": ("ciberrato_gym.scoring.cli", "score_main", "score an agent's .map or .path file officially"),
    "generate": ("ciberrato_gym.mazegen", "main", "generate a random 14x7 wall maze or a line lab (lab + grid)"),
    "serve": ("ciberrato_gym.server.cli", "main", "a drop-in CiberRato simulator over UDP"),
    "view": ("ciberrato_gym.web.cli", "main", "replay a log or trace, or watch a live run, in a web browser"),
    "grade": ("ciberrato_gym.grade.cli", "main", "grade your own agent over many mazes and seeds (JSONL, table, plot)"),
    # Imported only when run: the race is the baselines' (extra rl), not the core's.
    "tune-agent": (
        "baselines.rl.tune_agent",
        "main",
        "tune your own agent's parameters (race, validate, held-out test)",
    ),
}

# Old spelling -> the convention's; the old ones are accepted but not shown (keep_old_spelling).
RENAMED_FLAGS: dict[str, str] = {"--params": "--param", "--workers": "--jobs", "--output": "--out"}


def keep_old_spelling(parser: Any, action: argparse.Action) -> argparse.Action:
    """Let ``parser`` (or its argument group) also take ``action``'s flag by its old name, hidden from --help.

    ``parser.add_argument`` returns ``action``: ``keep_old_spelling(p, p.add_argument("--jobs", ...))``.
    """
    old = [name for name, new in RENAMED_FLAGS.items() if new in action.option_strings]
    if not old:
        raise ValueError(f"{'/'.join(action.option_strings)} has no old spelling in RENAMED_FLAGS")
    parser.add_argument(
        *old,
        dest=action.dest,
        type=action.type,
        nargs=action.nargs,
        choices=action.choices,
        default=argparse.SUPPRESS,  # the new flag's default stands when neither is given
        help=argparse.SUPPRESS,
    )
    return action


# The baselines' runners are modules of the baselines package (installed beside ciberrato_gym,
# extras classical / rl), not sub-commands: the core never imports them.
BASELINE_RUNNERS: dict[str, str] = {
    "baselines.classical.run": "the classical C4 agent on named, test or train mazes",
    "baselines.line.run": "the line follower on the C1 line labs (2022/23, 2023/24)",
    "baselines.rl.tune": "tune the agent's gains: PPO, SAC, CMA-ES, random, TPE",
    "baselines.rl.racing": "race gains + structure on common episodes (shared study)",
    "baselines.rl.sensitivity": "sensitivity of the cycles to each tuned parameter",
    "baselines.rl.sb3_race": "PPO over the racing search space",
    "baselines.rl.evaluate": "compare parameter sets on the held-out mazes",
    "baselines.rl.plots": "the held-out comparison as a picture",
}


def _usage() -> str:
    lines = ["usage: ciberrato-gym [--version] COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  {name:10s} {text}" for name, (_, _, text) in COMMANDS.items()]
    lines += ["", "baseline runners (in the baselines package; docs: classical, line, tuning):"]
    lines += [f"  python -m {module:25s}  {text}" for module, text in BASELINE_RUNNERS.items()]
    lines.append("\n'ciberrato-gym COMMAND --help' describes a command's arguments; --debug shows tracebacks.")
    return "\n".join(lines)


def _top_level(args: list[str]) -> int:
    """``--help`` and ``--version``, which print without running a command."""
    print(f"ciberrato-gym {__version__}" if args[0] in ("-V", "--version") else _usage())
    return 0


def main(argv: list[str] | None = None) -> int:
    args, debug = split_debug(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help", "-V", "--version"):
        return quiet_on_closed_pipe(_top_level)(args or ["--help"])
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"ciberrato-gym: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module, func, _ = COMMANDS[name]
    try:
        entry = getattr(importlib.import_module(module), func)
    except (ImportError, AttributeError) as err:
        print(f"ciberrato-gym: command {name!r} is not available ({err})", file=sys.stderr)
        return 2
    return guarded(entry, rest, debug)  # guarded also ends quietly on a closed pipe


if __name__ == "__main__":
    sys.exit(main())
