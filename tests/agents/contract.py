"""What the project's test agents share: the official start-script arguments and the link to the server.

``-c C -p POS -r NAME -h HOST -f BASE`` (spec §8.4), plus ``--port P`` for a server on another port.
The link is the pClient-style client of ``tests/clients/croblink_like.py`` (spec §9), and the
wanderer the policy of ``tests/clients/patterns.py``: imported, not rewritten. Each agent can be
slowed down by ``AGENT_DELAY_S`` (seconds slept before registering), so that a test can
interrupt a campaign between two runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: the clients package

from clients.croblink_like import CRobLinkAngs  # noqa: E402
from clients.patterns import drive, wander  # noqa: E402, F401 - the wanderer's policy, for wander.py

IR_ANGLES = [0.0, 60.0, -60.0, 180.0]


def arguments() -> argparse.Namespace:
    ap = argparse.ArgumentParser(add_help=False)  # -h is the host, as in the start scripts
    ap.add_argument("-c", dest="challenge", default="4")
    ap.add_argument("-p", dest="pos", type=int, default=1)
    ap.add_argument("-r", dest="name", default="test")
    ap.add_argument("-h", dest="host", default="127.0.0.1")
    ap.add_argument("-f", dest="base", default="solution")
    ap.add_argument("--port", type=int, default=6000)
    return ap.parse_args()


def connect(args: argparse.Namespace) -> CRobLinkAngs:
    """Register the robot (after the optional ``AGENT_DELAY_S``)."""
    time.sleep(float(os.environ.get("AGENT_DELAY_S", "0")))
    link = CRobLinkAngs(args.name, args.pos, IR_ANGLES, host=args.host, port=args.port, timeout=5.0)
    if link.status != 0:
        sys.exit("registration refused")
    print(f"registered at {args.host}:{args.port}", flush=True)
    return link


def wait_for_start(link: CRobLinkAngs) -> None:
    while not link.readSensors().start:
        pass
