"""Experiments 4: transport (few points, planned route) on the three maps (thesis Fig. 4.10–4.12), judged
from the runs of :mod:`.drives`.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from ..execution.weights import TABLE_4_6
from .drives import (
    TABLE_TAU_M,
    TRANSPORT_CASES,
    aid_taus,
    controller_behaviours,
    dead_band_m_s,
    outcomes_text,
    realistic_text,
    tau_suffix,
    transport_like,
)
from .protocol import (
    MODES_TEXT,
    ReproduceConfig,
    finding,
    realistic_config,
)
from .stats import mm, pct
from .verdicts import ON_LINE_M, not_compared, part, verdict

__all__ = ["exp_transport"]


def exp_transport(cfg: ReproduceConfig) -> dict[str, Any]:
    r = transport_like(cfg, inspection=False)
    out = r["results"]
    taus = aid_taus()
    counts = ", ".join(f"{k.split('/')[1]} {v['high']['points']} ({v['thesis_points']})" for k, v in out.items())
    findings = [
        finding(
            "points used per route (thesis count in brackets)",
            "high precision: " + counts,
            not_compared("the thesis does not say how it chose its points"),
            "ours are every control point of the edges",
        )
    ]
    for tau in taus:
        findings += _transport_findings(out, tau)
    findings.append(_count_finding(out))
    return {
        "title": "Transport: few points on a planned route (Fig. 4.10–4.12)",
        "protocol": "Plan the route (Dijkstra, default tie-break), take its nodes (low precision) or its edges' "
        "control points (high), with aid points where the turn exceeds 45°, at the tables' "
        f"{TABLE_TAU_M * 100:g} cm from the node and at the text's τ = l, plan one arc per point and "
        "drive it: office M'→B and J→A5, piping L→C and I→T, factory B→K, B→H, B→E and the tour "
        "B–C–M–J–K–L–M–G–H–I–M–D–E–F–M–A–B.",
        "modes": MODES_TEXT["idealised"] + " — open loop, as in section 4.5 (figures); " + realistic_text(r),
        "behaviours": controller_behaviours(),
        "parameters": {
            "cases": [list(c) for c in TRANSPORT_CASES],
            "corners": "aid-points",
            "tau": "l",
            "aid_tau_m": list(taus),
            "max_turn_deg": 45.0,
            "realistic_faults": "light",
        },
        "results": out,
        "findings": findings,
        "tables": {"transport": r["rows"]},
        "series": r["series"],
    }


def _transport_findings(out: dict[str, Any], tau: float) -> list[dict[str, str]]:
    hi, lo = "high" + tau_suffix(tau), "low" + tau_suffix(tau)
    hi_ideal = {k.split("/")[1]: v[hi]["idealised"]["max_error_m"] for k, v in out.items()}
    lo_ideal = [v[lo]["idealised"]["max_error_m"] for v in out.values()]
    hi_real = {k.split("/")[1]: v[hi]["realistic"] for k, v in out.items()}
    hi_ours = {k.split("/")[1]: v[hi]["missions"] for k, v in out.items()}
    events: Counter[str] = Counter()
    for h in hi_real.values():
        events.update(h["events"])
    slow = sum(v[hi]["arcs_under_dead_band"] for v in out.values())
    radii = [v[hi]["tightest_slow_arc_m"] for v in out.values() if v[hi]["tightest_slow_arc_m"] is not None]
    label = f"aid points {tau * 100:g} cm from the node" + (" (the tables)" if tau == TABLE_TAU_M else " (τ = l)")
    v = verdict("on-line", [part(k, e <= ON_LINE_M, mm(e)) for k, e in hi_ideal.items()])
    n_ok = sum(e <= ON_LINE_M for e in hi_ideal.values())
    return [
        finding(
            f"despite few points, the planned trajectory is precise enough to follow the line (open loop) — {label}",
            f"idealised, high precision: {n_ok}/{len(hi_ideal)} routes within {ON_LINE_M * 1000:g} mm (max error "
            f"{mm(min(hi_ideal.values()))}–{mm(max(hi_ideal.values()))}); low precision (nodes only): "
            f"{mm(min(lo_ideal))}–{mm(max(lo_ideal))}",
            v,
            ""
            if v.agree == "yes"
            else "one arc per point ends at heading θ + 2φ: a heading error e at one point becomes −e at the next "
            "(exactly so on a circle), it never decays, so on a curve the heading swings about each chord (median "
            "|γ| per arc "
            + ", ".join(f"{x[hi]['arc_turn_deg']['median']:.0f}°" for x in out.values())
            + ") and each arc bulges off the line by centimetres"
            + ("; aid points at τ = l cut every corner by construction" if tau > TABLE_TAU_M else ""),
        ),
        finding(
            f"(realistic, the thesis' controller) the same few points with the hybrid controller — {label}",
            f"reached the goal in {pct(np.mean([h['reached'] for h in hi_real.values()]))} of route × seed runs; "
            + ", ".join(f"{k} {pct(h['reached'])}" for k, h in hi_real.items()),
            not_compared("the thesis ran its transports in simulation as planned, not with our robot"),
            outcomes_text(hi_real)
            + ". "
            + (
                f"{slow} arcs of these plans command a wheel under the motors' {dead_band_m_s():g} m/s dead band "
                f"(the tightest R = {min(radii) * 100:.1f} cm, between the two aid points of a corner), where the "
                "robot can stall. "
                if slow and events.get("stalled")
                else ""
            )
            + (
                "The zig-zag of the sparse one-arc plan swings the sensors off the line for longer than the "
                f"{realistic_config().controller.lost_after_s:g} s that count as lost, and this controller does "
                f"not search for it; P_line = {TABLE_4_6.free.line:g} cannot pull the robot back in time"
                if events.get("lost")
                else ""
            ),
        ),
        finding(
            "(ours) the same runs with topotrack's missions "
            f"({', '.join(controller_behaviours()['missions'])}) — {label}",
            f"reached the goal in {pct(np.mean([h['reached'] for h in hi_ours.values()]))} of route × seed runs "
            f"(the thesis' controller: {pct(np.mean([h['reached'] for h in hi_real.values()]))}); "
            + ", ".join(f"{k} {pct(h['reached'])}" for k, h in hi_ours.items()),
            not_compared("our behaviours, beyond the thesis"),
            outcomes_text(hi_ours),
        ),
    ]


def _count_finding(out: dict[str, Any]) -> dict[str, str]:
    """The precision claim again, at the thesis' own point counts (15, 20, 30, 21, 12, 14, 12, 53)."""
    c = {k.split("/")[1]: v["thesis-count"] for k, v in out.items()}
    hi = {k.split("/")[1]: v["high"]["idealised"]["max_error_m"] for k, v in out.items()}
    v = verdict(
        "on-line",
        [
            part(
                f"{k} at {x['points']} points",
                x["idealised"]["max_error_m"] <= ON_LINE_M,
                mm(x["idealised"]["max_error_m"]),
            )
            for k, x in c.items()
        ],
    )
    return finding(
        "the transports at the thesis' own point counts: precise enough to follow the line (open loop)",
        "idealised max error at the thesis' count (nodes, aid points at τ = l over 45°, the rest spread "
        "by length; ours with every control point in brackets): "
        + ", ".join(
            f"{k} {x['points']} pts {mm(x['idealised']['max_error_m'])} ({mm(hi[k])})"
            + (
                ""
                if x["points"] == x["points_asked"]
                else f" [asked {x['points_asked']}: fewer than the nodes and aid points]"
            )
            for k, x in c.items()
        ),
        v,
        ""
        if v.agree == "yes"
        else "the thesis does not say where its points were (spread by length "
        "here); the error at its count ÷ ours: "
        + ", ".join(f"{k} {x['idealised']['max_error_m'] / hi[k]:.2f}" for k, x in c.items())
        + " — the aid points at τ = l cut the corners whatever the count",
    )
