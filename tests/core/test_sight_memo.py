"""The per-world and per-robot memos of the sensors answer as the plain geometry does (spec §5.5).

A robot keeps its beacons' line of sight for the point it last computed it at, and the world
keeps the sight and inside-state of the start points robots are built on: a robot moved by hand,
a robot that stands still and one built fresh must all see what ``World.segment_blocked`` says.
"""

from __future__ import annotations

import math

from conftest import make_lab, quiet, rect, wall_xml

from ciberrato_gym.physics.robot import Robot
from ciberrato_gym.physics.world import World

# Beacon 0 (height 2) sits behind a wall 4 high for a robot at x < 7; beacon 1 (height 5)
# is taller than every wall, so nothing can hide it.
LAB = make_lab(
    '<Beacon X="10" Y="5" Height="2"/><Beacon X="10" Y="8" Height="5"/>'
    + wall_xml(rect(6.9, 2, 7.1, 6.5), height=4)
    + wall_xml(rect(2, 8.5, 3, 9.5))
)
HIDDEN_AT, SEEN_AT = (4.0, 5.0), (8.5, 5.0)
ZEROS = [0.0] * 20


def _sense(robot: Robot) -> list[int | None]:
    robot.update_sensors(ZEROS, ZEROS, (0.0, 0.0), (), False)
    return list(robot.beacons)


def _robot(world: World, x: float, y: float) -> Robot:
    return Robot(1, "r", world, quiet(), x, y, 0.0)


def test_beacons_hidden_is_segment_blocked_with_each_beacons_height_filter() -> None:
    world = World(LAB)
    for point in (HIDDEN_AT, SEEN_AT, (2.5, 9.0), (1.0, 1.0)):
        expected = []
        for beacon in LAB.beacons:
            flt = world.blocking_filter(beacon.height)
            expected.append(flt is not None and world.segment_blocked(point, (beacon.x, beacon.y), flt))
        assert world.beacons_hidden(*point) == tuple(expected), point
    assert world.beacons_hidden(*HIDDEN_AT) == (True, False)  # the tall beacon is never hidden


def test_a_robot_moved_by_hand_sees_its_new_position() -> None:
    world = World(LAB)
    robot = _robot(world, *HIDDEN_AT)
    assert _sense(robot)[0] is None and _sense(robot)[0] is None  # standing still: still hidden
    robot.x, robot.y = SEEN_AT
    seen = _sense(robot)
    assert seen == _sense(_robot(world, *SEEN_AT)) and seen[0] is not None
    robot.x, robot.y = HIDDEN_AT
    assert _sense(robot)[0] is None


def test_robots_built_on_the_same_start_point_sense_alike_in_any_order() -> None:
    world = World(LAB)
    first = [_sense(_robot(world, *p)) for p in (HIDDEN_AT, SEEN_AT, HIDDEN_AT)]
    fresh = [_sense(_robot(World(LAB), *p)) for p in (HIDDEN_AT, SEEN_AT, HIDDEN_AT)]
    assert first == fresh and first[0] == first[2]
    assert first[0][1] == round(math.degrees(math.atan2(3.0, 6.0)))  # the tall beacon, unhidden


def test_the_start_inside_state_is_the_polygon_test_of_the_point() -> None:
    world = World(LAB)
    for point in ((2.5, 9.0), (7.0, 4.0), HIDDEN_AT):
        assert world.start_facts(*point)[0] == world.inside_any_polygon(*point), point
        assert world.start_facts(*point)[1] == world.beacons_hidden(*point), point


def test_blocking_filters_are_shared_and_select_the_same_walls() -> None:
    world = World(LAB)
    assert world.blocking_filter(2.0) is world.blocking_filter(2.0)
    assert world.blocking_filter(5.0) is None  # no wall is 5 high
    assert world.blocking_filter(2.0) == World(LAB).blocking_filter(2.0)
