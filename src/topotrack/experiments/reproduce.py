"""The thesis' experiments (chapter 4 and annex G), rerun with many seeds: the registry.

Each experiment is one module (``calibration``, ``aid_points``, ``table_4_5``, ``routes``,
``transport``, ``gain_sweep``, ``weight_sweep``, ``rose`` with ``rose_paths``, ``sensitivity``, and
beyond the thesis ``line_laws``, ``tours`` and ``fleet_flow``) over the shared ``protocol``,
``stats``, ``sweeps`` and ``verdicts``;
each is a function of a :class:`ReproduceConfig` returning a plain dict:

- ``title``, ``protocol`` (what was run, in words), ``modes`` (which simulation mode each part uses),
- ``behaviours``: for each mode, our behaviours beyond the thesis' controller that were on
  (:func:`~topotrack.experiments.protocol.behaviours`; empty for the modes that stand for the thesis),
- ``parameters`` (everything chosen, for ``results.json``),
- ``results`` (the numbers, JSON-ready),
- ``findings``: rows of the report's table — ``thesis`` (what the thesis found), ``measured``
  (what we measured, with spread), ``agree`` (``yes`` / ``partly`` / ``no`` / ``n/a``), ``rule`` and
  ``rule_summary`` (the criterion that decided it, :mod:`~topotrack.experiments.verdicts`) and
  ``why`` (the likely reason where we disagree),
- ``tables``: CSV name → list of flat rows (one CSV per sweep),
- ``series``: arrays for the figures only (not written to JSON).

Two simulation modes (:func:`~topotrack.experiments.protocol.idealised_config` and
:func:`~topotrack.experiments.protocol.realistic_config`):

- **idealised** — the thesis' Simulink setup: kinematic robot (the wheels do what is commanded),
  plan driven by time, follow-line fed the true distance at the wheel axle (CDRT block);
- **realistic** — ours: PMDC motors with the firmware's PI loop and dead band, odometry
  schedule, follow-line fed by the two phototransistors through the Table 4.1 calibration,
  the robot stops and alerts when it loses the line.

Every sweep is one batched simulation (all gains or weight pairs × faults × seeds of a track at
once). Metrics: eq. 4.1 "quadratic error" Δx = sqrt(Σe²/(n(n−1))) over every 1 ms step, the
maximum lateral error of the axle, and "left the track" = max error > 0.01 m (the thesis' rule).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from .aid_points import exp_aid_points
from .calibration import exp_calibration
from .fleet_flow import exp_fleet_flow
from .gain_sweep import exp_gain_sweep
from .inspection import exp_inspection
from .line_laws import exp_line_laws
from .protocol import FACTORY_TOUR, LEFT_TRACK_M, ReproduceConfig, config_dict
from .rose import exp_rose
from .routes import exp_routes
from .sensitivity import exp_sensitivity
from .table_4_5 import exp_aid_table
from .tours import exp_tours
from .transport import exp_transport
from .weight_sweep import exp_weight_sweep

__all__ = ["ReproduceConfig", "EXPERIMENTS", "run_experiment", "config_dict", "LEFT_TRACK_M", "FACTORY_TOUR"]


#: name → function, in report order.
EXPERIMENTS: dict[str, Callable[[ReproduceConfig], dict[str, Any]]] = {
    "calibration": exp_calibration,
    "aid-points": exp_aid_points,
    "aid-table": exp_aid_table,
    "routes": exp_routes,
    "transport": exp_transport,
    "inspection": exp_inspection,
    "gain-sweep": exp_gain_sweep,
    "weight-sweep": exp_weight_sweep,
    "rose": exp_rose,
    "sensitivity": exp_sensitivity,
    "line-laws": exp_line_laws,
    "tours": exp_tours,
    "fleet-flow": exp_fleet_flow,
}


def run_experiment(name: str, cfg: ReproduceConfig) -> dict[str, Any]:
    """Run one experiment; adds ``name`` and ``wall_s``."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; choose from {', '.join(EXPERIMENTS)}")
    t0 = time.perf_counter()
    r = EXPERIMENTS[name](cfg)
    r["name"] = name
    r["wall_s"] = time.perf_counter() - t0
    return r
