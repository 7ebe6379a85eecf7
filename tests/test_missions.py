"""Missions: transport and inspection with obstacles, re-planning, no route, lost; the 20-seed bar."""

import math

import numpy as np
import pytest

from topotrack.errors import MapError, UnknownEdgeError
from topotrack.maps import load_map
from topotrack.simulation.missions import MissionOptions, parse_obstacles, run_inspection, run_transport, tour_route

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
    assert r.events[-1] == {"event": "no_route", "from": "M", "to": "K", "blocked": ["T13", "T16"]}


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


@pytest.mark.parametrize("case", [("office", "M'", "B"), ("office", "J", "A5"), ("piping", "L", "C"),
                                  ("piping", "I", "T"), ("factory", "B", "K"), ("factory", "B", "H"),
                                  ("factory", "B", "E"), ("factory", "tour", None)])
def test_every_thesis_transport_stays_on_the_track_for_20_seeds_kinematic_light_faults(case):
    name, a, b = case
    m = load_map(name)
    opts = MissionOptions(faults="light", record_every_s=None)
    res = run_inspection(m, TOUR, seeds=range(20), options=opts) if b is None else \
        run_transport(m, a, b, seeds=range(20), options=opts)
    assert all(r.reached for r in res)
    assert max(r.max_error_m for r in res) < 0.01


def test_dynamic_mode_light_faults_factory_transports_and_tour_stay_on_the_track():
    opts = MissionOptions(faults="light", mode="dynamic", record_every_s=None)
    for a, b in (("B", "K"), ("B", "H")):
        res = run_transport(FACTORY, a, b, seeds=range(20), options=opts)
        assert all(r.reached and r.max_error_m < 0.01 for r in res), (a, b)
    res = run_inspection(FACTORY, TOUR, seeds=range(20), options=opts)
    assert all(r.reached and r.max_error_m < 0.01 for r in res)


def test_json_and_eq_4_1():
    (r,) = run_transport(FACTORY, "B", "K")
    d = r.to_dict()
    assert list(d) == ["reached", "outcome", "route", "replans", "blocked", "time_s", "distance_m", "max_error_m",
                       "rms_error_m"]
    assert d["rms_error_m"] == pytest.approx(math.sqrt(r.sum_sq_m2 / (r.n_samples * (r.n_samples - 1))))
    t = r.trace()
    assert t.shape[1] == 4 and np.all(np.diff(t[:, 0]) >= 0)


def test_bad_obstacles_and_tours():
    with pytest.raises(UnknownEdgeError, match="no edge 'T99'"):
        parse_obstacles(FACTORY, ["T99@0.5"])
    with pytest.raises(MapError, match="position 1.5 is not a fraction"):
        parse_obstacles(FACTORY, ["T5@1.5"])
    with pytest.raises(MapError, match="no edge joins them"):
        tour_route(FACTORY, ["B", "K"])

