"""The one-arc planner: exact landing on every waypoint, the thesis' equations, limits."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from topotrack.kinematics import diff_drive_step
from topotrack.maps import load_map
from topotrack.planning.routes import plan_route
from topotrack.planning.trajectory import TrajectoryParams, plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.robot import load_profile

ASURO = load_profile("asuro")
coord = st.floats(-20, 20, allow_nan=False)
points = st.lists(st.tuples(coord, coord), min_size=2, max_size=25)


def landings(plan):
    """Integrate each segment exactly from the start pose; pose at the end of each segment."""
    x, y, th = plan.start_pose
    out = []
    for s in plan.segments:
        x, y, th = diff_drive_step(x, y, th, s.v_left, s.v_right, s.duration_s, plan.wheel_base_m)
        out.append((s, (x, y, th)))
    return out


@given(pts=points, heading=st.floats(-math.pi, math.pi))
def test_exact_integration_lands_on_every_waypoint(pts, heading):
    pts = np.array(pts)
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assume(np.all((steps > 1e-3) | (steps == 0)))
    plan = plan_trajectory(pts, start_heading=heading)
    reached = set()
    for s, (x, y, th) in landings(plan):
        assert math.hypot(x - s.end_pose[0], y - s.end_pose[1]) < 1e-9
        assert abs(th - s.end_pose[2]) < 1e-9
        if s.kind != "rotate":
            wx, wy = pts[s.waypoint]
            assert math.hypot(x - wx, y - wy) < 1e-9
            reached.add(s.waypoint)
        assert max(abs(s.v_left), abs(s.v_right)) <= ASURO.max_speed_m_s + 1e-12
        assert s.duration_s > 0
    assert reached == {k for k in range(1, len(pts)) if np.any(pts[k] != pts[k - 1])}


@given(pts=points, heading=st.floats(-math.pi, math.pi))
def test_arcs_obey_the_thesis_equations(pts, heading):
    plan = plan_trajectory(np.array(pts), start_heading=heading)
    l = ASURO.wheel_base_m
    for s in plan.segments:
        if s.kind == "arc":
            phi = s.turn_rad / 2
            assert abs(phi) <= math.radians(45) + 1e-12
            c = math.dist(s.start_pose[:2], s.end_pose[:2])
            assert s.radius_m == pytest.approx(c / (2 * math.sin(phi)), rel=1e-9)
            assert s.length_m == pytest.approx(abs(s.turn_rad * s.radius_m), rel=1e-12)
            # V_R / V_L = (R + l/2) / (R − l/2), in a form that does not cancel for huge R
            assert s.v_right * (s.radius_m - l / 2) == pytest.approx(s.v_left * (s.radius_m + l / 2), rel=1e-9)
            v_m = min(max(0.2 * abs(s.radius_m) + 0.05, 0.05), 0.30)
            travel = s.travel_m
            assert s.duration_s == pytest.approx(travel / v_m, rel=1e-9) or max(
                abs(s.v_left), abs(s.v_right)
            ) == pytest.approx(0.30)
        elif s.kind == "straight":
            assert s.v_left == s.v_right == 0.30 and s.radius_m is None and s.turn_rad == 0.0
        else:
            assert s.v_left == -s.v_right and s.radius_m == 0.0 and s.length_m == 0.0


def test_straight_is_exact():
    plan = plan_trajectory([(0, 0), (0, 5)], start_heading=math.pi / 2)
    (s,) = plan.segments
    assert s.kind == "straight" and s.radius_m is None and s.duration_s == pytest.approx(5 / 0.3)
    assert s.v_left == s.v_right


def test_beyond_45_degrees_the_robot_rotates_in_place_first():
    plan = plan_trajectory([(0, 0), (0, 1)], start_heading=0.0)  # 90° to the left
    rot, straight = plan.segments
    assert rot.kind == "rotate" and rot.turn_rad == pytest.approx(math.pi / 2)
    assert rot.v_right == pytest.approx(0.05) and rot.v_left == pytest.approx(-0.05)
    assert rot.duration_s == pytest.approx((math.pi / 2) * 0.05 / 0.05)  # Δd = |γ|·l/2 at 0.05 m/s
    assert straight.kind == "straight"


def test_tight_arc_uses_eq_3_10_and_keeps_wheels_within_the_maximum():
    plan = plan_trajectory([(0, 0), (0.05, 0.05)], start_heading=0.0)  # R = 0.05 < l/2... equal: eq 3.9
    s = plan.segments[0]
    assert s.radius_m == pytest.approx(0.05)
    plan = plan_trajectory([(0, 0), (0.03, 0.03)], start_heading=0.0)  # R = 0.03 < l/2 = 0.05
    s = plan.segments[0]
    assert s.travel_m == pytest.approx(abs(s.turn_rad) * (0.03 + 0.05))
    assert s.v_left < 0 < s.v_right  # the inner wheel runs backwards


def test_wheels_are_scaled_together_never_clipped_alone():
    params = TrajectoryParams(speed_gain_per_s=2.0)  # V_m would reach 0.30 on R = 1.5: outer wheel too fast
    plan = plan_trajectory([(0, 0), (1.5, 1.5)], start_heading=0.0, params=params)
    s = plan.segments[0]
    assert max(abs(s.v_left), abs(s.v_right)) == pytest.approx(0.30)
    assert (s.v_right - s.v_left) / 0.1 * s.radius_m == pytest.approx((s.v_left + s.v_right) / 2)


def test_rotate_marks_and_final_heading():
    m = load_map("factory")
    w = route_waypoints(m, plan_route(m, "C", "J"), precision="low", corners="rotate")
    plan = plan_trajectory(w, start_heading=0.0, final_heading=0.0)
    kinds = [s.kind for s in plan.segments]
    assert kinds.count("rotate") >= 2 and kinds[-1] == "rotate"
    assert plan.segments[-1].end_pose[2] % (2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    i = next(k for k, s in enumerate(plan.segments) if s.kind == "rotate" and s.waypoint == 1)
    assert plan.segments[i + 1].kind == "straight"  # after turning to face J, straight to it


def test_json_contract():
    plan = plan_trajectory([(0, 0), (1, 0.2), (2, 0)], start_heading=0.0)
    d = plan.to_dict()
    assert list(d) == ["wheel_base_m", "start_pose", "waypoints", "segments", "length_m", "duration_s"]
    assert set(d["segments"][0]) >= {"v_left", "v_right", "duration_s", "radius_m", "end_pose"}
    assert d["duration_s"] == pytest.approx(sum(s["duration_s"] for s in d["segments"]))


def test_bad_input():
    with pytest.raises(ValueError, match="at least one waypoint"):
        plan_trajectory(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="finite"):
        plan_trajectory([(0, 0), (math.nan, 1)])
    with pytest.raises(ValueError, match="max_phi_deg"):
        TrajectoryParams(max_phi_deg=120)
