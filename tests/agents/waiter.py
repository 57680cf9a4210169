"""A test agent whose speed is a parameter: it waits ``WAIT_CYCLES`` cycles (environment variable,
default 300) in its start cell, then does what ``oracle`` does: hands in the reference map and the
best tour and finishes there. Every run is perfect, and its finish cycle grows with the variable,
so a tuner that minimises cycles must find a lower value than the default.
"""

from __future__ import annotations

import os
from pathlib import Path

from contract import arguments, connect, wait_for_start
from oracle import hand_in


def main() -> None:
    args = arguments()
    wait = int(os.environ.get("WAIT_CYCLES", "300"))
    link = connect(args)
    wait_for_start(link)
    start = link.readSensors().time
    while link.readSensors().time < start + wait:
        link.driveMotors(0.0, 0.0)
    hand_in(Path(args.base))
    link.finish()
    link.close()


if __name__ == "__main__":
    main()
