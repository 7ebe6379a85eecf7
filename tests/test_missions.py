"""Missions: transport and inspection with obstacles, re-planning, no route, lost; the 20-seed bar."""

import math
from dataclasses import replace

import numpy as np
import pytest

from topotrack.maps import load_map
from topotrack.missions import MISSION_SIM, MissionOptions, parse_obstacles, run_inspection, run_transport
from topotrack.simulation import FAULTS

FACTORY = load_map("factory")
TOUR = "B C M J K L M G H I M D E F M A B".split()


def test_an_obstacle_on_the_route_leads_to_a_replan_and_arrival():
    (r,) = run_transport(FACTORY, "B", "K", obstacles=parse_obstacles(FACTORY, ["T13@0.5"]))
    assert r.reached and r.outcome == "done"
    assert r.replans == 1 and r.blocked == ["T13"]
    assert r.route == ["B", "C", "M", "L", "K"]  # backed off to M, around by L
    assert [e["event"] for e in r.events] == ["obstructed", "replanned"]
    assert [leg["kind"] for leg in r.legs] == ["drive", "back-off", "drive"]
    assert r.max_error_m < 0.01


def test_obstacles_on_every_way_out_end_in_no_route_naming_the_blocked_edges():
    (r,) = run_transport(FACTORY, "B", "K", obstacles=parse_obstacles(FACTORY, ["T13@0.5", "T16@0.4"]))
    assert not r.reached and r.outcome == "no_route"
    assert sorted(r.blocked) == ["T13", "T16"]
    last = dict(r.events[-1])
    assert 0 < last.pop("t_s") <= r.time_s  # when, on the mission's clock
    assert last == {"event": "no_route", "from": "M", "to": "K", "blocked": ["T13", "T16"]}


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_a_tour_that_turns_back_at_a_dead_end_is_measured_on_the_stretch_driven(mode):
    # one leg A-C-B-C-A: the way out of B lies beside the way in; the axle's progress must not run back
    # down the way in (it did on 5 seeds of 12: a 0.64 m "error" on a robot that drove the line)
    office = load_map("office")
    opts = MissionOptions(faults=FAULTS["light"], sim=replace(MISSION_SIM, mode=mode, record_every_s=0.01))
    for r in run_inspection(office, ["A", "C", "B", "C", "A"], seeds=list(range(1, 7)), options=opts):
        assert r.outcome == "done" and r.max_error_m < 0.01, r.seed
        assert np.diff(r.legs[0]["columns"]["progress_m"]).min() > -0.005, r.seed


def test_a_robot_pushed_off_the_line_ends_lost_and_says_where():
    faults = __import__("topotrack.simulation", fromlist=["FaultModel"]).FaultModel(stuck="left", stuck_after_s=3.0)
    (r,) = run_transport(FACTORY, "B", "K", options=MissionOptions(faults=faults))
    assert r.outcome == "lost" and not r.reached
    ev = r.events[-1]
    assert ev["event"] in ("lost", "stalled") and {"x_m", "y_m", "near_node"} <= set(ev)


def test_inspection_tour_and_a_detour():
    (r,) = run_inspection(FACTORY, TOUR)
    assert r.reached and r.route == TOUR and r.max_error_m < 0.01
    (d,) = run_inspection(FACTORY, TOUR, obstacles=parse_obstacles(FACTORY, ["T14@0.5"]))
    assert d.reached and d.replans == 1 and d.blocked == ["T14"] and d.route[-1] == "B"


CASES = [
    ("office", "M'", "B"),
    ("office", "J", "A5"),
    ("piping", "L", "C"),
    ("piping", "I", "T"),
    ("factory", "B", "K"),
    ("factory", "B", "H"),
    ("factory", "B", "E"),
    ("factory", "tour", None),
]


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
@pytest.mark.parametrize("case", CASES)
def test_every_thesis_transport_stays_on_the_track_for_20_seeds_light_faults(case, mode):
    name, a, b = case
    m = load_map(name)
    opts = MissionOptions(
        faults="light", sim=replace(MISSION_SIM, mode=mode, record_every_s=None)
    )  # sensors, Table 4.6, marks
    res = (
        run_inspection(m, TOUR, seeds=range(20), options=opts)
        if b is None
        else run_transport(m, a, b, seeds=range(20), options=opts)
    )
    assert all(r.reached for r in res)
    assert max(r.max_error_m for r in res) < 0.01


