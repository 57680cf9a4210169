"""Sensors by hand-worked geometry (spec §5): IR cone, compass, beacons, ground, GPS, line,
latency and requests. Arenas are 20 x 10 with the robot's IR0 sensor at (x + 0.5, y) when the
robot faces +x; distances below are measured from that sensor point."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import (
    GLIBC_GPS_OFFSET,
    LABS_DIR,
    drive,
    ir_expected,
    lab_xml,
    make_lab,
    make_sim,
    quiet,
    rect,
    round_tenth,
    wall_xml,
)

from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.physics import Action, Simulator

EMPTY = make_lab()
FRONT_WALL = make_lab(wall_xml(rect(6.1, 1, 6.3, 9)))  # a wall whose face x = 6.1 is across the sensor's view


def reading(lab, x, y, d, params=None, **kwargs):
    """The Measures of a robot placed at (x, y, d°) (the noise-free registration reading)."""
    return make_sim(lab, [(x, y, d)], params, **kwargs).measures(1)


def at_rest(sim, cycles, value):
    """``value(measures)`` over ``cycles`` cycles of a robot that does not move."""
    out = []
    for _ in range(cycles):
        sim.step()
        out.append(value(sim.measures(1)))
    return np.array(out, dtype=float)


# --- IR, §5.2 ------------------------------------------------------------------------------------


@pytest.mark.parametrize("distance", [0.25, 0.4, 0.9, 1.6, 3.0])
def test_ir_facing_a_single_wall_reads_rounded_inverse_distance(distance):
    m = reading(FRONT_WALL, 6.1 - 0.5 - distance, 5, 0)
    assert m.ir[0] == ir_expected(distance)


def test_ir_back_sensor_sees_the_border_behind():
    m = reading(FRONT_WALL, 4, 5, 0)  # back sensor at (3.5, 5), the border x = 0 is 3.5 behind
    assert m.ir[3] == ir_expected(3.5)


def test_ir_angles_registered_by_the_agent_replace_0_60_minus_60_180():
    lab = make_lab(wall_xml(rect(12.5, 0, 12.7, 10)))
    # default left sensor at 60°: sensor (10.25, 5 + sin 60° / 2); its -30° ray (at 30°) meets x = 12.5
    default = reading(lab, 10, 5, 0).ir[1]
    assert default == ir_expected(2.25 / math.cos(math.radians(30)))
    # at 90°: sensor (10, 5.5), the 90° ray meets the border y = 10 after 4.5 (the 60° ray needs 5)
    turned = make_sim(lab, [(10, 5, 0)], ir_angles=(0, 90, -90, 180)).measures(1).ir[1]
    assert turned == ir_expected(4.5)
    assert default != turned


@pytest.mark.parametrize("wall", [rect(6, 6, 8, 9), rect(6, 1, 8, 4)], ids=["left-ray", "right-ray"])
def test_ir_cone_side_rays_at_plus_minus_30_degrees_see_an_off_axis_wall(wall):
    # The centre ray y = 5 passes the wall (15.5 to the border); the ±30° ray from (4.5, 5)
    # meets the wall's near face y = 5 ± 1 after 1 / sin 30° = 2 (at x = 6.23, on the face).
    m = reading(make_lab(wall_xml(wall)), 4, 5, 0)
    assert m.ir[0] == ir_expected(2.0) == 0.5


def test_ir_vertex_inside_the_cone_nearer_than_any_ray_hit_sets_the_distance():
    # A small block between the centre ray and the +30° ray: no ray touches it, but its corner
    # (5.5, 5.2) lies at bearing 11.3° from the sensor, hypot(1, 0.2) away.
    m = reading(make_lab(wall_xml(rect(5.5, 5.2, 5.7, 5.4))), 4, 5, 0)
    assert m.ir[0] == ir_expected(math.hypot(1.0, 0.2)) == 1.0


def test_ir_vertex_outside_the_cone_is_not_seen():
    # Corner (5.5, 5.75) at bearing 36.9°: outside ±30°; the +30° ray passes below the block.
    m = reading(make_lab(wall_xml(rect(5.5, 5.75, 5.7, 5.95))), 4, 5, 0)
    assert m.ir[0] == ir_expected(15.5)  # the border x = 20 straight ahead


@pytest.mark.parametrize(("gap", "value"), [(0.005, 100.0), (0.02, 50.0)])
def test_ir_saturates_at_100_when_d_is_at_most_0_01(gap, value):
    m = reading(FRONT_WALL, 6.1 - 0.5 - gap, 5, 0)
    assert m.ir[0] == value


@pytest.mark.parametrize("block", [rect(6.1, 1, 6.3, 9), rect(5.5, 5.2, 5.7, 5.4)], ids=["edges", "vertex-in-cone"])
def test_ir_ignores_painted_lines(block):
    line_lab = make_lab(wall_xml(block, height=0))
    assert reading(line_lab, 4, 5, 0).ir[0] == ir_expected(15.5)


def test_ir_sees_another_robot_inside_the_cone_at_centre_distance_minus_radius():
    sim = make_sim(EMPTY, [(4, 5, 0), (7, 5, 180)])
    sim.step()  # a cycle at rest: the sensors are recomputed with both robots present
    assert sim.measures(1).ir[0] == ir_expected(2.5 - 0.5)


def test_ir_sees_another_robot_overlapping_the_cone_edge():
    big_d, psi = 2.0, math.radians(5)  # robot centre at bearing 35° = 5° beyond the cone edge
    other = (4.5 + big_d * math.cos(math.radians(35)), 5 + big_d * math.sin(math.radians(35)))
    expected = big_d * math.cos(psi) - math.sqrt(0.25 - (big_d * math.sin(psi)) ** 2)
    sim = make_sim(EMPTY, [(4, 5, 0), (*other, 0)])
    sim.step()
    assert sim.measures(1).ir[0] == ir_expected(expected)
    assert ir_expected(expected) != ir_expected(15.5)


def test_ir_does_not_see_a_robot_beyond_30_degrees_plus_asin_half_over_d():
    big_d = 2.0
    bearing = math.radians(30) + math.asin(0.5 / big_d) + math.radians(1)
    other = (4.5 + big_d * math.cos(bearing), 5 + big_d * math.sin(bearing))
    sim = make_sim(EMPTY, [(4, 5, 0), (*other, 0)])
    sim.step()
    assert sim.measures(1).ir[0] == ir_expected(15.5)


def test_ir_noise_is_additive_in_the_inverse_distance_and_unclamped():
    """σ = ObstacleNoise whatever the level (a multiplicative noise would scale with 1/d), and
    readings below 0 occur when the ideal value is near 0."""
    params = quiet(obstacle_noise=0.1)
    near = at_rest(make_sim(FRONT_WALL, [(5.1, 5, 0)], params, seed=1), 2000, lambda m: m.ir[0])  # d 0.5
    far = at_rest(make_sim(EMPTY, [(10, 5, 0)], params, seed=2), 2000, lambda m: m.ir[0])  # d 9.5
    spread = math.sqrt(0.1**2 + 0.1**2 / 12)  # Gaussian plus the 0.1 quantization
    for values, ideal in ((near, 2.0), (far, 1 / 9.5)):
        assert abs(values.mean() - ideal) < 0.01
        assert values.std() == pytest.approx(spread, rel=0.08)
        assert np.allclose(values * 10, np.round(values * 10))  # still multiples of 0.1
    assert (far < 0).mean() > 0.02


# --- compass, §5.3 --------------------------------------------------------------------------------


@pytest.mark.parametrize(("dir_deg", "compass"), [(14.6, 15), (14.4, 14), (-14.6, -15), (179.6, 180), (-179.6, -180)])
def test_compass_is_the_heading_rounded_to_whole_degrees(dir_deg, compass):
    assert reading(EMPTY, 5, 5, dir_deg).compass == compass


def test_compass_noise_sigma_is_compass_noise_degrees():
    values = at_rest(make_sim(EMPTY, [(5, 5, 30.3)], quiet(compass_noise=2.0), seed=3), 2000, lambda m: m.compass)
    assert abs(values.mean() - 30.3) < 0.15
    assert values.std() == pytest.approx(math.sqrt(4 + 1 / 12), rel=0.08)


def test_compass_off_is_not_sent():
    assert reading(EMPTY, 5, 5, 10, quiet(compass_sensor=False)).compass is None


# --- beacons, §5.5 ---------------------------------------------------------------------------------


def beacon_lab(bx, by, b_height=5.0, walls=""):
    return make_lab(f'<Beacon X="{bx}" Y="{by}" Height="{b_height}"/>{walls}')


@pytest.mark.parametrize(
    ("robot", "beacon", "expected"),
    [
        ((5, 5, 0), (5, 5), -90),  # coincident: the equal-x special case gives -90
        ((5, 5, 0), (5, 8), 90),  # equal x, above
        ((5, 5, 0), (5, 2), -90),  # equal x, below
        ((5, 5, 30), (8, 8), 15),  # bearing 45° seen from heading 30°
        ((5, 5, 0), (2, 5), 180),  # straight behind
        ((5, 5, 90), (2, 5), 90),
        ((5, 5, -170), (2, 5 + 3 * math.tan(math.radians(10))), -20),  # 170° - (-170°) wraps to -20°
    ],
)
def test_beacon_reports_the_bearing_in_the_robot_frame(robot, beacon, expected):
    assert reading(beacon_lab(*beacon), *robot).beacons == (expected,)


@pytest.mark.parametrize(
    ("beacon_height", "wall_height", "visible"),
    [(2, 4, False), (2, 2, False), (2, 1, True), (5, 4, True), (4, 4, False), (2, 0, True)],
)
def test_beacon_is_blocked_only_by_walls_at_least_as_high(beacon_height, wall_height, visible):
    lab = beacon_lab(10, 5, beacon_height, wall_xml(rect(6.9, 2, 7.1, 8), height=wall_height))
    assert reading(lab, 4, 5, 0).beacons == ((0,) if visible else (None,))


def test_a_tall_wall_beyond_the_beacon_does_not_hide_it():
    lab = beacon_lab(10, 5, 2, wall_xml(rect(12, 2, 12.2, 8)))
    assert reading(lab, 4, 5, 0).beacons == (0,)


def test_beacon_outside_the_aperture_is_not_visible():
    params = quiet(beacon_aperture=math.pi / 2)
    assert reading(beacon_lab(2, 5), 5, 5, 0, params).beacons == (None,)  # 180° > 90°
    assert reading(beacon_lab(8, 8), 5, 5, 0, params).beacons == (45,)


def test_beacon_sensor_off_sends_nothing():
    assert reading(beacon_lab(8, 8), 5, 5, 0, quiet(beacon_sensor=False)).beacons is None


def test_beacon_noise_sigma_is_beacon_noise_degrees():
    sim = make_sim(beacon_lab(8, 8), [(5, 5, 0.4)], quiet(beacon_noise=2.0), seed=4)
    values = at_rest(sim, 2000, lambda m: m.beacons[0])
    assert abs(values.mean() - 44.6) < 0.15
    assert values.std() == pytest.approx(math.sqrt(4 + 1 / 12), rel=0.08)


# --- ground, §5.6 ------------------------------------------------------------------------------------


@pytest.mark.parametrize(("x", "ground"), [(3.1875, 0), (3.60, -1), (3.49, 0), (3.51, -1)])
def test_ground_needs_the_centre_within_radius_minus_half(x, ground):
    lab = make_lab('<Target X="3" Y="11" Radius="1"/>', width=28, height=14)  # as in rmi-2425 C2
    assert reading(lab, x, 11, 0).ground == ground


def test_ground_default_radius_2_and_the_last_containing_target_wins():
    lab = make_lab('<Target X="5" Y="5"/><Target X="6" Y="5" Radius="1"/><Target X="15" Y="5" Radius="1"/>')
    assert reading(lab, 3.6, 5, 0).ground == 0  # 1.4 <= 2 - 0.5
    assert reading(lab, 3.4, 5, 0).ground == -1  # 1.6 > 1.5
    assert reading(lab, 5.8, 5, 0).ground == 1  # inside targets 0 and 1: the higher index


# --- GPS, §5.4 ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(("x", "y", "gps"), [(3, 11, (843.2, 405.4)), (3.07, 11.02, (843.3, 405.4))])
def test_gps_adds_the_offset_and_rounds_to_a_tenth(x, y, gps):
    assert reading(EMPTY, x, y, 0).gps == pytest.approx(gps, abs=1e-9)


def test_gps_rounds_half_up():
    # 3 + 0.25 = 3.25 exactly: half up gives 3.3 (round-half-even would give 3.2)
    assert reading(EMPTY, 3, 5, 0, gps_offset=(0.25, 0.5)).gps == pytest.approx((3.3, 5.5), abs=1e-9)


def test_gps_offset_is_drawn_uniform_in_0_1000_per_run_when_not_fixed():
    offsets = {make_sim(EMPTY, [(5, 5, 0)], seed=s, gps_offset=None).gps_offset for s in range(20)}
    assert len(offsets) == 20
    assert all(0 <= ox < 1000 and 0 <= oy < 1000 for ox, oy in offsets)
    sim = make_sim(EMPTY, [(5, 5, 0)], seed=0, gps_offset=None)
    ox, oy = sim.gps_offset
    assert sim.measures(1).gps == pytest.approx((round_tenth(5 + ox), round_tenth(5 + oy)), abs=1e-9)


def test_gps_offset_is_shared_by_all_robots():
    sim = make_sim(EMPTY, [(4, 3, 0), (12.5, 7.25, 0)], seed=9, gps_offset=None)
    ox, oy = sim.gps_offset
    assert sim.measures(1).gps == pytest.approx((round_tenth(4 + ox), round_tenth(3 + oy)), abs=1e-9)
    assert sim.measures(2).gps == pytest.approx((round_tenth(12.5 + ox), round_tenth(7.25 + oy)), abs=1e-9)


def test_gps_linear_noise_sigma_is_gps_lin_noise():
    sim = make_sim(EMPTY, [(5, 5, 0)], quiet(gps_lin_noise=0.5), seed=5)
    errors = at_rest(sim, 2000, lambda m: m.gps[0]) - (5 + GLIBC_GPS_OFFSET[0])
    assert abs(errors.mean()) < 0.05
    assert errors.std() == pytest.approx(math.sqrt(0.25 + 0.01 / 12), rel=0.08)


def test_gps_off_sends_nothing():
    assert reading(EMPTY, 5, 5, 0, quiet(gps=False)).gps is None


# --- line sensor, §5.7 ---------------------------------------------------------------------------------

# A painted vertical line x in [3.9, 4.1], y in [4, 6]: '|' at column 5 of Row 4 with Height 0.
LINE_LAB = parse_lab(lab_xml('<Row Pos="4" Height="0.0" Pattern="     |"/>', width=28, height=14))


@pytest.mark.parametrize(
    ("robot", "value"),
    [
        ((4, 4.5, 90), "0011100"),  # elements at x = 4 - 0.24 + 0.08 i: i = 2, 3, 4 on the line
        ((4.08, 4.5, 90), "0111000"),  # element 0 is the leftmost (-x when facing +y)
        ((3.92, 4.5, -90), "0111000"),  # facing -y, the robot's left is +x
        ((3.5, 5, 0), "1111111"),  # the bar x + 0.438 = 3.938 lies across the line
        ((3.0, 5, 0), "0000000"),
    ],
)
def test_line_sensor_elements_inside_a_painted_line(robot, value):
    assert reading(LINE_LAB, *robot).line == value


def test_line_sensor_reads_zero_in_a_lab_without_lines():
    assert reading(FRONT_WALL, 5.1, 5, 0).line == "0000000"


def test_line_sensor_flips_each_element_with_probability_one_minus_true_prob():
    sim = make_sim(LINE_LAB, [(4, 4.5, 90)], quiet(line_sensor_true_prob=0.9), seed=6)
    elements = at_rest(sim, 1500, lambda m: [c == "1" for c in m.line])
    truth = np.array([c == "1" for c in "0011100"])
    rate = (elements != truth).mean(axis=0)
    assert np.all(np.abs(rate - 0.1) < 0.03)


# --- latency FIFO and requestable sensors, §5.1 --------------------------------------------------------

LATENCY_LAB = make_lab(
    '<Beacon X="10" Y="2" Height="5"/><Target X="4.5" Y="5" Radius="1"/>' + wall_xml(rect(6, 0, 6.2, 10))
)
LATENCIES = {"ir": 3, "compass": 2, "ground": 1, "beacon": 2, "collision": 1}
DEFAULTS = {"ir": 0.0, "compass": 0, "ground": -1, "beacon": None, "collision": False}


def sensor_history(params, cycles=40):
    """Every sensor after each update: the registration reading, then one per cycle."""
    sim = make_sim(LATENCY_LAB, [(4.5, 5, 30)], params)
    history = []

    def record():
        m = sim.measures(1)
        history.append(
            {"ir": m.ir[0], "compass": m.compass, "ground": m.ground, "beacon": m.beacons[0], "collision": m.collision}
        )

    record()
    sim.queue_action(1, Action(left=0.15, right=0.12))  # curving towards the wall at x = 6
    for _ in range(cycles):
        sim.step()
        record()
    return history


def test_latency_reports_the_value_measured_l_updates_earlier_and_defaults_before():
    params = quiet(obstacle_latency=3, compass_latency=2, ground_latency=1, beacon_latency=2, collision_latency=1)
    plain, delayed = sensor_history(quiet()), sensor_history(params)
    for name, lag in LATENCIES.items():
        values = [row[name] for row in plain]
        assert len(set(values)) > 1, f"{name} should change during the run"
        assert values[0] != DEFAULTS[name] or name == "collision"
        assert [row[name] for row in delayed] == [DEFAULTS[name]] * lag + values[:-lag], name
    assert any(row["collision"] for row in plain)


def test_gps_has_no_latency():
    params = quiet(obstacle_latency=3)
    sim = make_sim(EMPTY, [(5, 5, 0)], params)
    drive(sim, 0.15, 0.15)
    assert sim.measures(1).gps == pytest.approx((round_tenth(5.075 + 840.188), round_tenth(5 + 394.383)))


REQUESTABLE = quiet(
    n_requests_per_cycle=2,
    compass_requestable=True,
    obstacle_requestable=True,
    collision_requestable=True,
    beacon_requestable=False,
)


def test_requestable_sensors_are_sent_only_in_the_cycle_they_are_requested():
    sim = make_sim(EMPTY, [(5, 5, 10)], REQUESTABLE)
    sim.queue_action(1, Action(requests=("Compass", "IRSensor2")))
    sim.step()
    m = sim.measures(1)
    assert m.compass == 10 and m.ir[2] is not None
    assert m.ir[0] is None and m.ir[1] is None and m.ir[3] is None and m.collision is None
    assert m.ground == -1  # not requestable: always sent
    sim.step()  # no request this cycle
    m = sim.measures(1)
    assert m.compass is None and m.ir == (None, None, None, None)


def test_at_most_n_requests_per_cycle_are_accepted():
    sim = make_sim(EMPTY, [(5, 5, 10)], REQUESTABLE)
    sim.queue_action(1, Action(requests=("Compass", "IRSensor0", "IRSensor1", "Collision")))
    sim.step()
    m = sim.measures(1)
    assert m.compass == 10 and m.ir[0] is not None
    assert m.ir[1] is None and m.collision is None


def test_requestable_with_zero_requests_per_cycle_is_never_sent():
    sim = make_sim(EMPTY, [(5, 5, 10)], REQUESTABLE.replace(n_requests_per_cycle=0))
    sim.queue_action(1, Action(requests=("Compass",)))
    sim.step()
    assert sim.measures(1).compass is None


def test_line_sensor_reads_the_inside_of_a_large_painted_polygon():
    lab = make_lab(wall_xml(rect(2, 2, 8, 8), height=0))  # far from every edge at the centre
    sim = make_sim(lab, [(5, 5, 0)])
    assert sim.measures(1).line == "1111111"
    drive(sim, 0.15, 0.15, cycles=5)
    assert sim.measures(1).line == "1111111"
    sim_out = make_sim(lab, [(10, 5, 0)])
    assert sim_out.measures(1).line == "0000000"


@pytest.mark.parametrize(("x", "offset", "expected"), [(3, 0.15, 3.2), (1, 0.45, 1.5), (2, 0.05, 2.1)])
def test_gps_rounding_is_floor_of_ten_v_plus_half_over_ten(x, offset, expected):
    assert round_tenth(x + offset) == expected  # the spec's formula, evaluated here
    assert reading(EMPTY, x, 5, 0, gps_offset=(offset, 0.0)).gps[0] == pytest.approx(expected, abs=1e-9)


def test_line_sensor_noise_flips_elements_even_in_a_lab_without_lines():
    lab, grid = parse_lab(LABS_DIR / "rmi-2425/C4-lab.xml"), parse_grid(LABS_DIR / "rmi-2425/C4-grid.xml")
    params = parse_params(LABS_DIR / "rmi-2425/C4-config.xml")
    assert params.line_sensor_true_prob == 0.98  # not set by the 2024/25 config: the built-in default
    sim = Simulator(lab, grid, params, seed=8)
    sim.add_robot("still", 1)
    sim.start()
    lines = at_rest(sim, 1000, lambda m: [c == "1" for c in m.line])
    assert lines.mean() == pytest.approx(0.02, abs=0.006)
