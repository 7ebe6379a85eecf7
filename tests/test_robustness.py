"""The realistic robot under the thesis' severe faults: marks matched by odometry, rotations closed on the
line (and left open where the sensors cannot tell the lines apart), the junctions' other lines, the stop
at the goal, the lost-line search, and a controller that sees only its sensors."""

import math
from dataclasses import replace

import numpy as np
import pytest

from topotrack.maps import load_map
from topotrack.maps.junctions import CHORDS_PER_EDGE
from topotrack.maps.track import TrackPath
from topotrack.missions import MISSION_SIM, MissionOptions, run_inspection, run_transport
from topotrack.planning.routes import plan_route
from topotrack.planning.trajectory import plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.robot import load_profile
from topotrack.simulation import FaultModel, simulate
from topotrack.simulation.turns import closable_rotations, line_half_angle

PIPING, FACTORY = load_map("piping"), load_map("factory")
TOUR = "B C M J K L M G H I M D E F M A B".split()
# seeds these tests use were not the ones the behaviours were developed on (0-9)
SEEDS = range(500, 510)


def _mission_plan(m, a, b):
    route = plan_route(m, a, b)
    path = TrackPath.from_route(m, route)
    w = route_waypoints(m, route, precision="dense", corners="rotate", max_turn_deg=5.0)
    return plan_trajectory(w, start_heading=path.heading_at(0.0)), path


