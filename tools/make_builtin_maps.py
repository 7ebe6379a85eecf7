"""Regenerate the built-in maps from the thesis' annex E, with every correction recorded.

    python tools/make_builtin_maps.py ../shared/seed/thesis.txt

writes ``src/topotrack/data/maps/{factory,office,piping}.toml`` (corrected) and
``tests/data/printed/{factory,office,piping}.toml`` (the tables as printed, errors included,
which the tests feed to the loader to show that its checks find each erratum).
"""

from __future__ import annotations

import copy
import json
import math
import sys
from pathlib import Path

from annex_e import parse_annex_e

ROOT = Path(__file__).resolve().parent.parent

PIPING_ORDER = ("AD BE DC ED FE GD HG FH EG GI HJ MF NF MN KM LO OM OP PN QO RP HS PS ST SU").split()

INFO = {
    "factory": {
        "description": "Factory: the 'double infinity' (four-petal rose) track of the thesis, 13 nodes, 16 edges",
        "source": "Thesis annex E.1: tables E.1 (nodes), E.2 (weights), E.3 (control points)",
    },
    "office": {
        "description": "Office: corridors with rooms on both sides, 47 nodes, 50 edges",
        "source": "Thesis annex E.2: tables E.5 (nodes), E.6 (weights), E.7 (control points)",
    },
    "piping": {
        "description": "Piping system: pipes to inspect, 21 nodes, 25 edges",
        "source": "Thesis annex E.3: tables E.9 (nodes), E.10 (weights), E.11 (control points)",
    },
}


def printed_maps(thesis: Path) -> dict[str, dict]:
    """The three maps exactly as annex E prints them (edges named by the control-point table)."""
    raw = parse_annex_e(thesis)
    out = {}
    for name, d in raw.items():
        nodes = [{"name": n, "x": x, "y": y} for n, x, y in d["nodes"]]
        ids = list(d["points"])
        edges = []
        for w, tid in zip(d["weights"], ids):
            edges.append(
                {
                    "id": tid,
                    "start": w["start"],
                    "end": w["end"],
                    "forward_weight": w["forward"],
                    "backward_weight": w["backward"],
                    "points": [list(p) for p in d["points"][tid]],
                }
            )
        if name == "piping":
            assert [w["pair"] for w in d["weights"]] == PIPING_ORDER
        out[name] = {"name": name, **INFO[name], "nodes": nodes, "edges": edges}
    return out


def _node(m: dict, name: str) -> dict:
    return next(n for n in m["nodes"] if n["name"] == name)


def _edge(m: dict, eid: str) -> dict:
    return next(e for e in m["edges"] if e["id"] == eid)


def _fmt(v: float) -> str:
    return f"{v:g}"


