"""Table 4.5 (= annex E's Table E.4): the factory's aid points beside M, point by point against ours.

Each printed point PAUX_XY(k) lies on trajectory XY (our edge between X and Y) 1 cm from M. Three
rules could have made them: 1 cm along the painted track (ours), 1 cm along the chord from M to the
edge's far node, or 1 cm towards the edge's next control point. Each printed point is compared with
each rule as printed and under the misprints a hand-copied table invites — the sizes of the x and y
offsets from M exchanged (each keeping its sign), a zero dropped after the decimal point (8,046 for
8,0046) — and a reading counts only when it brings the point within :data:`MATCH_M` of the rule
(the tables' last printed digit); the readings are named, never fitted.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..maps.io import load_map
from ..maps.track import track_network
from ..missions import tour_route
from ..planning.waypoints import route_waypoints
from .protocol import finding
from .verdicts import not_compared

__all__ = ["TABLE_4_5", "MATCH_M", "PASSES", "table_rows", "table_finding", "exp_aid_table"]

#: Table 4.5 as printed: label → (our edge, x [m], y [m]); M = (8, 0).
TABLE_4_5 = {
    "CM(2)": ("T3", 7.9956, 0.00902),
    "MA(1)": ("T4", 7.9956, -0.0089),
    "DM(2)": ("T8", 7.994, 0.00803),
    "MF(1)": ("T5", 8.006, 0.00795),
    "LM(2)": ("T16", 7.9918, -0.0058),
    "MJ(1)": ("T13", 8.0081, -0.0058),
    "IM(2)": ("T12", 8.046, -0.0089),
    "MG(2)": ("T9", 8.0043, 0.009),
}

#: A printed point reproduces a rule's point within this [m] (half a unit of the 4th printed decimal, and some).
MATCH_M = 0.0003

#: The aid points' distance from M in the table [m].
TABLE_TAU_M = 0.01

#: The tour's four passes through M (Fig. 4.12d).
PASSES = (("C", "M", "J"), ("L", "M", "G"), ("I", "M", "D"), ("F", "M", "A"))


def _dropped_zero(v: float, centre: float) -> float:
    """The value with a zero put back after the decimal point (8,046 → 8,0046; 0,046 → 0,0046)."""
    return centre + (v - centre) / 10.0


def _readings(x: float, y: float, cx: float, cy: float) -> dict[str, tuple[float, float]]:
    """The printed point and its misprint readings: a zero put back in an offset over 3 cm (every point
    is 1 cm from M), then the offsets' magnitudes exchanged between x and y (each keeps its sign)."""
    out = {"as printed": (x, y)}
    if abs(x - cx) > 3 * TABLE_TAU_M:
        out["a zero dropped in x"] = (_dropped_zero(x, cx), y)
    if abs(y - cy) > 3 * TABLE_TAU_M:
        out["a zero dropped in y"] = (x, _dropped_zero(y, cy))
    for name, (a, b) in list(out.items()):
        dx, dy = a - cx, b - cy
        swapped = (cx + math.copysign(abs(dy), dx), cy + math.copysign(abs(dx), dy))
        out["offset magnitudes swapped" if name == "as printed" else f"{name}, offset magnitudes swapped"] = swapped
    return out


def _rule_points(m, net, eid: str, centre: np.ndarray) -> dict[str, np.ndarray]:
    e = m.edge(eid)
    pts = np.asarray(e.points, dtype=float)
    at_end = e.end == "M"
    far, nxt = (pts[0], pts[-2]) if at_end else (pts[-1], pts[1])
    track = net[eid]
    s = track.length_m - TABLE_TAU_M if at_end else TABLE_TAU_M

    def toward(p):
        u = p - centre
        return centre + TABLE_TAU_M * u / math.hypot(*u)

    return {"track": np.array(track.point_at(s)), "chord": toward(far), "control point": toward(nxt)}


def table_rows() -> list[dict[str, Any]]:
    """One row per printed point and rule: the rule's point, the difference, and the reading that matches."""
    m = load_map("factory")
    net = track_network(m)
    centre = np.asarray(m.node("M").xy, dtype=float)
    rows = []
    for label, (eid, x, y) in TABLE_4_5.items():
        for rule, p in _rule_points(m, net, eid, centre).items():
            got = {k: math.hypot(a - p[0], b - p[1]) for k, (a, b) in _readings(x, y, *centre).items()}
            reading = min(got, key=got.get)
            rows.append(
                {
                    "point": label,
                    "edge": eid,
                    "rule": rule,
                    "table_x_m": x,
                    "table_y_m": y,
                    "rule_x_m": float(p[0]),
                    "rule_y_m": float(p[1]),
                    "dx_m": x - float(p[0]),
                    "dy_m": y - float(p[1]),
                    "printed_difference_m": got["as printed"],
                    "reading": reading if got[reading] <= MATCH_M else "none",
                    "reading_difference_m": got[reading],
                }
            )
    return rows