def test_junction_lines_are_drawn_beside_the_path_from_the_edge_of_the_mark():
    route = plan_route(FACTORY, "B", "K")
    path = TrackPath.from_route(FACTORY, route)
    chords, first = path.junctions
    counts = dict(zip(path.nodes, np.diff(first) // CHORDS_PER_EDGE))
    assert counts == {"B": 1, "C": 0, "M": 6, "J": 0, "K": 1}  # B-A and K-L beside the ends; M: 8 lines, 2 driven
    m_xy = np.array(FACTORY.node("M").xy)
    j = path.nodes.index("M")
    ends = chords[first[j] : first[j + 1]]
    r = np.hypot(*(ends[:, :2] - m_xy).T)
    assert r.min() == pytest.approx(0.02, abs=1e-6) and r.max() < 0.08  # outside the 4 cm mark, within 8 cm


def test_rotations_close_on_the_line_only_where_the_sensors_can_tell_the_lines_apart():
    alpha = line_half_angle(load_profile("asuro"))
    assert math.degrees(alpha) == pytest.approx(28.0, abs=0.5)
    plan, path = _mission_plan(PIPING, "L", "C")  # right-angle corners, nothing else there
    rot = [k for k, s in enumerate(plan.segments) if s.kind == "rotate"]
    assert closable_rotations(plan, path, load_profile("asuro"), math.radians(20))[rot].all()
    plan, path = _mission_plan(FACTORY, "B", "K")  # the rotation at M: lines 27° apart there
    rot = [k for k, s in enumerate(plan.segments) if s.kind == "rotate"]
    assert not closable_rotations(plan, path, load_profile("asuro"), math.radians(20))[rot].any()


def _severe(mode="dynamic", **controller):
    sim = replace(MISSION_SIM, mode=mode, record_every_s=None).with_controller(**controller)
    return MissionOptions(faults="severe", sim=sim)


def test_closed_rotations_end_nearer_the_line_than_the_encoders_alone():
    closed = run_transport(PIPING, "I", "T", seeds=SEEDS, options=_severe())
    opened = run_transport(PIPING, "I", "T", seeds=SEEDS, options=_severe(close_rotations=False))
    err_c = np.abs([e for r in closed for e in r.turn_errors_rad])
    err_o = np.abs([e for r in opened for e in r.turn_errors_rad])
    assert len(err_c) == len(err_o) == 3 * len(SEEDS)
    assert math.degrees(err_c.max()) < 5.0 and err_c.mean() < 0.7 * err_o.mean()
    d = closed[0].to_dict()
    assert len(d["turn_errors_deg"]) == 3 and d["max_turn_error_deg"] == max(abs(v) for v in d["turn_errors_deg"])


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_severe_faults_on_the_factory_tour_never_take_a_wrong_branch_at_m(mode):
    res = run_inspection(FACTORY, TOUR, seeds=SEEDS, options=_severe(mode))
    assert all(r.reached and r.route == TOUR for r in res)
    assert max(r.max_error_m for r in res) < 0.01


def test_marks_are_matched_by_odometry_where_dead_reckoning_has_drifted():
    """A 2 m straight under the severe bias turns the dead-reckoned heading ~20° (follow-line corrects a
    bias the encoders do not see); marks are still matched, so the first rotation starts at the node."""
    res = simulate(
        *_mission_plan(PIPING, "L", "C"),
        seeds=SEEDS,
        faults="severe",
        config=replace(MISSION_SIM, mode="dynamic", record_every_s=0.005),
    )
    node = np.array(PIPING.node("O").xy)
    for i in range(len(SEEDS)):
        c = res.columns(i)
        k = int(np.flatnonzero(c["v_cmd_left_m_s"] * c["v_cmd_right_m_s"] < 0)[0])
        assert math.hypot(c["x_m"][k] - node[0], c["y_m"][k] - node[1]) < 0.01
    assert (res.outcome == "done").all() and res.max_error_m.max() < 0.01


def test_the_robot_stops_on_the_goal_mark_even_when_its_wheels_run_fast():
    """Both wheels 3 % faster over the floor than the encoders say: the odometry alone would end the
    plan ~15 cm past C, off the end of the line; the marks and the line's end stop it at C."""
    m, g = PIPING, np.array(PIPING.node("C").xy)
    fast = FaultModel(noise_amp_m_s=0.001, bias_left_m_s=0.01, bias_right_m_s=0.01)
    for reanchor, limit in ((True, 0.01), (False, None)):
        opts = MissionOptions(faults=fast, sim=MISSION_SIM.with_controller(reanchor_at_marks=reanchor))
        res = run_transport(m, "L", "C", seeds=SEEDS[:3], options=opts)
        ends = [
            np.hypot(
                *(np.array(r.legs[-1]["columns"]["x_m"][-1:].tolist() + r.legs[-1]["columns"]["y_m"][-1:].tolist()) - g)
            )
            for r in res
        ]
        if limit:
            assert all(r.reached for r in res) and max(ends) < limit
        else:
            assert not any(r.reached for r in res)  # the thesis' robot without its marks overshoots


def test_dynamic_robots_stop_on_the_goal_mark_not_past_it():
    """The motors run down ~7 mm from 0.3 m/s: approached at 0.1 m/s from its mark, the robot stops on it."""
    g = np.array(PIPING.node("C").xy)
    for slow, limit in ((0.1, 0.007), (None, 0.02)):
        opts = replace(
            _severe(approach_speed_m_s=slow),
            sim=replace(_severe().sim, record_every_s=1.0).with_controller(approach_speed_m_s=slow),
        )
        ends = [
            np.hypot(r.legs[-1]["columns"]["x_m"][-1] - g[0], r.legs[-1]["columns"]["y_m"][-1] - g[1])
            for r in run_transport(PIPING, "L", "C", seeds=SEEDS, options=opts)
        ]
        assert max(ends) < limit
        if slow is None:
            assert np.median(ends) > 0.005  # without: past the goal by the run-down


def test_the_line_end_moves_the_odometry_forward_only_and_within_the_window():
    from topotrack.simulation.kernel.perception import MarkParams, localise_at_line_end
    from topotrack.simulation.kernel.state import Estimate

    mk = MarkParams(0.01, 0.0, 0.0, 1.0, 1.0)
    plan = (
        np.array([5.0, 10.0]),
        np.array([1.0, 2.0]),
        np.array([0.2, 0.2]),
        np.array([0.2, 0.2]),
        np.zeros(2, dtype=bool),
    )

    def at(odo, goal):
        return localise_at_line_end(mk, 0.03, Estimate(0.0, 0.0, 0.0, odo, 0.0, 1), goal, 1, plan)

    # goal at 2.0 of wheel travel; the sensors lose the line 2 cm (4 cm of travel) before the axle gets there
    assert at(1.90, 2.0) == pytest.approx(1.96)
    assert at(1.98, 2.0) == 1.98  # already past: unchanged
    assert at(1.00, 2.0) == 1.00  # far off: another line's end
    assert at(1.90, -1.0) == 1.90  # no planned odometry


def test_a_robot_set_down_askew_finds_the_line_again_with_the_search_and_is_lost_without():
    plan, path = _mission_plan(PIPING, "L", "C")
    x0, y0, th0 = plan.start_pose
    out = {}
    for rec in (False, True):
        res = simulate(
            plan,
            path,
            seeds=SEEDS[:3],
            faults="light",
            start_pose=(x0, y0, th0 + 0.6),
            config=replace(MISSION_SIM, mode="dynamic", record_every_s=None).with_controller(recovery=rec),
        )
        out[rec] = res
    assert (out[False].outcome == "lost").all()
    assert (out[True].outcome == "done").all() and (out[True].goal_distance_m < 0.02).all()


def test_the_search_phases_sweep_then_back_then_fail():
    from collections import namedtuple

    from topotrack.simulation.kernel import recovery as rc
    from topotrack.simulation.kernel.state import Wheels

    sr = rc.SearchParams(math.radians(30), 0.1, 0.05)
    tick, l = 0.0035, 0.1
    rn = namedtuple("Run", ["tick_m", "l"])(tick, l)

    def search(phase, tick_l, tick_r, line_seen=False, ds=0.0):
        wheels = Wheels(0.0, 0.0, tick_l, tick_r, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return rc.search(sr, rn, (phase, 0, 0, 0.0, 0.2, 1, 0.0, 0.0), wheels, line_seen, ds)

    ph, vl, vr, _, _ = search(rc.LEFT, 0, 0)
    assert (ph, vl, vr) == (rc.LEFT, -0.1, 0.1)
    n = int(math.ceil(math.radians(30) * l / 2 / tick))  # ticks per wheel for 30°
    ph, vl, vr, _, _ = search(rc.LEFT, -n, n)
    assert (ph, vl, vr) == (rc.RIGHT, 0.1, -0.1)
    ph, vl, vr, _, _ = search(rc.RIGHT, n, -n)
    assert ph == rc.CENTRE and (vl, vr) == (-0.1, 0.1)
    ph, vl, vr, _, _ = search(rc.CENTRE, 0, 0)
    assert ph == rc.BACK and (vl, vr) == (-0.1, -0.1)
    back = int(0.2 / tick) + 1
    ph, vl, vr, backed, _ = search(rc.BACK, -back, -back)
    assert ph == rc.FAILED and (vl, vr) == (0.0, 0.0) and backed >= 0.2
    ph, vl, vr, _, _ = search(rc.BACK, -3, -3, line_seen=True, ds=0.004)
    assert ph == rc.ALIGN_LEFT and (vl, vr) == (-0.1, 0.1)  # the line found to the left: turn onto it


def test_the_controller_sees_only_its_sensors_the_same_commands_until_the_readings_differ():
    """Two fault models the encoders cannot tell apart (an unseen bias on the right wheel, or none):
    step for step, the same commands until the first reading that differs."""
    plan, path = _mission_plan(PIPING, "L", "C")
    runs = [
        simulate(
            plan,
            path,
            seeds=[7],
            faults=f,
            config=replace(MISSION_SIM, mode=mode, record_every_s=0.001, max_time_s=20.0),
        )
        for mode in ("kinematic", "dynamic")
        for f in (FaultModel(), FaultModel(bias_right_m_s=0.005))
    ]
    for a, b in (runs[:2], runs[2:]):
        ca, cb = a.columns(0), b.columns(0)
        n = min(len(ca["t_s"]), len(cb["t_s"]))
        seen = np.flatnonzero(
            (ca["reading_left"][:n] != cb["reading_left"][:n]) | (ca["reading_right"][:n] != cb["reading_right"][:n])
        )
        k = int(seen[0])
        assert k > 0  # (a reading near a rounding edge can part within a few steps)
        for col in ("v_cmd_left_m_s", "v_cmd_right_m_s"):
            assert np.array_equal(ca[col][:k], cb[col][:k])
        assert not np.array_equal(ca["x_m"][:k], cb["x_m"][:k])  # while the robots themselves differ


def test_the_line_laws_p_is_the_thesis_pd_adds_the_rate_and_kalman_filters_the_readings():
    from topotrack.simulation.kernel import line_laws as ll

    def lp(law, td=0.05, ti=1.0):
        return ll.LawParams(law, td, ti, 0.0005, 0.5, 0.001)

    st = ll.INITIAL
    assert ll.line_law(lp(ll.LAW_P), st, 0.003, True) == (0.003, st)  # eq. 3.15-3.16 unchanged
    # a line drifting away at 0.1 m/s: PD leads it by T_d × the (filtered) rate
    for law in (ll.LAW_PD, ll.LAW_KALMAN):
        st, u = ll.INITIAL, 0.0
        for k in range(400):
            u, st = ll.line_law(lp(law), st, 1e-4 * k, True)
        assert u == pytest.approx(0.0399 + 0.05 * 0.1, rel=0.05), law
    # noisy readings of a still line: the Kalman estimate is steadier than the readings
    rng = np.random.default_rng(1)
    z = 0.002 + 0.0005 * rng.standard_normal(3000)
    st, us = ll.INITIAL, []
    for v in z:
        u, st = ll.line_law(lp(ll.LAW_KALMAN, td=0.0), st, float(v), True)
        us.append(u)
    assert np.std(us[1000:]) < 0.5 * np.std(z) and abs(np.mean(us[1000:]) - 0.002) < 2e-4
    # no line in sight: the laws hold (P passes ΔS = 0 through, as the thesis' law does)
    u, st2 = ll.line_law(lp(ll.LAW_PID), st, 0.0, False)
    assert u == 0.0 and st2 == st


@pytest.mark.parametrize("law", ["pd", "pid", "kalman"])
def test_missions_drive_with_every_line_law(law):
    res = run_transport(PIPING, "L", "C", seeds=SEEDS[:3], options=_severe(line_law=law))
    assert all(r.reached for r in res) and max(r.max_error_m for r in res) < 0.01
