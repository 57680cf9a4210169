"""Motors, pose update, collisions and the cycle (spec §2–§4), and the §14 golden vectors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import LABS_DIR, drive, make_lab, make_sim, pose, quiet, rect, wall_xml

from ciberrato_gym.formats import parse_grid, parse_lab
from ciberrato_gym.physics import Action, RegistrationError, Simulator
from ciberrato_gym.physics.motor import Motor

# A 20 x 10 arena with one wall whose left face is the line x = 6 (spanning the arena's height).
WALL_AT_6 = make_lab(wall_xml(rect(6, 0, 6.2, 10)))
OPEN = make_lab(width=100, height=100)


# --- §3.2 motor -----------------------------------------------------------------------------------


def test_motor_filter_from_rest_at_full_power_is_0_075_0_1125_0_13125():
    motor = Motor(motors_noise=0.0)
    motor.set_input(0.15)
    assert [motor.update(0.0) for _ in range(3)] == pytest.approx([0.075, 0.1125, 0.13125], abs=1e-15)


def test_straight_drive_from_rest_advances_by_the_filtered_outputs():
    sim = make_sim(OPEN, [(50, 50, 0)])
    xs = []
    for _ in range(3):
        drive(sim, 0.15, 0.15)
        xs.append(pose(sim)[0])
    assert xs == pytest.approx([50.075, 50.1875, 50.31875], abs=1e-12)


@pytest.mark.parametrize(("command", "clipped"), [(0.3, 0.15), (5.0, 0.15), (-1.0, -0.15), (0.1, 0.1)])
def test_motor_inputs_are_clipped_to_0_15(command, clipped):
    motor = Motor(motors_noise=0.0)
    motor.set_input(command)
    assert motor.update(0.0) == pytest.approx(clipped / 2, abs=1e-15)


def test_motor_inputs_persist_until_changed():
    sim = make_sim(OPEN, [(50, 50, 0)])
    drive(sim, 0.15, 0.15, cycles=20)  # one command, twenty cycles
    # x gain = sum_k 0.15 (1 - 0.5^k), k = 1..20
    assert pose(sim)[0] - 50 == pytest.approx(sum(0.15 * (1 - 0.5**k) for k in range(1, 21)), abs=1e-12)


def test_a_later_datagram_overrides_an_earlier_one_field_by_field():
    sim = make_sim(OPEN, [(50, 50, 0)])
    sim.queue_action(1, Action(left=0.1, right=0.1))
    sim.queue_action(1, Action(right=0.05))  # left stays 0.1
    sim.step()
    x, y, d = pose(sim)
    # outL = 0.05, outR = 0.025: lin = 0.0375 along the old heading 0, rot = -0.025 rad
    assert (x, y) == pytest.approx((50.0375, 50.0), abs=1e-12)
    assert math.radians(d) == pytest.approx(-0.025, abs=1e-12)


def test_motor_noise_is_multiplicative_gaussian_with_sigma_motors_noise_percent():
    """ν = out_t / (0.5·in + 0.5·out_{t-1}) recovered from poses, per wheel, has mean 1 and σ 0.015
    for both a slow and a fast wheel (an additive noise would give them different ratio spreads)."""
    sim = make_sim(OPEN, [(50, 50, 0)], quiet(motors_noise=1.5), seed=7)
    inputs = (-0.05, 0.15)
    sim.queue_action(1, Action(left=inputs[0], right=inputs[1]))
    prev_out = (0.0, 0.0)
    ratios: list[list[float]] = [[], []]
    for t in range(1500):
        x, y, d = pose(sim)
        sim.step()
        nx, ny, nd = pose(sim)
        theta = math.radians(d)
        lin = (nx - x) * math.cos(theta) + (ny - y) * math.sin(theta)
        rot = math.remainder(math.radians(nd - d), 2 * math.pi)
        out = (lin - rot / 2, lin + rot / 2)
        if t >= 10:  # past the start-up transient, where predictions are small
            for k in range(2):
                ratios[k].append(out[k] / (0.5 * inputs[k] + 0.5 * prev_out[k]))
        prev_out = out
    for wheel in ratios:
        arr = np.array(wheel)
        assert abs(arr.mean() - 1.0) < 0.002
        assert arr.std() == pytest.approx(0.015, rel=0.1)


# --- §3.3 pose update --------------------------------------------------------------------------------


def test_pose_update_translates_with_the_old_heading_then_rotates():
    sim = make_sim(OPEN, [(50, 50, 0)])
    drive(sim, 0.05, 0.15)
    x, y, d = pose(sim)
    # outL 0.025, outR 0.075: lin 0.05 along heading 0 (y unchanged), rot 0.05 rad
    assert (x, y) == (pytest.approx(50.05, abs=1e-12), 50.0)
    assert math.radians(d) == pytest.approx(0.05, abs=1e-12)
    sim.step()
    x2, y2, d2 = pose(sim)
    # outL 0.0375, outR 0.1125: lin 0.075 along the heading 0.05 of the previous cycle, rot 0.075
    assert x2 == pytest.approx(50.05 + 0.075 * math.cos(0.05), abs=1e-12)
    assert y2 == pytest.approx(50.0 + 0.075 * math.sin(0.05), abs=1e-12)
    assert math.radians(d2) == pytest.approx(0.125, abs=1e-12)


def test_right_wheel_faster_turns_counter_clockwise_and_the_compass_increases():
    sim = make_sim(OPEN, [(50, 50, 0)])
    drive(sim, -0.15, 0.15, cycles=3)
    x, y, d = pose(sim)
    assert (x, y) == (50.0, 50.0)  # lin = 0 when turning in place
    assert math.radians(d) == pytest.approx(0.15 + 0.225 + 0.2625, abs=1e-12)  # rot = outR - outL
    assert sim.measures(1).compass == round(math.degrees(0.6375))


def test_heading_wraps_once_past_180_degrees():
    sim = make_sim(OPEN, [(50, 50, 179)])
    drive(sim, -0.15, 0.15)  # rot = 0.15 rad: 179° + 8.594° exceeds 180°
    expected = 179 + math.degrees(0.15) - 360
    assert pose(sim)[2] == pytest.approx(expected, abs=1e-9)
    drive(sim, 0.15, -0.15, cycles=2)  # turn back past 180° the other way
    assert -180 < pose(sim)[2] <= 180


# --- §4 collisions ------------------------------------------------------------------------------------


def test_collision_keeps_x_y_applies_the_rotation_and_keeps_the_motor_state():
    sim = make_sim(WALL_AT_6, [(5.48, 5, 0)])
    drive(sim, 0.05, 0.15)  # lin 0.05: candidate x 5.53 is 0.47 from the wall face
    x, y, d = pose(sim)
    assert (x, y) == (5.48, 5.0)
    assert math.radians(d) == pytest.approx(0.05, abs=1e-12)
    assert sim.measures(1).collision is True
    sim.step()  # the filter was not reset: outL 0.0375, outR 0.1125, rot 0.075
    x, y, d = pose(sim)
    assert (x, y) == (5.48, 5.0)
    assert math.radians(d) == pytest.approx(0.125, abs=1e-12)


@pytest.mark.parametrize(("gap", "collides"), [(0.5 + 1e-9, False), (0.5 - 1e-9, True)])
def test_collision_means_candidate_centre_strictly_closer_than_0_5_to_an_edge(gap, collides):
    sim = make_sim(WALL_AT_6, [(6 - gap, 5, 0)])
    sim.step()  # motors at rest: the candidate is the current centre, and it is still tested
    assert sim.measures(1).collision is collides


def test_the_border_is_a_wall():
    sim = make_sim(WALL_AT_6, [(0.6, 5, 180)])
    drive(sim, 0.15, 0.15)  # candidate x 0.525: free
    assert sim.measures(1).collision is False
    sim.step()  # candidate x 0.4125: 0.4125 from the border edge x = 0
    assert sim.measures(1).collision is True
    assert pose(sim)[0] == pytest.approx(0.525, abs=1e-12)


def test_only_edges_count_a_robot_inside_a_wall_polygon_moves_freely():
    lab = make_lab(wall_xml(rect(2, 2, 8, 8)))
    sim = make_sim(lab, [(4, 5, 0)])
    drive(sim, 0.15, 0.15, cycles=8)  # from x 4 to about 5.05, always >= 0.5 from the edges
    assert sim.robots[1].collisions == 0
    assert pose(sim)[0] == pytest.approx(4 + sum(0.15 * (1 - 0.5**k) for k in range(1, 9)), abs=1e-12)


def test_painted_lines_do_not_collide():
    lab = make_lab(wall_xml(rect(6, 0, 6.2, 10), height=0))
    sim = make_sim(lab, [(5.3, 5, 0)])
    drive(sim, 0.15, 0.15, cycles=10)
    assert sim.robots[1].collisions == 0 and pose(sim)[0] > 6.2


def test_collisions_are_counted_once_per_episode_on_the_rising_edge():
    sim = make_sim(WALL_AT_6, [(5.3, 5, 0)])
    flags = []

    def run(left, right, cycles):
        sim.queue_action(1, Action(left=left, right=right))
        for _ in range(cycles):
            sim.step()
            flags.append(sim.measures(1).collision)

    run(0.15, 0.15, 8)  # x 5.375, 5.4875, then the candidate 5.61875 is 0.38 from x = 6
    assert flags == [False, False] + [True] * 6
    assert sim.robots[1].collisions == 1  # six colliding cycles, one episode
    run(-0.15, -0.15, 6)  # back off
    assert not any(flags[-4:])
    run(0.15, 0.15, 12)  # and push again
    assert sim.robots[1].collisions == 2
    edges = sum(1 for before, now in zip([False, *flags], flags) if now and not before)
    assert edges == 2


# --- robot-robot (§4) ----------------------------------------------------------------------------------


def two_robots(a, b, **kwargs):
    return make_sim(make_lab(width=20, height=10), [a, b], **kwargs)


def collided(sim):
    return sim.measures(1).collision, sim.measures(2).collision


def test_robot_driving_into_a_standing_robot_is_at_fault_the_other_is_not():
    sim = two_robots((5, 5, 0), (6.05, 5, 0))
    drive(sim, 0.15, 0.15)  # candidate 5.075 is 0.975 from robot 2
    assert collided(sim) == (True, False)
    assert pose(sim, 1)[:2] == (5.0, 5.0)


def test_robot_reversing_into_another_is_at_fault():
    sim = two_robots((5, 5, 180), (6.05, 5, 0))
    drive(sim, -0.15, -0.15)  # lin < 0, heading 180° away from the bearing 0°: moving towards it
    assert collided(sim) == (True, False)


def test_robot_approaching_from_behind_is_at_fault_not_the_one_ahead():
    sim = two_robots((5, 5, 0), (6.05, 5, 180))
    drive(sim, 0.15, 0.15, robot_id=2)
    assert collided(sim) == (False, True)


def test_robots_driving_head_on_are_both_at_fault():
    sim = two_robots((5, 5, 0), (6.1, 5, 180))
    drive(sim, 0.15, 0.15, robot_id=1)
    drive(sim, 0.15, 0.15, robot_id=2)
    assert collided(sim) == (True, True)


def test_robots_are_compared_at_their_candidate_centres():
    sim = two_robots((5, 5, 0), (6.05, 5, 0))
    drive(sim, 0.15, 0.15, robot_id=2)  # the one ahead leaves first ...
    drive(sim, 0.15, 0.15, robot_id=1)  # ... so their candidates 5.0 vs 6.125, then 5.075 vs 6.2375
    assert collided(sim) == (False, False)
    sim.step()
    assert collided(sim) == (False, False)


def test_standing_robots_closer_than_a_diameter_never_collide():
    sim = two_robots((5, 5, 0), (5.9, 5, 180))
    sim.step()
    assert collided(sim) == (False, False)


def test_robot_collisions_can_be_switched_off():
    sim = two_robots((5, 5, 0), (6.05, 5, 0), robot_collisions=False)
    drive(sim, 0.15, 0.15)
    assert collided(sim) == (False, False)
    assert pose(sim, 1)[0] == pytest.approx(5.075)


# --- the cycle, §2 ---------------------------------------------------------------------------------------


def test_exactly_sim_time_moves_happen_then_the_run_is_finished():
    sim = make_sim(OPEN, [(50, 50, 0)], quiet(sim_time=5))
    drive(sim, 0.15, 0.15, cycles=9)
    assert sim.time == 5 and sim.finished
    assert pose(sim)[0] == pytest.approx(50 + sum(0.15 * (1 - 0.5**k) for k in range(1, 6)), abs=1e-12)
    m = sim.measures(1)
    assert m.time == 5 and not m.start and not m.stop  # both buttons Off after FINISHED


def test_end_led_finishes_the_robot_which_then_never_moves():
    sim = make_sim(OPEN, [(50, 50, 0)])
    drive(sim, 0.15, 0.15, cycles=3)
    sim.queue_action(1, Action(left=0.0, right=0.0, end_led=True))  # pClient's finish()
    sim.step()  # this move still happens: the filter decays 0.13125 -> 0.065625
    x_finish = pose(sim)[0]
    assert x_finish == pytest.approx(50.31875 + 0.065625, abs=1e-12)
    assert sim.measures(1).end_led
    drive(sim, 0.15, 0.15, cycles=5)
    assert pose(sim)[0] == x_finish


def test_a_stopped_simulation_neither_moves_nor_advances_the_clock():
    sim = make_sim(OPEN, [(50, 50, 0)], start=False)
    drive(sim, 0.15, 0.15, cycles=4)
    assert sim.time == 0 and pose(sim) == (50, 50, 0)
    assert sim.measures(1).stop and not sim.measures(1).start
    sim.start()
    sim.step()  # the persisted input drives the first move
    assert sim.time == 1 and pose(sim)[0] == pytest.approx(50.075, abs=1e-12)


# --- §14 golden vectors of the real simulator -----------------------------------------------------------

# t: x, y, dir°, IR0..IR3, compass, beacon0, ground, collision — verbatim from the spec's table.
GOLDEN_14 = {
    0: (3, 11, 0, (0.4, 2.1, 2.1, 0.6), 0, -90, 0, False),
    1: (3.075, 11, 0, (0.4, 2.1, 2.1, 0.6), 0, 180, 0, False),
    2: (3.1875, 11, 0, (0.4, 2.1, 2.1, 0.6), 0, 180, 0, False),
    5: (3.60469, 11, 0, (0.5, 2.1, 2.1, 0.6), 0, 180, -1, False),
    10: (4.35015, 11, 0, (0.6, 0.4, 0.4, 0.6), 0, 180, -1, False),
    12: (4.46235, 11.0037, 14.3239, (0.8, 0.4, 0.4, 0.9), 14, 166, -1, False),
    15: (4.49286, 11.0149, 46.1947, (0.8, 1.9, 0.2, 1.7), 46, 134, -1, False),
    20: (4.67659, 11.3729, 80.0462, (0.5, 2.8, 1.1, 1.0), 80, 112, -1, False),
    30: (4.80601, 12.8136, 85.9379, (1.5, 1.0, 0.9, 0.4), 86, 139, -1, False),
    34: (4.84848, 13.412, 85.9433, (11.2, 2.9, 2.2, 0.3), 86, 147, -1, False),
    35: (4.84848, 13.412, 85.9435, (11.2, 2.9, 2.2, 0.3), 86, 147, -1, True),
}
# Sent after Measures t = 0, 1, ...: the command sent after Measures t drives move t + 1 (§2.2).
COMMANDS_14 = [(0.15, 0.15)] * 10 + [(-0.1, 0.1)] * 5 + [(0.05, 0.15)] * 5 + [(0.15, 0.15)] * 15


@pytest.fixture(scope="module")
def golden_run(shared_dir):
    lab = parse_lab(LABS_DIR / "rmi-2425/C2-lab.xml")
    grid = parse_grid(LABS_DIR / "rmi-2425/C2-grid.xml")
    sim = Simulator(lab, grid, quiet(), seed=0, gps_offset=(840.188, 394.383))
    sim.add_robot("golden", 1)
    sim.start()
    rows = {0: (pose(sim), sim.measures(1))}
    for left, right in COMMANDS_14:
        drive(sim, left, right)
        rows[sim.time] = (pose(sim), sim.measures(1))
    return rows


@pytest.mark.parametrize("t", sorted(GOLDEN_14))
def test_golden_vectors_of_14(golden_run, t):
    x, y, d, ir, compass, beacon, ground, collision = GOLDEN_14[t]
    (ox, oy, od), m = golden_run[t]
    assert m.time == t
    assert (ox, oy) == pytest.approx((x, y), abs=1e-4)  # the table has 6 significant digits
    assert od == pytest.approx(d, abs=1e-3)
    assert m.ir == pytest.approx(ir, abs=1e-9)
    assert (m.compass, m.beacons[0], m.ground, m.collision) == (compass, beacon, ground, collision)


def test_golden_gps_at_t0_includes_the_offset(golden_run):
    assert golden_run[0][1].gps == pytest.approx((843.2, 405.4), abs=1e-9)


def test_golden_run_counts_the_top_border_collision_once(golden_run):
    assert [t for t, (_, m) in golden_run.items() if m.collision] == [35]


def test_sim_time_0_never_finishes():
    sim = make_sim(OPEN, [(50, 50, 0)], quiet(sim_time=0))
    drive(sim, 0.1, 0.1, cycles=30)
    assert sim.time == 30 and not sim.finished


# --- registration (§9.2) and Say messages (§5.8) ------------------------------------------------------


def test_registration_takes_grid_slots_and_refuses_taken_out_of_range_or_locked():
    sim = make_sim(OPEN, [(10, 10, 0), (20, 10, 0), (30, 10, 0)], start=False)
    assert sorted(sim.robots) == [1, 2, 3]
    fresh = Simulator(OPEN, sim.grid, quiet(), seed=0)
    fresh.add_robot("a", 2)
    assert fresh.add_robot("b", 0).id == 1  # Id 0: the first free slot
    assert (fresh.robots[2].x, fresh.robots[2].y) == (20, 10)  # slot k is grid position k
    for bad in (2, 4, -1):
        with pytest.raises(RegistrationError):
            fresh.add_robot("c", bad)
    fresh.start()
    with pytest.raises(RegistrationError):
        fresh.add_robot("late", 3)


def test_say_reaches_every_robot_within_8_units_including_the_sender():
    sim = make_sim(OPEN, [(10, 10, 0), (17.9, 10, 0), (18.1, 10, 0)])
    sim.queue_action(1, Action(say="hello"))
    sim.step()
    assert [sim.measures(k).messages for k in (1, 2, 3)] == [((1, "hello"),), ((1, "hello"),), ()]
    sim.step()  # Say lasts one cycle
    assert sim.measures(2).messages == ()
    sim.queue_action(2, Action(say="x" * 101))  # over 100 characters: ignored
    sim.step()
    assert sim.measures(2).messages == ()
