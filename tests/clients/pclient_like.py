"""A stand-in for the official sample agent ``pClient/mainRob.py``, written from the protocol
(spec §9, §11) only: the same command line (``-h HOST -p POS -r NAME``), one registration and
a 2 s time-out (``croblink_like``), and in each cycle its LEDs and its motors as separate
datagrams, as pClient's ``setVisitingLed`` / ``setReturningLed`` and ``driveMotors`` send them.
It waits for Start, wanders away from walls, lights VisitingLed on a target, and exits with a
``TimeoutError`` (status 1) when the Measures stop, as pClient does.

Run as a script (copied next to ``croblink_like.py``) by the README test; prints one line per
cycle like the sample agent.
"""

from __future__ import annotations

import sys

try:
    from croblink_like import CRobLinkAngs
except ImportError:  # imported from the tests package
    from clients.croblink_like import CRobLinkAngs

ANGLES = [0.0, 60.0, -60.0, 180.0]


def options(argv: list[str]) -> tuple[str, int, str, int]:
    """pClient's ``-h HOST -p POS -r NAME``, plus ``--port`` (pClient has 6000 built in) for tests."""
    host, pos, name, port = "localhost", 1, "pClient1", 6000
    for flag, value in zip(argv[::2], argv[1::2]):
        if flag in ("-h", "--host"):
            host = value
        elif flag in ("-p", "--pos"):
            pos = int(value)
        elif flag in ("-r", "--robname"):
            name = value
        elif flag == "--port":
            port = int(value)
    return host, pos, name, port


def steer(ir: list[float]) -> tuple[float, float]:
    if max(ir) > 5.0:
        return -0.1, 0.1
    if ir[1] > 2.7:
        return 0.1, 0.0
    if ir[2] > 2.7:
        return 0.0, 0.1
    return 0.1, 0.1


def main(argv: list[str]) -> int:
    host, pos, name, port = options(argv)
    robot = CRobLinkAngs(name, pos, ANGLES, host, port)
    if robot.status != 0:
        print("Connection refused or error")
        return 1
    running = False
    while True:
        m = robot.readSensors()  # a TimeoutError ends the agent, as in pClient
        running = running or m.start
        if not running:
            continue
        if m.ground == 0 and not m.visitingLed:
            robot.setVisitingLed(True)
        left, right = steer(m.irSensor)
        robot.driveMotors(left, right)
        print("Go" if left == right else "Turn", flush=False)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
