"""The thesis' three maps: shipped corrected, and the printed tables refused with each erratum named."""

import math
import warnings

import pytest

from topotrack.maps import builtin_maps, check_map_file, load_map, track_network

COUNTS = {"factory": (13, 16), "office": (47, 50), "piping": (21, 25)}


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_builtin_maps_load_cleanly(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = load_map(name)
    assert (len(m.nodes), len(m.edges)) == COUNTS[name]
    assert check_map_file(name) == []
    assert m.corrections, "every correction of the printed tables is recorded in the map file"
    for c in m.corrections:
        assert c.printed and c.used and c.why


def test_builtin_list():
    assert builtin_maps() == ["factory", "office", "piping", "straight", "curve", "composite", "desk"]


def test_the_desk_map_fits_a_table_with_the_robot_on_it():
    from dataclasses import replace

    import topotrack as tt

    m = load_map("desk")
    xy = [p for e in m.edges for p in e.points]
    body = tt.load_profile("asuro").body.radius_m
    assert min(x for x, _ in xy) - body >= 0 and max(x for x, _ in xy) + body <= 2.0
    assert min(y for _, y in xy) - body >= 0 and max(y for _, y in xy) + body <= 1.5
    opts = tt.MissionOptions(faults="light", sim=replace(tt.MissionOptions().sim, mode="dynamic", record_every_s=None))
    for a, b in (("A", "C"), ("M", "D"), ("B", "A")):
        runs = tt.run_transport(m, a, b, seeds=range(2), options=opts)
        assert all(r.reached and r.max_error_m < 0.01 for r in runs), (a, b, [r.outcome for r in runs])


def test_test_tracks_are_the_thesis_lines_and_arcs():
    import numpy as np

    s = track_network(load_map("straight"))["T1"]
    assert s.length_m == pytest.approx(5.0) and s.point_at(2.5) == pytest.approx((0.0, 2.5))
    c = track_network(load_map("curve"))["T1"].sample(0.002)
    assert np.abs(np.hypot(c[:, 0] - 2, c[:, 1]) - 2).max() < 1e-5
    comp = load_map("composite")
    assert [round(t.length_m, 4) for t in track_network(comp)] == [
        1.9,
        round(math.pi * 0.1 / 2, 4),
        1.9,
        round(math.pi / 2, 4),
        2.0,
    ]
    assert len(track_network(comp).joins) == 4  # smooth at every phase boundary


def test_office_coordinates_follow_the_control_points():
    m = load_map("office")
    assert m.node("M").xy == (2.0, -2.0)
    assert m.node("M'").xy == (2.0, -2.6)
    assert m.node("A5").xy == (9.0, -4.0)
    assert m.node("J").xy == (5.286, 1.763)
    assert m.node("A").xy == (0.191, 0.4187)
    assert m.edge("T1").points[3] == (0.4001, 0.1994)
    assert all(w == 0 for w in (m.edge(f"T{k}").forward_weight for k in range(3, 51)))


def test_piping_numbering_and_completed_tracks():
    m = load_map("piping")
    order = "AD BE DC ED FE GD HG FH EG GI HJ MF NF MN KM LO OM OP PN QO RP HS PS ST SU".split()
    for k, pair in enumerate(order, start=1):
        e = m.edge(f"T{k}")
        assert e.start + e.end == pair
        assert e.points[0] == m.node(e.start).xy and e.points[-1] == m.node(e.end).xy
    assert m.edge("T8").forward_weight == 0.3 and m.edge("T9").forward_weight == 0.3
    assert (5.866, 5.5) in m.edge("T6").points
    assert (7.134, 0.5) in m.edge("T24").points


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_printed_weights_follow_eq_3_1_to_3_3(name):
    """ψ = d·σ, σ = φ + ν: forward and backward weights differ by ν = 0.5 times the node distance d.

    Three printed edges do not: factory T14 and T15 (1.2 / 3.2 = 4·(0.3, 0.8): d = 4 m, not the
    2.69 m between the nodes), and office T9, whose weight used the printed node J (kept as printed).
    """
    m = load_map(name)
    odd = set()
    for e in m.edges:
        d = math.dist(m.node(e.start).xy, m.node(e.end).xy)
        nu = (e.backward_weight - e.forward_weight) / d
        if abs(abs(nu) - 0.5) > 2e-3:
            odd.add(e.id)
        assert 0 <= min(e.forward_weight, e.backward_weight) / d <= 0.5 + 1e-9, e.id
    assert odd == {"factory": {"T14", "T15"}, "office": {"T9"}, "piping": set()}[name]


# What the loader's own checks say about the tables as printed (tests/data/printed/*.toml).
PRINTED_ERRATA = {
    "office": [
        ("edge T1 point 4", "turns -113.1°"),
        ("edge T2 point 4", "turns +113.1°"),
        ("edge T1", "track ends 6.5 mm from its end node 'A'"),
        ("edge T2", "track ends 6.5 mm from its end node 'B'"),
        ("edge T9", "track ends 27.0 mm from its end node 'J'"),
        ("edge T3", "track ends 4000.0 mm from its end node 'L'"),
        ("edge T19", "track ends 5500.0 mm from its end node 'A5'"),
        ("edge T26", "track ends 12000.0 mm from its end node 'Y'"),
    ],
    "piping": [
        ("edge T6 point 4", "turns +75.0° at (5, 6)"),
        ("edge T12 point 3", "turns -75.0° at (0, 3)"),
        ("edge T12", "track ends 2000.0 mm from its end node 'F'"),
        ("edge T13", "track ends 1000.0 mm from its end node 'F'"),
        ("edge T23", "track ends 1000.0 mm from its end node 'S'"),
        ("edge T24 point 2", "goes back on itself"),
    ],
}


@pytest.mark.parametrize("name", sorted(PRINTED_ERRATA))
def test_printed_tables_are_refused_with_each_erratum_named(name, data_dir):
    path = data_dir / "printed" / f"{name}.toml"
    problems = check_map_file(path)
    assert all(p.severity == "error" for p in problems)
    for item, text in PRINTED_ERRATA[name]:
        assert any(p.item == item and text in p.message and p.source == str(path) for p in problems), (item, text)


def test_every_office_node_with_a_sign_error_is_found(data_dir):
    problems = check_map_file(data_dir / "printed" / "office.toml")
    named = {p.message.split("node ")[1].split(":")[0].strip("'") for p in problems if "from its" in p.message}
    assert set("L M N O P Q R S T U V W Y Z A1 A2 A3 A4 A5".split()) <= named
