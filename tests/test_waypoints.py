"""Waypoints: low, high and dense precision; aid points on the track or rotate-in-place marks."""

import math

import numpy as np
import pytest

from topotrack.errors import WaypointError
from topotrack.maps import load_map, track_network
from topotrack.planning.routes import Route, RouteEdge, plan_route
from topotrack.planning.waypoints import route_waypoints

FACTORY = load_map("factory")


def test_low_precision_is_the_node_list():
    r = plan_route(FACTORY, "B", "K")
    w = route_waypoints(FACTORY, r, precision="low", corners="none")
    assert w.node == r.nodes and w.kind == ("node",) * len(r.nodes)
    assert [tuple(p) for p in w.xy] == [FACTORY.node(n).xy for n in r.nodes]


def test_thesis_example_c_m_j_gets_aid_points_at_m():
    """Section 4.3: C–M–J turns more than 45° at M, so M is replaced by PAUX_CM(2) and PAUX_MJ(1)."""
    r = plan_route(FACTORY, "C", "J")
    w = route_waypoints(FACTORY, r, precision="low")
    assert w.kind == ("node", "aid", "aid", "node")
    assert abs(w.turn_deg[1]) > 45
    t3, t13 = track_network(FACTORY)["T3"], track_network(FACTORY)["T13"]
    assert tuple(w.xy[1]) == pytest.approx(t3.point_at(t3.length_m - 0.10))  # τ = l = 0.10 m along the track
    assert tuple(w.xy[2]) == pytest.approx(t13.point_at(0.10))
    assert 0.099 < math.dist(w.xy[1], FACTORY.node("M").xy) <= 0.10


def test_tau_and_rotate_and_none():
    r = plan_route(FACTORY, "C", "J")
    w3 = route_waypoints(FACTORY, r, precision="low", tau_m=0.3)
    assert math.dist(w3.xy[1], FACTORY.node("M").xy) == pytest.approx(0.3, abs=2e-3)
    rot = route_waypoints(FACTORY, r, precision="low", corners="rotate")
    assert rot.kind == ("node",) * 3 and rot.rotate == (False, True, False)
    none = route_waypoints(FACTORY, r, precision="low", corners="none")
    assert none.rotate == (False,) * 3


def test_high_precision_walks_every_control_point_once_in_the_direction_of_travel():
    m = load_map("piping")
    r = plan_route(m, "H", "K")  # every edge reversed
    w = route_waypoints(m, r, precision="high", corners="none")
    expected = []
    for re_ in r.edges:
        pts = m.edge(re_.id).directed_points(re_.reversed)
        expected += list(pts if not expected else pts[1:])
    assert [tuple(p) for p in w.xy] == expected


def test_smooth_nodes_are_not_corners_at_high_precision():
    """B–C–M–I runs on smoothly through C and across the rose's crossing at M: no turn at all."""
    r = Route("factory", ("B", "C", "M", "I"), (RouteEdge("T2"), RouteEdge("T3"), RouteEdge("T12", True)), 0.0)
    w = route_waypoints(FACTORY, r, precision="high")
    assert "aid" not in w.kind
    assert max(abs(t) for t in w.turn_deg) < 1e-9
    low = route_waypoints(FACTORY, r, precision="low")  # but the node chords B→C→M turn 60° at C
    assert [n for k, n in zip(low.kind, low.node) if k == "aid"] == ["C", "C"]


def test_a_real_corner_at_the_crossing():
    r = plan_route(FACTORY, "B", "E")  # B–C–M–F–E turns 80° at M from T3 onto T5
    w = route_waypoints(FACTORY, r, precision="high")
    assert [n for k, n in zip(w.kind, w.node) if k == "aid"] == ["M", "M"]


def test_piping_corners_get_aid_points_on_the_track():
    m = load_map("piping")
    r = plan_route(m, "B", "U")  # corners at G (90°) and S (71.6°)
    w = route_waypoints(m, r, precision="high")
    aids = [(n, tuple(p)) for k, n, p in zip(w.kind, w.node, w.xy) if k == "aid"]
    assert [n for n, _ in aids] == ["G", "G", "S", "S"]
    assert aids[0][1] == pytest.approx((5.9, 5.0)) and aids[1][1] == pytest.approx((6.0, 4.9))


def test_dense_points_are_about_5_cm_apart():
    r = plan_route(FACTORY, "B", "K")
    w = route_waypoints(FACTORY, r, precision="dense", corners="none", spacing_m=0.05)
    steps = np.hypot(*np.diff(w.xy, axis=0).T)
    assert steps.max() <= 0.0501 and steps.min() > 0.03


def test_an_edge_too_short_for_its_aid_points_is_an_error():
    m = load_map("office")
    r = plan_route(m, "D'", "E")
    with pytest.raises(WaypointError, match="edge T35 is 0.600 m long, too short for aid points 0.7 m"):
        route_waypoints(m, r, precision="low", tau_m=0.7)


def test_bad_options():
    r = plan_route(FACTORY, "B", "K")
    with pytest.raises(ValueError, match="unknown precision 'medium'"):
        route_waypoints(FACTORY, r, precision="medium")
    with pytest.raises(ValueError, match="unknown corners mode"):
        route_waypoints(FACTORY, r, corners="smooth")
    with pytest.raises(ValueError, match="tau_m must be a positive distance"):
        route_waypoints(FACTORY, r, tau_m=0.0)


def test_waypoints_are_read_only():
    w = route_waypoints(FACTORY, plan_route(FACTORY, "B", "K"))
    with pytest.raises(ValueError):
        w.xy[0, 0] = 1.0