def _pass_angles() -> dict[str, dict[str, float]]:
    """Each pass's turn at M [deg], between the chords and between the painted track's tangents."""
    m = load_map("factory")
    out = {}
    for a, b, c in PASSES:
        route = tour_route(m, (a, b, c))
        chord, tangent = (
            abs(next(t for t, n in zip(w.turn_deg, w.node) if n == "M"))
            for w in (route_waypoints(m, route, precision=p, corners="none") for p in ("low", "high"))
        )
        out[f"{a}–{b}–{c}"] = {"chords_deg": chord, "tangents_deg": tangent}
    return out


def table_finding(rows: list[dict[str, Any]]) -> tuple[dict[str, str], dict[str, Any]]:
    """The finding and its results: which rule reproduces Table 4.5, point by point."""
    by_rule: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_rule.setdefault(r["rule"], []).append(r)
    matched = {rule: sum(r["reading"] != "none" for r in rs) for rule, rs in by_rule.items()}
    printed = {rule: sum(r["reading"] == "as printed" for r in rs) for rule, rs in by_rule.items()}
    best = max(matched, key=lambda k: (matched[k], printed[k]))
    angles = _pass_angles()
    over = {
        k: [n for n, v in (("chords", a["chords_deg"]), ("tangents", a["tangents_deg"])) if v > 45.0]
        for k, a in angles.items()
    }
    detail = "; ".join(
        f"{r['point']} ({r['table_x_m']:g}, {r['table_y_m']:g}) vs ({r['rule_x_m']:.5f}, "
        f"{r['rule_y_m']:.5f}): {r['printed_difference_m'] * 1000:.2f} mm as printed"
        + ("" if r["reading"] == "as printed" else ", ")
        + (
            ""
            if r["reading"] == "as printed"
            else f"{r['reading_difference_m'] * 1000:.2f} mm with {r['reading']}"
            if r["reading"] != "none"
            else "no reading within the tolerance"
        )
        for r in by_rule[best]
    )
    text = (
        f"1 cm from M by each rule, printed points reproduced within {MATCH_M * 1000:g} mm (as printed or under a "
        "named misprint): "
        + ", ".join(f"{rule} {matched[rule]}/{len(TABLE_4_5)} ({printed[rule]} as printed)" for rule in by_rule)
        + f". Point by point against the {best} rule: {detail}. The tour's passes through M turn by (chords / "
        "tangents) " + ", ".join(f"{k} {a['chords_deg']:.1f}° / {a['tangents_deg']:.1f}°" for k, a in angles.items())
    )
    m = load_map("factory")
    labels = [
        f"{k} should read {k[:-3]}({1 if m.edge(eid).start == 'M' else 2})"
        for k, (eid, _, _) in TABLE_4_5.items()
        if int(k[-2]) != (1 if m.edge(eid).start == "M" else 2)
    ]
    why = (
        f"the {best} rule reproduces {matched[best]} of the {len(TABLE_4_5)} points; the misprints are "
        "named above (offset magnitudes swapped: the sizes of the table's x and y differences from M exchanged, "
        "each keeping its sign; a zero dropped after the decimal point). The "
        "table lists aid points at all four passes through M, while over 45° are: "
        + ", ".join(f"{k} by {' and '.join(v) or 'no measure'}" for k, v in over.items())
        + " — so no angle measure reproduces the 45° rule's choice: the thesis put aid points at every pass "
        "through M"
        + (
            f". By the table's own numbering (1: the trajectory's first point, 2: its last), {', '.join(labels)}"
            if labels
            else ""
        )
    )
    return (
        finding(
            "Table 4.5 (= E.4): the factory's aid points PAUX beside M, 1 cm along each trajectory, at "
            "connections over 45° (§4.3): which rule reproduces them?",
            text,
            not_compared("a question of method, answered point by point"),
            why,
        ),
        {"rows": rows, "matched": matched, "as_printed": printed, "best_rule": best, "pass_angles": angles},
    )


def exp_aid_table(cfg) -> dict[str, Any]:
    """The experiment: Table 4.5 against the three rules (no simulation; ``cfg`` is not needed)."""
    f, res = table_finding(table_rows())
    return {
        "title": "Table 4.5: the factory's aid points, point by point",
        "protocol": f"Each of Table 4.5's eight aid points beside M against the point {TABLE_TAU_M * 100:g} cm from M "
        "by three rules (along the painted track, along the chord to the edge's far node, towards the "
        "edge's next control point), as printed and under named misprints (offset magnitudes swapped, a "
        f"zero dropped), matched within {MATCH_M * 1000:g} mm; and the turn of each of the tour's four "
        "passes through M between the chords and between the track's tangents.",
        "behaviours": {},
        "modes": "no simulation",
        "parameters": {"tau_m": TABLE_TAU_M, "match_m": MATCH_M, "passes": ["–".join(p) for p in PASSES]},
        "results": {k: v for k, v in res.items() if k != "rows"},
        "findings": [f],
        "tables": {"aid_table": res["rows"]},
    }
