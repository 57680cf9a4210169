"""A test agent whose speed is a parameter: it waits ``WAIT_CYCLES`` cycles (environment variable,
default 300) in its start cell, then does what ``oracle`` does: hands in the reference map and the
best tour and finishes there. Every run is perfect, and its finish cycle grows with the variable,
so a tuner that minimises cycles must find a lower value than the default.
"""

from __future__ import annotations

import os
from pathlib import Path

from contract import arguments, connect, wait_for_start
from oracle import parse, route, targets


def main() -> None:
    args = arguments()
    wait = int(os.environ.get("WAIT_CYCLES", "300"))
    link = connect(args)
    wait_for_start(link)
    start = link.readSensors().time
    while link.readSensors().time < start + wait:
        link.driveMotors(0.0, 0.0)
    base = Path(args.base)
    rows, tour = parse((base.parent / "planning.out").read_text())
    where = targets(rows)
    path = [(0, 0)]
    for a, b in zip(tour, tour[1:]):
        path += route(rows, where[a], where[b])
    Path(f"{base}.map").write_text("\n".join(rows[:27]) + "\n")
    Path(f"{base}.path").write_text("".join(f"{x} {y}\n" for x, y in path))
    link.finish()
    link.close()


if __name__ == "__main__":
    main()
