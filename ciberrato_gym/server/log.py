"""The ``--log`` file of spec §10: header, one ``<LogInfo>`` per running cycle, ``</Log>``.

An entry is built in two halves because of the original's order of a cycle: the pose, scores
and last Measures are those before the move, the ``<Action>`` holds the inputs read at the
start of the cycle, which the core applies inside ``step()``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TextIO

from ..formats.xmlio import xml_attr
from ..physics.robot import Action, Measures, Robot, RobotState
from ..protocol import LED_FIELDS, format_action_record, format_measures, pose_attrs, robot_head, score_attrs


def record_head(robot: Robot, state: RobotState | None = None) -> str:
    """``<Robot>``, ``<Pos>`` and ``<Scores>`` lines of one robot's record."""
    scores = score_attrs(robot.score, unsigned=True)
    return f"\t{robot_head(robot, state)}\n\t\t<Pos {pose_attrs(robot)}/>\n\t\t<Scores {scores}/>\n"


def record_body(measures: Measures | None, compass: int, robot: Robot) -> str:
    """The logged Measures block (Compass first, no Score) and the record's end.

    The block is the last one sent, except that the LEDs are the robot's current ones: the
    original writes the entry after reading the cycle's actions, so a Finish shows at once.
    """
    if measures is None:
        return "\t</Robot>\n"
    leds = {field: getattr(robot, field) for field, _ in LED_FIELDS}
    return format_measures(dataclasses.replace(measures, **leds), log_compass=compass) + "\t</Robot>\n"


def action_line(robot: Robot, leds: Iterable[str]) -> str:
    """``<Action>`` with the motor inputs and the LEDs that this cycle's datagrams set."""
    set_leds = {f: getattr(robot, f) for f, a in LED_FIELDS if a in leds}
    return "\t\t" + format_action_record(Action(robot.left.input, robot.right.input, **set_leds)) + "\n"


class LogWriter:
    """An open log file; ``close`` ends it with ``</Log>``."""

    def __init__(self, path: str | Path, header: str) -> None:
        self._file: TextIO | None = open(path, "w", encoding="utf-8")  # noqa: SIM115 (closed in close())
        self._file.write(f'<Log Date="{xml_attr(time.ctime())}" >\n{header}')
        self._file.flush()

    def entry(self, cycle: int, records: Iterable[str]) -> None:
        """One ``<LogInfo Time>`` with each robot's record text, flushed at once: a killed server
        (kill -9) loses no cycle it has run (issue 24)."""
        if self._file is None:
            return
        self._file.write(f'<LogInfo Time="{cycle}">\n{"".join(records)}</LogInfo>\n')
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.write("</Log>\n")
            self._file.close()
            self._file = None
