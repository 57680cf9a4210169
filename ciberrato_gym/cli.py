"""The ``ciberrato-gym`` command line: one sub-command per job, each a module's ``main``.

Sub-commands are resolved lazily, so ``ciberrato-gym replay`` does not import the server.
Every sub-command runs through :func:`ciberrato_gym.errors.guarded`: bad input ends in one
``error: …`` line and exit 2, Ctrl-C in one line and exit 130; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import importlib
import sys

from .errors import guarded, split_debug

# name -> (module, function, one-line help)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "rollout": ("ciberrato_gym.rollout", "main", "run an episode of any task with any policy and grade it"),
    "replay": ("ciberrato_gym.replay", "main", "replay a reference trace; --check compares it"),
    "fidelity": ("ciberrato_gym.fidelity", "main", "replay every reference trace and log (README tables)"),
    "bench": ("ciberrato_gym.bench", "main", "measure env steps/s and reset time"),
    "reference": ("ciberrato_gym.scoring.cli", "reference_main", "write mapping.out / planning.out for a lab"),
    "score": ("ciberrato_gym.scoring.cli", "score_main", "score an agent's .map or .path file officially"),
    "generate": ("ciberrato_gym.mazegen", "main", "generate a random 14x7 wall maze or a line lab (lab + grid)"),
    "serve": ("ciberrato_gym.server.cli", "main", "a drop-in CiberRato simulator over UDP"),
    "view": ("ciberrato_gym.web.cli", "main", "replay a log or trace, or watch a live run, in a web browser"),
    "grade": ("ciberrato_gym.grade.cli", "main", "grade your own agent over many mazes and seeds (JSONL, table, plot)"),
}


def _usage() -> str:
    lines = ["usage: ciberrato-gym COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  {name:10s} {text}" for name, (_, _, text) in COMMANDS.items()]
    lines.append("\n'ciberrato-gym COMMAND --help' describes a command's arguments; --debug shows tracebacks.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args, debug = split_debug(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(_usage())
        return 0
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
    return guarded(entry, rest, debug)


if __name__ == "__main__":
    sys.exit(main())
