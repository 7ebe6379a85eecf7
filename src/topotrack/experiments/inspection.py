"""Experiments 4: inspection (dense points) on the transport routes of the three maps (thesis
Fig. 4.13–4.15), driven by the transport experiment's runner (:func:`.transport.transport_like`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..maps.io import load_map
from ..maps.track import TrackPath
from ..planning.waypoints import route_waypoints
from .drives import (
    INSPECTION_SPACING_M,
    aid_taus,
    controller_behaviours,
    ideal_run,
    outcomes_text,
    realistic_text,
    route_of,
    transport_like,
)
from .protocol import MODES_TEXT, ReproduceConfig, finding
from .stats import mm, pct
from .verdicts import ON_LINE_M, SEED_SHARE, compare, not_compared, part, verdict

__all__ = ["exp_inspection"]


def exp_inspection(cfg: ReproduceConfig) -> dict[str, Any]:
    r = transport_like(cfg, inspection=True)
    out = r["results"]
    ideal = [v["dense"]["idealised"]["max_error_m"] for v in out.values()]
    real = [v["dense"]["realistic"] for v in out.values()]
    on = np.mean([h["on_track"] for h in real])
    counts = ", ".join(f"{k} {v['dense']['points']}" for k, v in out.items())
    return {
        "title": "Inspection: dense points (Fig. 4.13–4.15)",
        "protocol": f"The transport routes driven on dense points every {INSPECTION_SPACING_M * 100:.2f} cm along "
        "the track (the spacing that puts the factory tour in the thesis' 3100 points), turning in "
        "place at kinks of the painted track over 5°.",
        "modes": MODES_TEXT["idealised"] + " — open loop (figures); " + realistic_text(r),
        "behaviours": controller_behaviours(),
        "parameters": {
            "spacing_m": INSPECTION_SPACING_M,
            "corners": "rotate",
            "max_turn_deg": 5.0,
            "realistic_faults": "light",
        },
        "results": out,
        "findings": [
            finding(
                "inspection used about 1700 / 1200 / 3100 points (office / piping / factory)",
                counts,
                not_compared("the thesis' inspection tours are not given"),
                "we drive the transport routes densely",
            ),
            finding(
                "with dense points the robot follows the track with minimal deviation",
                f"idealised max error {mm(min(ideal))}–{mm(max(ideal))}; realistic: on track in "
                f"{pct(on)} of route × seed runs, median max error "
                + ", ".join(f"{k.split('/')[1]} {mm(h['max_error_m']['median'])}" for k, h in zip(out, real)),
                verdict(
                    "on-line",
                    [part(f"{k.split('/')[1]} idealised", e <= ON_LINE_M, mm(e)) for k, e in zip(out, ideal)]
                    + [
                        part(f"{k.split('/')[1]} realistic", h["on_track"] >= SEED_SHARE, pct(h["on_track"]))
                        for k, h in zip(out, real)
                    ],
                ),
            ),
            finding(
                f"(ours) the same runs with topotrack's missions ({', '.join(controller_behaviours()['missions'])})",
                "on track in "
                + ", ".join(f"{k.split('/')[1]} {pct(v['dense']['missions']['on_track'])}" for k, v in out.items())
                + f" (the thesis' controller: {pct(on)} over all)",
                not_compared("our behaviours, beyond the thesis"),
                outcomes_text({k: v["dense"]["missions"] for k, v in out.items()}),
            ),
            _slower_finding(cfg, out),
        ],
        "tables": {"inspection": r["rows"]},
        "series": r["series"],
    }


def _slower_finding(cfg: ReproduceConfig, out: dict[str, Any]) -> dict[str, str]:
    """§4.5: inspection's many points 'increase the execution time of the path' — against the transport's
    high-precision points at τ = l on the same route (idealised, noise-free: the compare rule)."""
    kw = dict(precision="high", corners="aid-points", max_turn_deg=45.0, tau_m=aid_taus()[-1])
    times = {}
    for key, rec in out.items():
        m = load_map(key.split("/")[0])
        route = route_of(m, *rec["ends"])
        ideal, _ = ideal_run(
            m, route, TrackPath.from_route(m, route), route_waypoints(m, route, **kw), cfg.seeds[0], record=None
        )
        times[key.split("/")[1]] = (rec["dense"]["idealised"]["time_s"], float(ideal.time_s[0]))
    v = verdict(
        "compare",
        [
            part(f"{k} slower", compare(d, t) > 0, f"{d:.1f} s dense vs {t:.1f} s transport")
            for k, (d, t) in times.items()
        ],
    )
    return finding(
        "inspection's dense points increase the execution time of the path (§4.5, 'aumentando o tempo "
        "de execução do percurso')",
        "idealised drive time, dense vs the transport's high-precision points (τ = l): "
        + ", ".join(f"{k} {d:.1f} / {t:.1f} s" for k, (d, t) in times.items()),
        v,
        ""
        if v.agree == "yes"
        else "dense time ÷ transport time: "
        + ", ".join(f"{k} {d / t:.2f}" for k, (d, t) in times.items())
        + " — the same track at the same speed law, so the dense runs are not slower (the thesis gives "
        "no times)",
    )
