"""Experiment 1: the line sensors' calibration ΔM → ΔS (thesis section 4.2, Table 4.1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..execution.perception import TABLE_4_1_DM, TABLE_4_1_DS_M, fit_line_calibration
from .protocol import ReproduceConfig, finding

__all__ = ["exp_calibration"]


def exp_calibration(cfg: ReproduceConfig) -> dict[str, Any]:
    cal = fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM)
    lin = fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM, degree=1)
    res = np.polyval(cal.coefficients, TABLE_4_1_DM) - TABLE_4_1_DS_M
    grid = np.linspace(cal.dm_min, cal.dm_max, 200)
    rows = [{"delta_s_m": float(s), "delta_m": float(d), "fit_m": float(s + r), "residual_m": float(r)}
            for s, d, r in zip(TABLE_4_1_DS_M, TABLE_4_1_DM, res)]
    cv = {str(k): v for k, v in sorted(cal.cv_rms_m.items())}
    return {
        "title": "Line sensor calibration ΔM → ΔS (Table 4.1, Fig. 4.3)",
        "protocol": "Fit ΔS (m) as a polynomial of ΔM = left − right reading to the 21 points of Table 4.1. "
                    "Degree chosen by leave-one-out cross-validation among the degrees whose fit is monotone "
                    "over the measured range (a calibration that is not cannot be inverted between points).",
        "modes": "no simulation",
        "parameters": {"max_degree": 10, "points": len(TABLE_4_1_DM)},
        "results": {"degree": cal.degree, "coefficients": list(cal.coefficients), "rms_residual_m": cal.rms_residual_m,
                    "max_abs_residual_m": float(np.max(np.abs(res))), "cv_rms_m_by_degree": cv,
                    "linear_rms_residual_m": lin.rms_residual_m, "dm_range": [cal.dm_min, cal.dm_max]},
        "findings": [
            finding("ΔS vs ΔM is a smooth, monotone, S-shaped curve over ±10 mm, fitted by a polynomial (Fig. 4.3; "
                     "the degree is not stated)",
                     f"degree {cal.degree} by cross-validation (LOO rms {cal.cv_rms_m[cal.degree] * 1000:.2f} mm); "
                     f"residual rms {cal.rms_residual_m * 1000:.2f} mm, max {np.max(np.abs(res)) * 1000:.2f} mm; a "
                     f"straight line leaves {lin.rms_residual_m * 1000:.2f} mm rms",
                     "yes", "the S shape (flat beyond ±7 mm, where a sensor leaves the line) needs a high degree"),
        ],
        "tables": {"calibration": rows},
        "series": {"ds": TABLE_4_1_DS_M.tolist(), "dm": TABLE_4_1_DM.tolist(), "grid_dm": grid.tolist(),
                   "grid_ds": np.polyval(cal.coefficients, grid).tolist(),
                   "grid_ds_linear": np.polyval(lin.coefficients, grid).tolist(), "residual": res.tolist(),
                   "degree": cal.degree},
    }
