"""A test agent that fails: it prints a line on stdout and one on stderr, registers (unless
``CRASH_EARLY=1``), reads a few Measures and dies with an uncaught exception (exit status 1).
A grader must record the crash, its exit status and these last lines."""

from __future__ import annotations

import os
import sys

from contract import arguments, connect


def main() -> None:
    args = arguments()
    print("crash agent: starting", flush=True)
    print("crash agent: about to fail", file=sys.stderr, flush=True)
    if os.environ.get("CRASH_EARLY") != "1":
        link = connect(args)
        for _ in range(3):
            link.readSensors()
    raise RuntimeError("the test agent crashed on purpose")


if __name__ == "__main__":
    main()
