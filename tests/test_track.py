"""The smooth painted track: through every control point, no kinks across nodes, arcs and straights kept."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from topotrack.maps import build_map, load_map, track_network

MAPS = ["factory", "office", "piping"]


@pytest.mark.parametrize("name", MAPS)
def test_track_passes_through_every_control_point(name):
    m = load_map(name)
    for e in m.edges:
        t = track_network(m)[e.id]
        for s, p in zip(t.knot_arc_m, e.points):
            assert t.point_at(s) == pytest.approx(p, abs=1e-9)
        assert t.length_m >= e.chord_length_m - 1e-9


@pytest.mark.parametrize("name", MAPS)
def test_no_kink_where_the_track_runs_on_through_a_node(name):
    m = load_map(name)
    for node, ends in track_network(m).joins:
        headings = []
        for eid, end in ends:
            t = track_network(m)[eid]
            h = t.heading_at(0.0) if end == "start" else t.heading_at(t.length_m) + math.pi
            headings.append(h)  # outward from the node
        ref = headings[0]
        for h in headings[1:]:
            d = abs((h - ref + math.pi) % (2 * math.pi) - math.pi)
            assert min(d, math.pi - d) < 1e-9, (node, ends)


def test_expected_joins_and_corners():
    f = track_network(load_map("factory")).joins
    at_m = sorted(tuple(sorted(e for e, _ in ends)) for node, ends in f if node == "M")
    assert at_m == [("T12", "T3"), ("T13", "T8"), ("T16", "T5"), ("T4", "T9")]  # the rose's two crossings
    p = track_network(load_map("piping")).joins
    assert not any(node == "S" and {"T22", "T24"} <= {e for e, _ in ends} for node, ends in p)  # a real corner
    assert any(node == "G" and {e for e, _ in ends} == {"T6", "T7"} for node, ends in p)  # arc leaves G tangent to T7


def test_straights_stay_straight_and_arcs_stay_circular():
    m = load_map("piping")
    t24 = track_network(m)["T24"].sample(0.002)
    arc, straight = t24[t24[:, 0] < 8], t24[t24[:, 0] >= 8]
    assert np.abs(np.hypot(arc[:, 0] - 8, arc[:, 1] - 1) - 1).max() < 1e-3
    assert np.abs(straight[:, 1]).max() < 1e-12
    t1 = track_network(m)["T1"].sample(0.01)
    assert np.abs(t1[:, 1] - 6.0).max() == 0.0


@given(
    r=st.floats(0.2, 3.0),
    span_deg=st.floats(20.0, 180.0),
    step_deg=st.floats(5.0, 30.0),
    rot=st.floats(-math.pi, math.pi),
    left=st.booleans(),
)
def test_points_sampled_from_a_circle_give_that_circle(r, span_deg, step_deg, rot, left):
    k = max(2, math.ceil(span_deg / step_deg))
    ang = np.linspace(0.0, math.radians(span_deg), k + 1) * (1 if left else -1) + rot
    pts = [(r * math.cos(a), r * math.sin(a)) for a in ang]
    m = build_map("arc", [("A", *pts[0]), ("B", *pts[-1])], [("T1", "A", "B", 1.0, 1.0, pts)])
    s = track_network(m)["T1"].sample(0.002)
    dev = np.abs(np.hypot(s[:, 0], s[:, 1]) - r).max()
    assert dev <= 7e-4 * r * (step_deg / 30.0) ** 3 + 1e-9
    assert track_network(m)["T1"].length_m == pytest.approx(r * math.radians(span_deg), rel=1e-3)


def test_reversed_queries():
    t = track_network(load_map("factory"))["T5"]
    assert t.point_at(0.3, reversed=True) == pytest.approx(t.point_at(t.length_m - 0.3))
    h = t.heading_at(0.3, reversed=True)
    h0 = t.heading_at(t.length_m - 0.3)
    assert abs((h - h0 - math.pi + math.pi) % (2 * math.pi) - math.pi) == pytest.approx(0.0, abs=1e-12)
    s = t.sample(0.05, reversed=True)
    assert tuple(s[0]) == pytest.approx((10.0, 3.55)) and tuple(s[-1]) == pytest.approx((8.0, 0.0))


def test_offset_stays_with_the_stretch_being_driven_at_a_crossing():
    from topotrack.maps.track import TrackPath
    from topotrack.planning.routes import Route, RouteEdge

    m = load_map("factory")
    r = Route(
        "factory",
        ("C", "M", "J", "K", "L", "M", "G"),
        tuple(RouteEdge(e) for e in ("T3", "T13", "T14", "T15", "T16", "T9")),
        0.0,
    )
    p = TrackPath.from_route(m, r)
    first_m, second_m = p.node_s[1], p.node_s[5]
    # a point just beside M: with a hint on the first pass it belongs to C→M→J, on the second to L→M→G
    s1, off1 = p.locate(8.0, 0.005, hint_s=first_m - 0.02)
    s2, off2 = p.locate(8.0, 0.005, hint_s=second_m - 0.02)
    assert abs(s1 - first_m) < 0.02 and abs(s2 - second_m) < 0.02
    h1, h2 = p.heading_at(s1), p.heading_at(s2)
    assert abs(math.degrees(h1 - h2)) > 20  # two different stretches
    assert abs(off1) < 0.006 and abs(off2) < 0.006