def _segments(*kinds_and_travel):
    """Arrays of planned segments: ("straight"|"rotate", wheel travel) each."""
    travel = np.cumsum([t for _, t in kinds_and_travel])
    vl = np.array([-0.05 if k == "rotate" else 0.2 for k, _ in kinds_and_travel])
    vr = np.array([0.05 if k == "rotate" else 0.2 for k, _ in kinds_and_travel])
    return travel, vl, vr


def test_reanchoring_moves_the_odometry_either_way_but_never_across_or_into_a_rotation():
    from topotrack.simulation.kernel.odometry import reanchor_odometry

    end, vl, vr = _segments(("straight", 1.0), ("straight", 1.0), ("rotate", 0.1), ("straight", 1.0))
    assert reanchor_odometry(1.90, 1.95, 0.1, 1, end, vl, vr) == 1.95  # counted too little: forward
    assert reanchor_odometry(1.97, 1.93, 0.1, 1, end, vl, vr) == 1.93  # counted too much: back
    assert reanchor_odometry(0.97, 1.02, 0.1, 0, end, vl, vr) == 1.02  # over a straight's end is fine
    assert reanchor_odometry(1.96, 2.02, 0.1, 1, end, vl, vr) == 1.96  # would skip into the rotation
    assert reanchor_odometry(2.05, 1.98, 0.1, 2, end, vl, vr) == 2.05  # the robot is rotating already
    assert reanchor_odometry(2.12, 2.08, 0.1, 3, end, vl, vr) == 2.12  # would run part of it again
    assert reanchor_odometry(2.15, 2.2, 0.1, 3, end, vl, vr) == 2.2  # after it: fine
    assert reanchor_odometry(1.5, 1.8, 0.1, 1, end, vl, vr) == 1.5  # 30 cm off: another node's mark


def test_marks_put_the_rotation_at_the_node():
    """Dynamic mode, light faults: with the marks the robot starts its first rotation at the node; by odometry
    alone it is up to ~1 cm off (the noise the encoders count adds up over 2 m)."""
    m = load_map("piping")
    node = np.array(m.node("O").xy)

    def worst_gap(reanchor):
        opts = MissionOptions(
            faults="light",
            sim=replace(MISSION_SIM, mode="dynamic", record_every_s=0.005).with_controller(reanchor_at_marks=reanchor),
        )
        gaps = []
        for r in run_transport(m, "L", "C", seeds=range(20), options=opts):
            c = r.legs[0]["columns"]
            k = int(np.flatnonzero(c["v_cmd_left_m_s"] * c["v_cmd_right_m_s"] < 0)[0])
            gaps.append(math.hypot(c["x_m"][k] - node[0], c["y_m"][k] - node[1]))
        return max(gaps)

    with_marks, without = worst_gap(True), worst_gap(False)
    assert with_marks < 0.004 < without


def test_after_an_obstruction_under_severe_faults_the_robot_turns_round_and_gets_there_on_the_line():
    """Backing off blind drifts off the line under the severe fault's bias; turning round and following the
    line back does not (the sweep in the README measures both over 640 runs)."""
    from dataclasses import replace

    obstacles = parse_obstacles(FACTORY, ["T13@0.7"])
    for back_off in ("turn", "reverse"):
        opts = MissionOptions(sim=replace(MISSION_SIM, mode="dynamic"), faults="severe", back_off=back_off)
        results = run_transport(FACTORY, "B", "K", seeds=[1000, 1001, 1002], obstacles=obstacles, options=opts)
        assert all(r.replans == 1 and r.legs[1]["kind"] == "back-off" for r in results)
        if back_off == "turn":
            assert all(r.reached and r.max_error_m < 0.01 for r in results), [r.to_dict() for r in results]
    with pytest.raises(ValueError, match="back_off"):
        MissionOptions(back_off="fly")
