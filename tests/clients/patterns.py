"""Test agents for every answering pattern of real pClient agents (issue 10, spec §2.2, §9.3).

Each pattern is a deterministic policy: given the Measures it has just read, it returns the
Actions datagrams to send in answer (none = it reads again without acting) and whether it
first pauses to "plan". The same object drives the UDP server (:func:`run_udp`, in a thread
or, with ``python tests/clients/patterns.py``, in its own process) and the in-process
:class:`Simulator` (:func:`run_in_process`), so the two runs must be identical.

Patterns: ``one`` (one driveMotors per cycle), ``led`` (setVisitingLed then driveMotors,
every 5th cycle three datagrams, every 9th the LED after the motors), ``tworeads`` (reads
twice before its first action), ``readonly`` (reads without acting for a few cycles now and
then), ``pause`` (a 200 ms planning pause now and then) and ``mixed`` (all of them).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make ``clients`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ciberrato_gym.physics import Simulator
from ciberrato_gym import protocol as P
from clients.croblink_like import CMeasures, CRobLinkAngs, parse_measures

PATTERNS = ("one", "led", "tworeads", "readonly", "pause", "mixed")
IR_ANGLES = [0.0, 60.0, -60.0, 180.0]  # pClient mainRob's
PAUSE_S = 0.2
Pose = tuple[tuple[float, float, float, int], ...]  # per robot (by Id): x, y, theta, collisions


def drive(left: float, right: float) -> str:
    """pClient's ``driveMotors`` datagram."""
    return f'<Actions LeftMotor="{left}" RightMotor="{right}"/>'


def led(name: str, on: bool) -> str:
    """pClient's ``setVisitingLed`` / ``setReturningLed``: the LED, and the motors zeroed."""
    return f'<Actions LeftMotor="0.0" RightMotor="0.0" {name}="{"On" if on else "Off"}"/>'


def wander(m: CMeasures) -> tuple[float, float]:
    """A reactive wanderer: every decision depends on the noisy IR, so any lag changes the run."""
    front, left, right = m.irSensor[0], m.irSensor[1], m.irSensor[2]
    if front > 2.2:
        return -0.1, 0.1
    if left > 2.4:
        return 0.13, 0.04
    if right > 2.4:
        return 0.04, 0.13
    wobble = round(0.02 * math.sin(m.time / 5.0), 4)
    return 0.14 + wobble, 0.14 - wobble


@dataclass
class PatternAgent:
    """One pattern's policy: ``answer(m)`` gives the datagrams, ``pauses(m)`` the planning pause."""

    pattern: str
    running: int = 0  # Measures read since Start
    log: list[int] = field(default_factory=list)

    def _has(self, name: str) -> bool:
        return self.pattern in (name, "mixed")

    def pauses(self, m: CMeasures) -> bool:
        return self._has("pause") and m.start and m.time % 40 == 17

    def answer(self, m: CMeasures) -> list[str]:
        if not m.start:
            return []  # pClient agents wait for the Start button
        self.running += 1
        if self._has("tworeads") and self.running == 1:
            return []  # read once, then read again before the first action
        if self._has("readonly") and m.time % 30 in (11, 12, 13):
            return []  # read without acting
        left, right = wander(m)
        if not self._has("led"):
            return [drive(left, right)]
        visiting = m.time % 6 < 3
        if m.time % 9 == 0:  # the LED after the motors: it zeroes them for this move
            return [drive(left, right), led("VisitingLed", visiting)]
        if m.time % 5 == 0:
            return [led("ReturningLed", m.time % 10 == 0), led("VisitingLed", visiting), drive(left, right)]
        return [led("VisitingLed", visiting), drive(left, right)]


def pose(sim: Simulator) -> Pose:
    """Every robot's exact pose and collision count, by Id."""
    return tuple((r.x, r.y, r.theta, r.collisions) for _, r in sorted(sim.robots.items()))


def sleeper_thread(stop: threading.Event, period: float = 0.003) -> threading.Thread:
    """A thread that sleeps in short naps until ``stop`` (as SDL's audio thread or a progress-bar
    timer does): it runs now and then, but it is not the agent thinking."""

    def loop() -> None:
        while not stop.is_set():
            time.sleep(period)

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    return thread


def _helper_threads() -> None:
    """A thread that wakes every 5 ms and parks on a lock again (as a JVM's periodic task does),
    one that naps in ``time.sleep`` (an audio thread), and one blocked for ever reading a pipe
    (as a thread reading the keyboard)."""
    tick = threading.Event()
    never, _ = os.pipe()

    def loop() -> None:
        while True:
            tick.wait(0.005)

    threading.Thread(target=loop, daemon=True).start()
    sleeper_thread(threading.Event())
    threading.Thread(target=os.read, args=(never, 1), daemon=True).start()


def run_udp(port: int, pattern: str, timeout: float = 5.0, helper: bool = False, robot_id: int = 0) -> int:
    """Drive a server on ``port`` until SimTime as a pClient agent would; returns the last Time."""
    if helper:
        _helper_threads()
    agent = PatternAgent(pattern)
    link = CRobLinkAngs(pattern, robot_id, IR_ANGLES, port=port, timeout=timeout)
    try:
        while (m := link.readSensors()).time < link.simTime:
            if agent.pauses(m):
                time.sleep(PAUSE_S)
            for text in agent.answer(m):
                link.send(text)
        return m.time
    finally:
        link.close()


def run_in_process(sim: Simulator, *patterns: str) -> dict[int, Pose]:
    """The same agents (robot Ids 1, 2, … in order) on the in-process core: every answer
    merged before the next step (§2.2).

    The set-up is the server's with ``--autostart``: registration, one STOPPED step, Start."""
    agents = {k: PatternAgent(p) for k, p in enumerate(patterns, start=1)}
    for k, agent in agents.items():
        sim.add_robot(agent.pattern, k, IR_ANGLES)
    sim.step()
    sim.start()
    trace = {0: pose(sim)}
    while not sim.finished:
        for k, agent in agents.items():
            m = parse_measures(P.encode(P.format_measures(sim.measures(k))))
            for text in agent.answer(m):
                sim.queue_action(k, P.parse_actions(text.encode()))
        sim.step()
        trace[sim.time] = pose(sim)
    return trace


def main() -> int:
    ap = argparse.ArgumentParser(description="a pattern test agent (pClient-style, over UDP)")
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--pattern", choices=PATTERNS, required=True)
    ap.add_argument("--helper", action="store_true", help="with helper threads (a 5 ms timer, a blocked reader)")
    args = ap.parse_args()
    print(run_udp(args.port, args.pattern, helper=args.helper), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