def correct(printed: dict[str, dict]) -> dict[str, dict]:
    maps = copy.deepcopy(printed)
    for m in maps.values():
        m["corrections"] = []

    def record(m: dict, item: str, table: str, was: str, used: str, why: str) -> None:
        m["corrections"].append({"item": item, "table": table, "printed": was, "used": used, "why": why})

    # --- factory --------------------------------------------------------------------------
    f = maps["factory"]
    t2 = _edge(f, "T2")
    assert t2["points"][1] == [0.4, 1.187]
    t2["points"][1] = [0.5, 1.187]
    record(
        f,
        "edge T2 point 2",
        "E.3",
        "x = 0.4",
        "x = 0.5",
        "The rose is symmetric about y = 0 and T2 mirrors T1, whose matching point is (0.5, -1.187); "
        "0.4 puts a bulge in the petal at node B.",
    )
    for eid, k, y in (("T3", 4, 1.591), ("T4", 7, -1.591)):
        e = _edge(f, eid)
        assert e["points"][k] == [4.5, y], e["points"][k]
        e["points"][k] = [4.5, 1.572 if y > 0 else -1.572]
        record(
            f,
            f"edge {eid} point {k + 1}",
            "E.3",
            f"y = {_fmt(y)}",
            f"y = {_fmt(e['points'][k][1])}",
            "The left petal (T3, T4) mirrors the right one (T9, T12) about x = 8, point for point to "
            "the millimetre except here, where T9/T12 have |y| = 1.572; 1.591 makes the track's "
            "turning zigzag (-1.4°, -6.1°, -0.4° at consecutive points), a 19 mm bump.",
        )

    # --- office ---------------------------------------------------------------------------
    o = maps["office"]
    flipped = "L M N O P Q R S T U V W Y Z A1 A2 A3 A4".split()
    for n in flipped:
        node = _node(o, n)
        assert node["y"] > 0, n
        node["y"] = -node["y"]
    record(
        o,
        "nodes L…W, Y…A4",
        "E.5",
        "y > 0 (e.g. M = (2, 2))",
        "y < 0 (e.g. M = (2, -2))",
        "The control points (E.7) start and end at y < 0 for these nodes, and the primed nodes "
        "(M' = (2, -2.6), ...) hang below them; the node table lost the minus sign.",
    )
    a5 = _node(o, "A5")
    assert (a5["x"], a5["y"]) == (9.0, 1.5)
    a5["y"] = -4.0
    record(
        o,
        "node A5",
        "E.5",
        "(9, 1.5)",
        "(9, -4)",
        "T19 (Q→A5) and T28 (A4→A5) both end at (9, -4); (9, 1.5) repeats node K.",
    )
    j = _node(o, "J")
    assert (j["x"], j["y"]) == (5.286, 1.736)
    j["y"] = 1.763
    record(
        o,
        "node J",
        "E.5",
        "y = 1.736",
        "y = 1.763",
        "T9 (G→J) ends at (5.286, 1.763), 27 mm from the printed node; the node is taken from the "
        "track's end point (transposed digits). T9's printed backward weight 0.8797 is 0.5 × the distance "
        "to the printed J; it is kept as printed.",
    )
    for eid, node, sign in (("T1", "A", 1.0), ("T2", "B", -1.0)):
        e = _edge(o, eid)
        assert e["points"][3] == [0.0401, sign * 0.1994]
        e["points"][3] = [0.4001, sign * 0.1994]
        record(
            o,
            f"edge {eid} point 4",
            "E.7",
            "x = 0.0401",
            "x = 0.4001",
            "x runs 1.0, 0.7989, 0.5991, then 0.0401, then back to 0.191: the track would turn back "
            "113°; 0.4001 continues the even spacing (a dropped digit).",
        )
        nd = _node(o, node)
        assert (nd["x"], nd["y"]) == (0.191, sign * 0.4122)
        nd["y"] = sign * 0.4187
        record(
            o,
            f"node {node}",
            "E.5",
            f"y = {_fmt(sign * 0.4122)}",
            f"y = {_fmt(sign * 0.4187)}",
            f"{eid} ends at (0.191, {_fmt(sign * 0.4187)}), 6.5 mm from the printed node; the node is "
            "taken from the track's end point. Weights are kept as printed (they used 0.4122).",
        )

    # --- piping ---------------------------------------------------------------------------
    p = maps["piping"]
    record(
        p,
        "edge ids",
        "E.10",
        "T1…T8, T8, T9…T24 (T8 twice: FH and EG)",
        "T1…T25 in the order of table E.11 (AD=T1, …, FH=T8, EG=T9, …, SU=T25)",
        "E.10 numbers two trajectories T8; E.11 lists 25 point rows T1…T25 in the same row order.",
    )
    t6 = _edge(p, "T6")
    assert t6["points"][1:3] == [[5.5, 5.134], [5.134, 5.5]]
    t6["points"][1:3] = [[5.866, 5.5], [5.5, 5.866]]
    record(
        p,
        "edge T6 points 2-3",
        "E.11",
        "(5.5, 5.134), (5.134, 5.5)",
        "(5.866, 5.5), (5.5, 5.866)",
        "The quarter circle from G (6, 5) to (5, 6) is printed mirrored (centre (6, 6)), which leaves "
        "G heading west and kinks 75° at (5, 6); centred (5, 5) it leaves G heading north, "
        "continuing T7 (H→G), and meets the straight to D tangentially.",
    )
    t12 = _edge(p, "T12")
    assert t12["points"][3:] == [[0.5, 3.134], [0.866, 3.5], [1.0, 4.0]]
    t12["points"][3:5] = [[0.134, 3.5], [0.5, 3.866]]
    t12["points"] += [[2.0, 4.0], [3.0, 4.0]]
    record(
        p,
        "edge T12 points 4-5",
        "E.11",
        "(0.5, 3.134), (0.866, 3.5)",
        "(0.134, 3.5), (0.5, 3.866)",
        "The quarter circle from (0, 3) to (1, 4) is printed mirrored (centre (0, 4)): a 75° kink at "
        "(0, 3); centred (1, 3) it is tangent to both straights.",
    )
    record(
        p,
        "edge T12 end",
        "E.11",
        "last point (1, 4)",
        "then (2, 4), (3, 4) = F",
        "The table has six point columns and lost the row's tail: the track must end on F = (3, 4); "
        "it runs on straight, as the arc ends heading east.",
    )
    t13 = _edge(p, "T13")
    assert t13["points"][-1] == [3.0, 3.0]
    t13["points"] += [[3.0, 3.5], [3.0, 4.0]]
    record(
        p,
        "edge T13 end",
        "E.11",
        "last point (3, 3)",
        "then (3, 3.5), (3, 4) = F",
        "Six point columns lost the tail: the track must end on F = (3, 4); it runs on straight north, "
        "as the arc ends heading north.",
    )
    t23 = _edge(p, "T23")
    assert t23["points"][-1] == [6.0, 1.0]
    t23["points"] += [[7.0, 1.0]]
    record(
        p,
        "edge T23 end",
        "E.11",
        "last point (6, 1)",
        "then (7, 1) = S",
        "Six point columns lost the tail: the track must end on S = (7, 1).",
    )
    t24 = _edge(p, "T24")
    assert t24["points"][1] == [7.866, 0.5]
    t24["points"][1] = [7.134, 0.5]
    record(
        p,
        "edge T24 point 2",
        "E.11",
        "(7.866, 0.5)",
        "(7.134, 0.5)",
        "The quarter circle from S (7, 1) to (8, 0), centre (8, 1), passes (7.134, 0.5); 7.866 "
        "makes the track turn back 105°.",
    )
    return maps


