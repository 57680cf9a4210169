"""``load_run``: read any recorded run the viewer replays, choosing the reader by content.

A file whose first non-blank character is ``{`` is a ``ciberrato-trace/1`` file; anything
else is read as a simulator log (spec §10). Errors name files, never their paths: the page
shows them.
"""

from __future__ import annotations

from pathlib import Path

from ..formats import FormatError
from .logfile import log_run
from .scene import Run
from .tracefile import read_trace_run


def load_run(path: str | Path) -> Run:
    """The run in ``path``. OSError: unreadable; FormatError: readable but not a usable run."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{path} is a directory, not a run file")
    with open(path, "rb") as fh:
        head = fh.read(4096).lstrip()
    if not head:
        raise FormatError(path.name, "the file is empty")
    try:
        return read_trace_run(path) if head.startswith(b"{") else log_run(path)
    except LookupError as err:  # the XML parser's, for an encoding its declaration names
        raise FormatError(path.name, f"declares an encoding that cannot be read ({err})") from None
