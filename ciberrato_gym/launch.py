"""The first step of ``import ciberrato_gym``, stdlib only: when this process is the
``ciberrato-gym serve`` command, its flags are checked and its registration port bound before
the package imports Gymnasium and NumPy.

pClient sends its registration once and gives up after 2 s (spec §9.2), and the package's
imports take most of a second on a loaded machine; a registration sent once the port is bound
waits in the kernel's queue and is answered in the first cycle. The process is the command when
it runs the console script ``ciberrato-gym`` or ``python -m ciberrato_gym`` with ``serve`` as
the first argument; ``serve``'s ``main`` then adopts the bound socket
(:func:`ciberrato_gym.server.flags.bind_early`). Every other import of the package does nothing
here.
"""

from __future__ import annotations

import os
import sys

PACKAGE = "ciberrato_gym"
SCRIPT = "ciberrato-gym"
SCRIPT_NAMES = (SCRIPT, f"{SCRIPT}.exe", f"{SCRIPT}-script.py", f"{SCRIPT}-script.pyw")  # as pip writes it
SERVE = "serve"
DEBUG_FLAG = "--debug"  # errors.DEBUG_FLAG (not imported: it imports traceback)


def command_args(argv: list[str] | None = None, orig_argv: list[str] | None = None) -> list[str] | None:
    """The arguments after the command name when this process runs the ``ciberrato-gym`` command
    (the console script, or ``python -m ciberrato_gym``); None otherwise."""
    argv = sys.argv if argv is None else argv
    orig = list(getattr(sys, "orig_argv", [])) if orig_argv is None else orig_argv
    if not argv:
        return None
    if argv[0] == "-m":
        # ``python -m PACKAGE ARGS``: the package is imported while argv[0] is still "-m", and the
        # module's name is the word before ARGS on the interpreter's own command line.
        n = len(argv)
        if len(orig) <= n:
            return None
        module = orig[-n]
        if module == f"-m{PACKAGE}" or (module == PACKAGE and len(orig) > n + 1 and orig[-n - 1] == "-m"):
            return argv[1:]
        return None
    return argv[1:] if os.path.basename(argv[0]) in SCRIPT_NAMES else None


def serve_args(argv: list[str] | None = None, orig_argv: list[str] | None = None) -> list[str] | None:
    """``serve``'s own arguments when this process is ``ciberrato-gym serve``; None otherwise
    (and with ``--debug``, which the command takes out: a debugging run binds in ``main``)."""
    args = command_args(argv, orig_argv)
    if not args or args[0] != SERVE or DEBUG_FLAG in args:
        return None
    return args[1:]


def bind_if_serving() -> None:
    """Bind ``serve``'s port now if this process is ``ciberrato-gym serve`` (bad flags: one line,
    exit 2, nothing bound)."""
    args = serve_args()
    if args is None:
        return
    from .server.flags import bind_early  # stdlib only, up to the bind

    bind_early(args)