def dumps(m: dict, header: str) -> str:
    def q(s: str) -> str:  # a JSON string is a valid TOML basic string
        return json.dumps(s, ensure_ascii=False)

    out = [
        header.rstrip(),
        "",
        f"name = {q(m['name'])}",
        f"description = {q(m['description'])}",
        f"source = {q(m['source'])}",
        "",
    ]
    out.append("nodes = [")  # top-level keys must come before the first [[table]]
    for n in m["nodes"]:
        out.append(f"  {{ name = {q(n['name'])}, x = {n['x']!r}, y = {n['y']!r} }},")
    out += ["]", ""]
    for c in m.get("corrections", []):
        out += ["[[corrections]]"] + [f"{k} = {q(c[k])}" for k in ("item", "table", "printed", "used", "why")] + [""]
    for e in m["edges"]:
        pts = ", ".join(f"[{x!r}, {y!r}]" for x, y in e["points"])
        out += [
            "[[edges]]",
            f"id = {q(e['id'])}",
            f"start = {q(e['start'])}",
            f"end = {q(e['end'])}",
            f"forward_weight = {e['forward_weight']!r}",
            f"backward_weight = {e['backward_weight']!r}",
            f"points = [{pts}]",
            "",
        ]
    return "\n".join(out)


HEADER = """# topotrack built-in map "{name}" — generated by tools/make_builtin_maps.py from the thesis'
# annex E; edit the generator, not this file. Units: metres. Weights ψ = d·σ (eq. 3.1–3.3) as printed.
# Every change to the printed tables is listed under [[corrections]]: what the table said, what we
# use, and why. Aid-point tables (E.4, E.8, E.12) are not transcribed: aid points are computed."""

PRINTED_HEADER = """# The thesis' annex E tables for "{name}" AS PRINTED, errors included (test data: the loader
# must refuse this file and name each erratum). Generated by tools/make_builtin_maps.py."""


