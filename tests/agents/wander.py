"""A test agent that wanders (the reactive wanderer of ``tests/clients/patterns.py``) for
``WANDER_CYCLES`` cycles (default 200), sends Finish wherever it is, and writes a map and path that
hold only its start (``WANDER_NO_FILES=1``: it writes none). A grader must record it finished,
most likely away from the start, with low map and path scores (or none handed in)."""

from __future__ import annotations

import os
from pathlib import Path

from contract import arguments, connect, drive, wait_for_start, wander


def main() -> None:
    args = arguments()
    link = connect(args)
    wait_for_start(link)
    cycles = int(os.environ.get("WANDER_CYCLES", "200"))
    m = link.readSensors()
    while m.time < min(cycles, link.simTime - 1):
        link.send(drive(*wander(m)))
        m = link.readSensors()
    if os.environ.get("WANDER_NO_FILES") != "1":
        rows = [" " * 55 for _ in range(27)]
        rows[13] = rows[13][:27] + "I" + rows[13][28:]
        Path(f"{args.base}.map").write_text("\n".join(rows) + "\n")
        Path(f"{args.base}.path").write_text("0 0\n")
    link.finish()
    link.readSensors()
    print(f"finished at cycle {m.time}", flush=True)
    link.close()


if __name__ == "__main__":
    main()
