"""Replaying an official log (the simulator's ``--log`` file, spec §10) through the core.

:func:`replay_log` feeds the logged Actions back and returns, per logged entry, each robot's
fields as the log prints them; :func:`compare_log` counts the entries where they differ from
the log, field by field (:data:`LOG_FIELDS`).
"""

from __future__ import annotations

import math
from typing import Any

from ..formats import Grid, Lab, SimParams
from ..formats.xmlio import fmt_g
from ..logread import SimLog
from ..physics import Simulator
from ..physics.robot import Robot, RobotState
from ..trace import Comparison

LOG_FIELDS = ("pos", "state", "score", "arrival_time", "returning_time", "collisions", "collision", "visited_mask")


def _log_record(robot: Robot, state: RobotState) -> dict[str, Any]:
    """One robot as the log prints it: %g pose (Dir = rad·180/π), unsigned score (§10)."""
    s = robot.score
    return {
        "pos": (fmt_g(robot.x), fmt_g(robot.y), fmt_g(robot.theta * 180 / math.pi)),
        "state": state.value,
        "score": s.unsigned,
        "arrival_time": s.arrival_time,
        "returning_time": s.returning_time,
        "collisions": s.collisions,
        "collision": s.collision,
        "visited_mask": s.visited_mask,
        "line": robot.line,
    }


def replay_log(
    log: SimLog, lab: Lab, grid: Grid, params: SimParams, scoring: int, order: str | None = None
) -> list[dict[int, dict[str, Any]]]:
    """Feed a log's Actions back through the core; per entry, each robot's fields as logged.

    ``order``: the mode-1 turn order (§8.1) the run used; ``None``: the mode's default.
    The entry at Time t shows the robot after step t; its Action holds the inputs read at the
    start of step t+1 (every datagram of that cycle merged, §2.2, §10), so it is queued for the
    next step. The entry at SimTime is written before the robots' final state change, so its
    state is the one the robot had during that step.
    """
    from ..scoring.live import make_scorer

    sim = Simulator(lab, grid, params, seed=0, scorer=make_scorer(scoring, lab, params, grid=grid, order=order))
    for robot in log.entries[0][1] if log.entries else []:
        sim.add_robot(robot.name, robot.id)
    sim.start()
    out: list[dict[int, dict[str, Any]]] = []
    before: dict[int, RobotState] = {}
    for t, robots in log.entries:
        while sim.time < t and not sim.finished:
            before = {r.id: r.state for r in sim.robots.values()}
            sim.step()
        final = sim.finished and t == sim.time
        out.append({r.id: _log_record(r, before.get(r.id, r.state) if final else r.state) for r in sim.robots.values()})
        for logged in robots:
            if logged.action is not None:
                sim.queue_action(logged.id, logged.action)
    return out


def compare_log(log: SimLog, ours: list[dict[int, dict[str, Any]]], fields: tuple[str, ...] = LOG_FIELDS) -> Comparison:
    """Count, per field, the entries where the replay differs from the log."""
    cmp = Comparison()
    for (t, robots), mine in zip(log.entries, ours):
        cmp.compared += 1
        for logged in robots:
            rec = mine.get(logged.id, {})
            for name in fields:
                value = getattr(logged, name)
                ours_value = rec.get(name)
                cmp.add(name, ours_value == value, f"t={t} robot {logged.id}: log {value!r}, replay {ours_value!r}")
    return cmp