def _arc(cx: float, cy: float, r: float, a0_deg: float, a1_deg: float, step_deg: float) -> list[list[float]]:
    n = max(1, round(abs(a1_deg - a0_deg) / step_deg))
    out = []
    for k in range(n + 1):
        a = math.radians(a0_deg + (a1_deg - a0_deg) * k / n)
        out.append([round(cx + r * math.cos(a), 12) + 0.0, round(cy + r * math.sin(a), 12) + 0.0])
    return out


def _line(x0: float, y0: float, x1: float, y1: float, step: float) -> list[list[float]]:
    n = max(1, round(math.dist((x0, y0), (x1, y1)) / step))
    return [[round(x0 + (x1 - x0) * k / n, 12) + 0.0, round(y0 + (y1 - y0) * k / n, 12) + 0.0] for k in range(n + 1)]


def _test_edge(eid: str, a: str, b: str, pts: list[list[float]]) -> dict:
    d = math.dist(pts[0], pts[-1])
    return {
        "id": eid,
        "start": a,
        "end": b,
        "forward_weight": 0.0,
        "backward_weight": round(0.5 * d, 12),
        "points": pts,
    }


def test_tracks() -> dict[str, dict]:
    """The thesis' test tracks (section 4.6, annex F.3), as maps: driven start→end, north first."""
    src = "Thesis section 4.6 (Fig. 4.17) and annex F.3 (CDRT block); weights: eq. 3.1 with φ = 0, preferred start→end"
    straight = {
        "name": "straight",
        "source": src,
        "description": "Test track: a 5 m straight (Fig. 4.17a), from S (0, 0) north to E (0, 5)",
        "nodes": [{"name": "S", "x": 0.0, "y": 0.0}, {"name": "E", "x": 0.0, "y": 5.0}],
        "edges": [_test_edge("T1", "S", "E", _line(0, 0, 0, 5, 0.5))],
    }
    curve = {
        "name": "curve",
        "source": src,
        "description": "Test track: a quarter circle of radius 2 m (Fig. 4.17b), from S (0, 0) heading "
        "north, turning right about (2, 0), to E (2, 2); the thesis does not give the angle",
        "nodes": [{"name": "S", "x": 0.0, "y": 0.0}, {"name": "E", "x": 2.0, "y": 2.0}],
        "edges": [_test_edge("T1", "S", "E", _arc(2, 0, 2, 180, 90, 5))],
    }
    nodes = [("P1", 0.0, 0.0), ("P2", 0.0, 1.9), ("P3", 0.1, 2.0), ("P4", 2.0, 2.0), ("P5", 3.0, 3.0), ("P6", 3.0, 5.0)]
    composite = {
        "name": "composite",
        "source": src,
        "description": "Test track of annex F.3: straight 1.9 m north, right turn R = 0.1 m, straight 1.9 m "
        "east, left turn R = 1 m, straight 2 m north (the printed code's second centre, (3, 3), "
        "is not 1 m from (2, 2); the turn is centred (2, 3))",
        "nodes": [{"name": n, "x": x, "y": y} for n, x, y in nodes],
        "edges": [
            _test_edge("T1", "P1", "P2", _line(0, 0, 0, 1.9, 0.5)),
            _test_edge("T2", "P2", "P3", _arc(0.1, 1.9, 0.1, 180, 90, 10)),
            _test_edge("T3", "P3", "P4", _line(0.1, 2, 2, 2, 0.5)),
            _test_edge("T4", "P4", "P5", _arc(2, 3, 1, 270, 360, 10)),
            _test_edge("T5", "P5", "P6", _line(3, 3, 3, 5, 0.5)),
        ],
    }
    return {"straight": straight, "curve": curve, "composite": composite}


