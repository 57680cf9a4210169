"""The return graph of spec §8.6.1 on small hand-made labs: every expected value is worked out
from the spec's construction by hand (convex corners, reachableRobot, tangents, arcs, Dijkstra,
FLT_MAX), not taken from the code; the official numbers are in test_reference_logs.py."""

from __future__ import annotations

import math

import pytest
from conftest import make_lab, rect, wall_xml

from ciberrato_gym.physics.world import World
from ciberrato_gym.scoring.return_graph import FLT_MAX, ReturnGraph, arc_length, convex_corners

R = 0.5
SQUARE = rect(4, 2, 6, 4)  # one 2×2 wall in the middle of a 10×6 arena


def _graph(*walls: list[tuple[float, float]], starts=((2.0, 3.0),)) -> ReturnGraph:
    lab = make_lab("".join(wall_xml(w) for w in walls), width=10, height=6)
    return ReturnGraph(World(lab), starts)


def test_every_corner_of_a_counter_clockwise_square_is_convex_and_none_of_the_border():
    """§8.6.1: convex when the signed turn from the previous edge to the next is < 0; the border
    (0,0), (0,H), (W,H), (W,0) of §1 turns the other way at every corner."""
    corners = convex_corners([rect(0, 0, 1, 1)])
    assert [(c.x, c.y) for c in corners] == rect(0, 0, 1, 1)
    assert convex_corners([((0, 0), (0, 6), (10, 6), (10, 0))]) == []
    assert [(c.x, c.y) for c in _graph(SQUARE).corners] == SQUARE  # the lab's border adds none


def test_the_reflex_corner_of_an_l_shaped_wall_is_not_convex():
    ell = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]  # counter-clockwise; (1, 1) points inwards
    assert [(c.x, c.y) for c in convex_corners([ell])] == [p for p in ell if p != (1, 1)]


def test_gamma_is_the_angle_of_the_edge_to_the_previous_corner():
    first, second = convex_corners([rect(0, 0, 1, 1)])[:2]
    assert first.gamma == pytest.approx(math.pi / 2)  # corner 0's previous corner is the last, (0, 1)
    assert second.gamma == pytest.approx(math.pi)  # (1, 0) looks back at (0, 0)


def test_an_arc_goes_the_other_way_round_when_gamma_lies_between_the_two_nodes():
    """R·|α − β|, or R·(2π − |α − β|) when γ is strictly between α and β."""
    assert arc_length(math.pi / 2, math.pi, 0.0) == pytest.approx(R * math.pi / 2)
    assert arc_length(math.pi / 2, -math.pi / 2, 0.0) == pytest.approx(R * math.pi)  # through the far side
    assert arc_length(0.5, -0.5, 0.0) == pytest.approx(R * (2 * math.pi - 1.0))
    assert arc_length(0.5, 0.5, 0.0) == 0.0
    assert arc_length(0.0, 1.0, 0.0) == pytest.approx(R)  # γ at an end is not between


def test_the_distance_is_0_at_the_start_and_straight_when_the_segment_is_free():
    g = _graph(SQUARE)
    assert g.distance((2.0, 3.0), (2.0, 3.0)) == 0.0
    assert g.distance((2.0, 3.0), (2.0, 5.0)) == pytest.approx(2.0)  # the direct start → p link


def test_reachable_robot_needs_the_side_rays_free_and_the_ends_clear():
    """A segment above the square's top (y = 4) is free only when its copies shifted by 0.999·R
    clear the wall too; an end 0.49 from a wall is refused."""
    g = _graph(SQUARE)
    assert not g.reachable((1.0, 4.45), (9.0, 4.45))  # the lower copy, at y 3.9505, cuts the wall
    assert g.reachable((1.0, 4.5), (9.0, 4.5))  # the lower copy passes at y 4.0005
    assert not g.reachable((1.0, 3.0), (3.51, 3.0))  # 0.49 from the square's left face
    assert g.reachable((1.0, 3.0), (3.5, 3.0))  # 0.5 ≥ 0.999·R


def test_the_way_round_a_square_is_tangent_arc_edge_arc_tangent():
    """From (2, 3) to (8, 3) behind the square [4, 6] × [2, 4]: the tangent from the start to the
    circle of radius R at corner (4, 4), the arc to the node above it (the parallel tangent along
    the top edge), 2 along the edge, and the mirror image down to the point."""
    g = _graph(SQUARE)
    to_corner = math.hypot(2, 1)  # |(2, 3) − (4, 4)|
    tangent = math.sqrt(to_corner**2 - R**2)
    # The tangent point is at angle π + atan(1/2) − acos(R/|p − c|) seen from the corner; the node
    # above it at π/2; γ (towards the previous corner (6, 4)) is 0, not between them.
    arc = R * (math.pi + math.atan(0.5) - math.acos(R / to_corner) - math.pi / 2)
    assert g.distance((2.0, 3.0), (8.0, 3.0)) == pytest.approx(2 * (tangent + arc) + 2.0, abs=1e-12)


def test_no_path_is_flt_max():
    """A wall from the bottom border to the top one splits the arena: MAXFLOAT (§8.6.1)."""
    g = _graph(rect(4.9, 0, 5.1, 6))
    assert g.distance((2.0, 3.0), (8.0, 3.0)) == FLT_MAX == 3.4028234663852886e38


def test_a_query_leaves_nothing_behind():
    """The current point is added for one cycle only: the answers do not depend on the order."""
    points = [(8.0, 3.0), (5.0, 5.2), (7.0, 1.0), (5.0, 0.8)]
    forwards = [_graph(SQUARE).distance((2.0, 3.0), p) for p in points]
    g = _graph(SQUARE)
    backwards = [g.distance((2.0, 3.0), p) for p in reversed(points)]
    assert backwards[::-1] == forwards


def test_every_grid_position_is_a_start_point():
    g = _graph(SQUARE, starts=((2.0, 3.0), (8.0, 3.0)))
    assert g.distance((8.0, 3.0), (2.0, 3.0)) == pytest.approx(g.distance((2.0, 3.0), (8.0, 3.0)))


def test_a_point_closer_than_0_999_r_to_a_wall_has_no_path():
    """Every link into p is a reachableRobot segment ending at p (§8.6.1), so p must keep 0.999·R
    from the walls: within R of a corner, where no tangent exists, there is no path at all."""
    g = _graph(SQUARE)
    assert g.distance((2.0, 3.0), (3.6, 4.1)) == FLT_MAX  # 0.41 from the corner (4, 4), in sight
    assert g.distance((2.0, 3.0), (3.5, 4.0)) == pytest.approx(math.hypot(1.5, 1.0))  # 0.5 from it
