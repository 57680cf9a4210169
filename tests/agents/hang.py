"""A test agent that hangs: it registers (unless ``HANG_EARLY=1``) and then sleeps for ever
without answering, and ignores SIGTERM. A grader must kill it (its whole process group) at the
run's wall-time limit and record the timeout."""

from __future__ import annotations

import os
import signal
import time

from contract import arguments, connect


def main() -> None:
    args = arguments()
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # only SIGKILL ends it
    if os.environ.get("HANG_EARLY") != "1":
        connect(args)
    print("hang agent: sleeping", flush=True)
    while True:
        time.sleep(60)


if __name__ == "__main__":
    main()