def desk() -> dict:
    """A map that fits a 2 m × 1.5 m table (15 cm margins: the robot's body stays on it): a loop with 30 cm
    corners round the edge and a straight across the middle, joined at T-junctions, a station halfway."""

    def edge(eid: str, a: str, b: str, pts: list[list[float]]) -> dict:
        d = round(math.dist(pts[0], pts[-1]), 12)  # eq. 3.1 with φ = 1: ψ = d (φ + ν), ν = 0.5 against
        return {
            "id": eid,
            "start": a,
            "end": b,
            "forward_weight": d,
            "backward_weight": round(1.5 * d, 12),
            "points": pts,
        }

    def join(*parts: list[list[float]]) -> list[list[float]]:
        out = list(parts[0])
        for p in parts[1:]:
            out += p[1:]
        return out

    nodes = [("A", 1.0, 0.15), ("B", 1.85, 0.75), ("C", 1.0, 1.35), ("D", 0.15, 0.75), ("M", 1.0, 0.75)]
    return {
        "name": "desk",
        "description": "A track for a 2 m × 1.5 m table: a loop 1.7 m × 1.2 m with 30 cm corners round the edge "
        "(counter-clockwise preferred) and a straight across the middle (north preferred) through "
        "a station M, joined to the loop at T-junctions A and C; 15 cm margins",
        "source": "topotrack (not the thesis): tools/make_builtin_maps.py; weights: eq. 3.1 with φ = 1",
        "nodes": [{"name": n, "x": x, "y": y} for n, x, y in nodes],
        "edges": [
            edge(
                "T1",
                "A",
                "B",
                join(
                    _line(1.0, 0.15, 1.55, 0.15, 0.1),
                    _arc(1.55, 0.45, 0.3, 270, 360, 10),
                    _line(1.85, 0.45, 1.85, 0.75, 0.1),
                ),
            ),
            edge(
                "T2",
                "B",
                "C",
                join(
                    _line(1.85, 0.75, 1.85, 1.05, 0.1),
                    _arc(1.55, 1.05, 0.3, 0, 90, 10),
                    _line(1.55, 1.35, 1.0, 1.35, 0.1),
                ),
            ),
            edge(
                "T3",
                "C",
                "D",
                join(
                    _line(1.0, 1.35, 0.45, 1.35, 0.1),
                    _arc(0.45, 1.05, 0.3, 90, 180, 10),
                    _line(0.15, 1.05, 0.15, 0.75, 0.1),
                ),
            ),
            edge(
                "T4",
                "D",
                "A",
                join(
                    _line(0.15, 0.75, 0.15, 0.45, 0.1),
                    _arc(0.45, 0.45, 0.3, 180, 270, 10),
                    _line(0.45, 0.15, 1.0, 0.15, 0.1),
                ),
            ),
            edge("T5", "A", "M", _line(1.0, 0.15, 1.0, 0.75, 0.1)),
            edge("T6", "M", "C", _line(1.0, 0.75, 1.0, 1.35, 0.1)),
        ],
    }


DESK_HEADER = """# topotrack built-in map "desk" — generated by tools/make_builtin_maps.py; edit the generator, not
# this file. Units: metres. A track to tape on a 2 m × 1.5 m table (`topotrack map show desk --print`)."""


TEST_HEADER = """# topotrack built-in test track "{name}" — generated by tools/make_builtin_maps.py; edit the
# generator, not this file. Units: metres. Control points sampled from the exact lines and arcs."""


def main(thesis: Path) -> None:
    maps_dir = ROOT / "src" / "topotrack" / "data" / "maps"
    for name, m in test_tracks().items():
        (maps_dir / f"{name}.toml").write_text(dumps(m, TEST_HEADER.format(name=name)), encoding="utf-8")
        print(f"{name}: {len(m['nodes'])} nodes, {len(m['edges'])} edges")
    (maps_dir / "desk.toml").write_text(dumps(desk(), DESK_HEADER), encoding="utf-8")
    printed = printed_maps(thesis)
    fixed = correct(printed)
    raw_dir = ROOT / "tests" / "data" / "printed"
    raw_dir.mkdir(parents=True, exist_ok=True)
    for name in printed:
        (maps_dir / f"{name}.toml").write_text(dumps(fixed[name], HEADER.format(name=name)), encoding="utf-8")
        (raw_dir / f"{name}.toml").write_text(dumps(printed[name], PRINTED_HEADER.format(name=name)), encoding="utf-8")
        print(
            f"{name}: {len(fixed[name]['nodes'])} nodes, {len(fixed[name]['edges'])} edges, "
            f"{len(fixed[name]['corrections'])} corrections"
        )


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else ROOT.parent / "shared" / "seed" / "thesis.txt"))
