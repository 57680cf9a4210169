"""How every command ends on bad input: one ``error: …`` line on stderr and exit status 2.

``ciberrato-gym COMMAND`` (``cli.main``) and every ``python -m ciberrato_gym.X`` /
``python -m baselines.…`` entry point (:func:`run_cli`; ``tests/core/test_cleanup.py`` checks every
``__main__``) run their ``main`` through :func:`guarded`, so a
:class:`~ciberrato_gym.formats.FormatError`, a ``ValueError`` or ``OSError`` raised for the
user's input, or a missing optional dependency prints one line instead of a traceback; Ctrl-C
prints one line and exits 130; a reader that stops early (``… | head -1``) ends the command
quietly with exit 141, as it ends any Unix tool. ``--debug`` anywhere on the command line shows
the traceback too.
"""

from __future__ import annotations

import os
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

EXIT_USAGE = 2  # bad input, as argparse uses
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C
EXIT_PIPE = 141  # 128 + SIGPIPE: what a shell reports for a tool whose reader went away
DEBUG_FLAG = "--debug"
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".gif", ".bmp", ".webp", ".tif", ".tiff")  # what --png may write

# The top-level module of each optional dependency -> the pyproject extra that installs it.
OPTIONAL_EXTRAS = {
    "aiohttp": "web",
    "psycopg2": "rl",
    "filterpy": "classical",
    "stable_baselines3": "rl",
    "torch": "rl",
    "optuna": "rl",
    "cma": "rl",
    "tomli": "rl",  # baselines.rl reads its TOML search spaces with it on Python 3.10
    "matplotlib": "rl",
    "pygame": "render",
    "nbclient": "notebooks",
    "nbformat": "notebooks",
    "jupytext": "notebooks",
    "numba": "fast",  # the compiled IR kernel (physics.fast_ir)
}

Main = Callable[[list[str]], "int | None"]


def install_extra(extra: str) -> str:
    """How to install an extra: the package is installed from its checkout (it is on no index)."""
    return f'pip install -e ".[{extra}]" (in the ciberrato-gym checkout)'


def missing_extra(err: ImportError) -> str | None:
    """:func:`install_extra` advice when ``err`` is a missing optional dependency."""
    top = (err.name or "").split(".")[0]
    extra = OPTIONAL_EXTRAS.get(top)
    if extra is None:
        return None
    return f"{top} is not installed (an optional dependency); install it with: {install_extra(extra)}"


def describe(err: BaseException) -> str:
    """The one-line message for a user-input error."""
    if isinstance(err, ImportError):
        return missing_extra(err) or str(err)
    if isinstance(err, OSError) and err.strerror:
        return f"{err.filename}: {err.strerror}" if err.filename else err.strerror
    return str(err) or type(err).__name__


def check_output_path(path: str | os.PathLike | None, flag: str, suffixes: Sequence[str] = ()) -> None:
    """Refuse an output file that cannot be written, before a long run rather than after it.

    ``suffixes``: the accepted extensions (``--png``: ``IMAGE_SUFFIXES``, formats Pillow writes).
    """
    if path is None:
        return
    from .formats.errors import FormatError

    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise FormatError(str(path), f"is a folder; {flag} needs a file name")
    if not folder.is_dir():
        raise FormatError(str(path), f"cannot be written: the folder {folder} does not exist ({flag})")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise FormatError(str(path), f"cannot be written: permission denied ({flag})")
    if suffixes and path.suffix.lower() not in suffixes:
        raise FormatError(str(path), f"{flag} needs one of the extensions {', '.join(suffixes)}")


def split_debug(argv: Sequence[str]) -> tuple[list[str], bool]:
    """``argv`` without ``--debug``, and whether it was there."""
    args = [a for a in argv if a != DEBUG_FLAG]
    return args, len(args) != len(argv)


def quiet_on_closed_pipe(entry: Main) -> Callable[[list[str]], int]:
    """``entry`` that ends with exit 141 and no message when its standard output's reader is gone."""

    def run(argv: list[str]) -> int:
        try:
            try:
                status = int(entry(argv) or 0)
            finally:  # also after argparse's --help exit: buffered output meets a closed pipe here
                sys.stdout.flush()
            return status
        except BrokenPipeError:
            # Python would report the failed flush again at exit: point stdout at /dev/null first.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_PIPE

    return run


def guarded(main: Main, argv: list[str], debug: bool = False) -> int:
    """Run ``main(argv)``; user-input errors become one ``error:`` line and exit 2, Ctrl-C exit 130.

    A closed standard output (BrokenPipeError, an OSError but not the user's input) exits 141 quietly.
    """
    try:
        return quiet_on_closed_pipe(main)(argv)
    except KeyboardInterrupt:
        if debug:
            traceback.print_exc()
        print("interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ValueError, OSError, ImportError) as err:  # FormatError is a ValueError
        if isinstance(err, ImportError) and missing_extra(err) is None:
            raise  # a broken install or a bug, not the user's input: keep the traceback
        if debug:
            traceback.print_exc()
        print(f"error: {describe(err)}", file=sys.stderr)
        return EXIT_USAGE


def run_cli(main: Main, argv: Sequence[str] | None = None) -> NoReturn:
    """The ``if __name__ == "__main__":`` body of every command module."""
    args, debug = split_debug(sys.argv[1:] if argv is None else argv)
    sys.exit(guarded(main, args, debug))
