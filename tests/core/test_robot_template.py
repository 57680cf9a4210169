"""A registered robot is the robot ``Robot(...)`` builds, at every reset: add_robot copies a
per-slot template (never run), so each run's robot starts as built and shares no state a run
changes with another run's."""

from __future__ import annotations

import math

from ciberrato_gym.envs.ciberrato_env import load_grid, load_lab, load_params
from ciberrato_gym.formats.grid import Grid, Position
from ciberrato_gym.physics.motor import Motor
from ciberrato_gym.physics.robot import Action, Robot, ScoreInfo
from ciberrato_gym.physics.simulator import Simulator, _radians

MUTABLE = ("left", "right", "score", "requests", "ir", "ir_distance", "beacons")


def _state(robot: Robot) -> dict[str, object]:
    """Every attribute, motors and score by value."""
    out = dict(vars(robot))
    for name in ("left", "right"):
        motor = out[name]
        assert isinstance(motor, Motor)
        out[name] = (motor.input, motor.output, motor.sigma)
    score = out["score"]
    assert isinstance(score, ScoreInfo)
    out["score"] = vars(score).copy()
    return out


def _built(sim: Simulator, slot: int, name: str, angles_deg: tuple[float, ...]) -> Robot:
    pos = sim.grid.positions[slot - 1]
    angles = _radians(angles_deg)
    return Robot(slot, name, sim.world, sim.params, pos.x, pos.y, math.radians(pos.dir_deg), angles)


def test_each_reset_registers_the_robot_robot_builds() -> None:
    lab, grid, params = load_lab(None), load_grid(None), load_params(None)
    p0 = grid.positions[0]
    grid = Grid((p0, Position(p0.x + 2.0, p0.y, 90.0)))
    sim = Simulator(lab, grid, params, seed=3)
    seen: list[Robot] = []
    for name, slot, angles in [("a", 1, (0.0, 60.0)), ("a", 1, (0.0, 60.0)), ("b", 1, (0.0, 60.0)),
                               ("b", 1, (0.0, 90.0, -90.0)), ("c", 2, (0.0, 60.0)), ("c", 2, (0.0, 60.0))]:  # fmt: skip
        sim.reset(7)
        robot = sim.add_robot(name, slot, angles, observed=False)
        assert _state(robot) == _state(_built(sim, slot, name, angles))
        for earlier in seen:  # nothing a run changes is shared with an earlier run's robot
            for attr in MUTABLE:
                assert getattr(robot, attr) is not getattr(earlier, attr), attr
        seen.append(robot)
        # Run it: the motors, score, requests and readings change; the next reset's robot must not.
        sim.queue_action(slot, Action(0.1, 0.05, requests=("Compass",)))
        sim.start()
        for _ in range(3):
            sim.step()
        robot.score.score = 5
    assert seen[0].left.output != 0.0
