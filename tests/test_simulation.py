"""The batch simulator: exactness, determinism, sensors, faults, states."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topotrack.execution.calibration import TABLE_4_1_DM, TABLE_4_1_DS_M
from topotrack.execution.controller import ControllerConfig
from topotrack.execution.weights import OPEN_LOOP, REACTIVE_ONLY, TABLE_4_6
from topotrack.maps import build_map, load_map
from topotrack.maps.track import TrackPath, track_network
from topotrack.planning.routes import Route, RouteEdge, plan_route
from topotrack.planning.trajectory import plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.simulation import FaultModel, SimConfig, simulate

OPEN = SimConfig(controller=ControllerConfig(stop_on_alert=False))


def straight():
    m = load_map("straight")
    r = plan_route(m, "S", "E")
    return m, TrackPath.from_route(m, r), plan_trajectory(route_waypoints(m, r), start_heading=math.pi / 2)


def factory_tour():
    m = load_map("factory")
    tour = "B C M J K L M G H I M D E F M A B".split()
    edges = []
    for a, b in zip(tour, tour[1:]):
        e = next(e for e in m.edges if (e.start, e.end) in ((a, b), (b, a)))
        edges.append(RouteEdge(e.id, e.start != a))
    return m, Route("factory", tuple(tour), tuple(edges), 0.0)


@settings(max_examples=40)
@given(
    pts=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=2, max_size=6),
    dt=st.sampled_from([1e-3, 2.5e-4]),
)
def test_kinematic_run_lands_where_the_plan_does_at_any_time_step(pts, dt):
    pts = np.cumsum(np.array(pts), axis=0)
    steps = np.hypot(*np.diff(pts, axis=0).T)
    if np.any((steps < 0.05) & (steps > 0)):
        return
    plan = plan_trajectory(pts, start_heading=0.3)
    m = build_map("p", [("A", 0.0, 0.0), ("B", 5.0, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (5, 0)])])
    path = TrackPath.from_route(m, plan_route(m, "A", "B"))
    res = simulate(
        plan,
        path,
        weights=OPEN_LOOP,
        config=SimConfig(dt_s=dt, record_every_s=None, controller=ControllerConfig(stop_on_alert=False)),
    )
    end = plan.integrate()[-1]
    # Exact: the step is split where segments end, and each piece is an exact arc.
    assert np.hypot(*(res.final_pose[0, :2] - end[:2])) < 1e-9 * max(1.0, plan.length_m)
    assert res.final_pose[0, 2] == pytest.approx(end[2], abs=1e-9)
    assert res.outcome[0] == "done"
    assert res.time_s[0] == pytest.approx(plan.duration_s, abs=dt)


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_a_robot_told_to_stand_still_does_not_move(mode):
    m, path, _ = straight()
    plan = plan_trajectory([(0.0, 0.0)], start_heading=math.pi / 2)
    res = simulate(plan, path, weights=TABLE_4_6, config=SimConfig(mode=mode, max_time_s=2.0))
    assert res.final_pose[0].tolist() == [0.0, 0.0, math.pi / 2]
    assert res.distance_m[0] == 0.0


def test_the_dead_band_stops_slow_wheels_only_in_dynamic_mode():
    m, path, _ = straight()
    plan = plan_trajectory([(0.0, 0.0), (0.0, 0.2)], start_heading=math.pi / 2)
    slow = type(plan)(
        tuple(s.__class__(**{**vars(s), "v_left": 0.04, "v_right": 0.04, "duration_s": 2.0}) for s in plan.segments),
        plan.waypoints,
        plan.start_pose,
        plan.wheel_base_m,
    )
    kin = simulate(slow, path, weights=OPEN_LOOP, config=OPEN)
    dyn = simulate(
        slow,
        path,
        weights=OPEN_LOOP,
        config=SimConfig(mode="dynamic", controller=ControllerConfig(stop_on_alert=False)),
    )
    assert kin.distance_m[0] == pytest.approx(0.08)
    assert dyn.distance_m[0] == 0.0


def test_identical_robots_give_identical_results_and_seeds_differ():
    m, path, plan = straight()
    res = simulate(plan, path, seeds=[7] * 4 + [8], faults="severe", weights=TABLE_4_6)
    for k in range(1, 4):
        assert np.array_equal(res.series[k], res.series[0])
        assert res.max_error_m[k] == res.max_error_m[0]
    assert not np.array_equal(res.series[4], res.series[0])
    alone = simulate(plan, path, seeds=[8], faults="severe", weights=TABLE_4_6)
    assert np.array_equal(alone.series[0], res.series[4])  # a robot's run does not depend on its batch


def test_dense_points_keep_the_open_loop_tour_on_the_track_without_faults():
    m, route = factory_tour()
    path = TrackPath.from_route(m, route)
    e0 = route.edges[0]
    h0 = track_network(m)[e0.id].heading_at(0.0, reversed=e0.reversed)
    plan = plan_trajectory(route_waypoints(m, route, precision="dense"), start_heading=h0)
    res = simulate(
        plan,
        path,
        weights=OPEN_LOOP,
        config=SimConfig(record_every_s=None, controller=ControllerConfig(stop_on_alert=False)),
    )
    assert res.max_error_m[0] < 0.01
    assert res.completed[0]
    severe = simulate(
        plan,
        path,
        seeds=range(5),
        faults="severe",
        weights=OPEN_LOOP,
        config=SimConfig(record_every_s=None, controller=ControllerConfig(stop_on_alert=False)),
    )
    assert severe.left_track.all()  # why the thesis adds line following


def test_follow_line_alone_keeps_the_straight_with_severe_faults_follow_goal_alone_does_not():
    m, path, plan = straight()
    cfg = SimConfig(record_every_s=None, mode="dynamic", controller=ControllerConfig(stop_on_alert=False))
    line = simulate(plan, path, seeds=range(10), faults="severe", weights=REACTIVE_ONLY, config=cfg)
    goal = simulate(plan, path, seeds=range(10), faults="severe", weights=OPEN_LOOP, config=cfg)
    assert not line.left_track.any()
    assert goal.left_track.all()


def test_line_sensor_readings_follow_table_4_1():
    m, path, moving = straight()
    # stand still for 0.1 s (one segment of zero wheel speeds) and average the readings
    seg = moving.segments[0]
    still = type(moving)(
        (type(seg)(**{**vars(seg), "v_left": 0.0, "v_right": 0.0, "duration_s": 0.1}),),
        moving.waypoints,
        moving.start_pose,
        moving.wheel_base_m,
    )
    cfg = SimConfig(record_every_s=0.001)
    got = []
    for ds in TABLE_4_1_DS_M:
        # Table 4.1's ΔS > 0: the robot's centre left of the line; heading north, left is −x
        res = simulate(still, path, start_pose=(-ds, 1.0, math.pi / 2), seeds=[3], weights=OPEN_LOOP, config=cfg)
        c = res.columns(0)
        assert len(c["t_s"]) > 90
        got.append(np.mean(c["reading_left"] - c["reading_right"]))
    assert np.abs(np.array(got) - TABLE_4_1_DM).max() < 4.0
    assert np.sqrt(np.mean((np.array(got) - TABLE_4_1_DM) ** 2)) < 2.0


def test_node_marks_are_seen_and_a_robot_off_the_line_is_lost():
    m, path, plan = straight()
    res = simulate(
        plan,
        path,
        seeds=[1],
        weights=OPEN_LOOP,
        config=SimConfig(record_every_s=0.001, controller=ControllerConfig(stop_on_alert=False)),
    )
    c = res.columns(0)
    on = c["on_mark"] == 1.0
    # the sensors are 3 cm ahead of the axle: they cross E's mark (2 cm long) when the axle is 3 cm short of E
    assert on.any() and np.all(np.abs(c["progress_m"][on] - (5.0 - 0.03)) <= 0.0101)
    assert np.all(c["reading_left"][on] > 150) and np.all(c["reading_left"][on] < 175)
    off = simulate(plan, path, start_pose=(0.05, 0.5, math.pi / 2), seeds=[1], weights=TABLE_4_6)
    assert off.outcome[0] == "lost"
    assert off.time_s[0] == pytest.approx(2.0, abs=0.01)  # ControllerConfig.lost_after_s


def test_a_half_turn_at_a_dead_end_is_not_lost_and_a_turn_that_ends_off_the_line_is():
    # The robot stands on the dead end E facing out, its sensors past the line's end: the plan's first
    # segment, a half turn of 3.14 s, keeps them on bare floor longer than lost_after_s (2 s).
    m = build_map("dead-end", [("S", 0, 0), ("E", 0, 1)], [("T1", "S", "E", 1.0, 1.0, [(0, 0), (0, 1)])])
    r = Route("dead-end", ("E", "S"), (RouteEdge("T1", True),), 1.0)
    path = TrackPath.from_route(m, r)
    plan = plan_trajectory(route_waypoints(m, r), start_heading=math.pi / 2)
    turn_s = plan.segments[0].duration_s
    assert plan.segments[0].kind == "rotate" and turn_s > SimConfig().controller.lost_after_s
    for mode in ("kinematic", "dynamic"):
        res = simulate(
            plan, path, seeds=[1, 2], weights=TABLE_4_6, config=SimConfig(mode=mode), start_pose=(0.0, 1.0, math.pi / 2)
        )
        assert list(res.outcome) == ["done", "done"] and res.max_error_m.max() < 0.002
    askew = simulate(plan, path, seeds=[1], weights=TABLE_4_6, start_pose=(0.05, 1.0, math.pi / 2))
    assert askew.outcome[0] == "lost" and askew.time_s[0] == pytest.approx(turn_s, abs=0.01)


def test_an_obstacle_closes_the_bump_switches():
    m, path, plan = straight()
    res = simulate(plan, path, seeds=[1], weights=TABLE_4_6, obstacles_s=[2.0])
    assert res.outcome[0] == "obstructed"
    assert res.stop_progress_m[0] == pytest.approx(2.0 - 0.02 - 0.06, abs=0.002)
    c = res.columns(0)
    pressed = c["bump_switches"][c["state"] == 1]
    assert int(pressed[0]) == 0b011110  # a 4 cm obstacle dead ahead presses the middle four of six 1.67 cm switches


def test_the_kernel_stays_on_the_stretch_driven_at_the_rose_crossing():
    m, route = factory_tour()
    path = TrackPath.from_route(m, route)
    e0 = route.edges[0]
    h0 = track_network(m)[e0.id].heading_at(0.0, reversed=e0.reversed)
    plan = plan_trajectory(route_waypoints(m, route, precision="dense"), start_heading=h0)
    res = simulate(
        plan,
        path,
        weights=OPEN_LOOP,
        config=SimConfig(record_every_s=0.01, controller=ControllerConfig(stop_on_alert=False)),
    )
    s = res.columns(0)["progress_m"]
    assert np.all(np.diff(s) > -0.01)  # progress never jumps back to an earlier pass through M
    assert s[-1] == pytest.approx(path.length_m, abs=0.02)


def test_to_dataframe():
    m, path, plan = straight()
    res = simulate(plan, path, seeds=[1, 2])
    df = res.to_dataframe(0)
    assert {"t_s", "x_m", "lateral_error_m", "reading_left"} <= set(df.columns) and len(df) == res.n_records[0]
    assert list(res.to_dataframe()["seed"]) == [1, 2]


def test_faults_stuck_wheel_and_slip():
    m, path, plan = straight()
    stuck = simulate(plan, path, weights=OPEN_LOOP, config=OPEN, faults=FaultModel(stuck="left", stuck_after_s=1.0))
    assert stuck.final_pose[0, 2] > math.pi / 2 + 1.0  # pivots on the blocked left wheel: turns left
    slip = simulate(plan, path, weights=OPEN_LOOP, config=OPEN, faults=FaultModel(slip_left=0.1, slip_right=0.1))
    assert slip.distance_m[0] == pytest.approx(4.5, rel=1e-6)
    assert slip.estimated_final_pose[0, 1] == pytest.approx(5.0, abs=0.01)  # the encoders do not see slip


def test_dynamic_speed_loop_reaches_the_planned_speed():
    m, path, plan = straight()
    res = simulate(
        plan,
        path,
        weights=OPEN_LOOP,
        config=SimConfig(mode="dynamic", controller=ControllerConfig(stop_on_alert=False)),
    )
    c = res.columns(0)
    v = 0.5 * (c["v_left_m_s"] + c["v_right_m_s"])
    t = c["t_s"]
    assert v[np.searchsorted(t, 0.2)] == pytest.approx(0.30, rel=0.1)
    assert np.mean(v[(t > 2) & (t < 15)]) == pytest.approx(0.30, rel=0.01)
    assert res.goal_distance_m[0] < 0.03


def test_bad_inputs():
    m, path, plan = straight()
    with pytest.raises(ValueError, match="mode must be one of kinematic, dynamic"):
        SimConfig(mode="magic")
    with pytest.raises(ValueError, match="k_r has 2 values for a batch of 3 robots"):
        simulate(plan, path, seeds=[1, 2, 3], k_r=[1.0, 2.0])
    with pytest.raises(ValueError, match="unknown fault preset 'heavy'"):
        simulate(plan, path, faults="heavy")


def test_progress_is_reported_from_zero_to_one_without_changing_the_run():
    from topotrack.maps import load_map
    from topotrack.maps.track import TrackPath
    from topotrack.planning.routes import plan_route
    from topotrack.planning.trajectory import plan_trajectory
    from topotrack.planning.waypoints import route_waypoints
    from topotrack.simulation import SimConfig, simulate

    m = load_map("straight")
    route = plan_route(m, "S", "E")
    plan = plan_trajectory(route_waypoints(m, route), start_heading=1.5707963267948966)
    path = TrackPath.from_route(m, route)
    cfg = SimConfig(mode="dynamic", record_every_s=None)
    seen = []
    watched = simulate(plan, path, seeds=range(64), faults="light", config=cfg, progress=seen.append)
    plain = simulate(plan, path, seeds=range(64), faults="light", config=cfg)
    assert seen[-1] == 1.0 and all(0.0 <= f <= 1.0 for f in seen)
    assert seen == sorted(seen)
    assert np.array_equal(watched.final_pose, plain.final_pose)
