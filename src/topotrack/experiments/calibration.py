"""Experiment 1: the line sensors' calibration ΔM → ΔS (thesis section 4.2, Table 4.1)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..execution.calibration import TABLE_4_1_DM, TABLE_4_1_DS_M, fit_line_calibration
from .protocol import ReproduceConfig, finding
from .verdicts import compare, part, verdict

#: A spreadsheet's polynomial trend line goes up to degree 6 (the thesis' "linha de tendência").
TREND_MAX_DEGREE = 6

__all__ = ["TREND_MAX_DEGREE", "exp_calibration"]


def exp_calibration(cfg: ReproduceConfig) -> dict[str, Any]:
    cal = fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM)
    lin = fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM, degree=1)
    res = np.polyval(cal.coefficients, TABLE_4_1_DM) - TABLE_4_1_DS_M
    grid = np.linspace(cal.dm_min, cal.dm_max, 200)
    rows = [
        {"delta_s_m": float(s), "delta_m": float(d), "fit_m": float(s + r), "residual_m": float(r)}
        for s, d, r in zip(TABLE_4_1_DS_M, TABLE_4_1_DM, res)
    ]
    cv = {str(k): v for k, v in sorted(cal.cv_rms_m.items())}
    trend = {d: fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM, degree=d) for d in range(1, TREND_MAX_DEGREE + 1)}
    trend_fit = {
        str(d): {
            "rms_residual_m": c.rms_residual_m,
            "max_abs_residual_m": float(np.max(np.abs(np.polyval(c.coefficients, TABLE_4_1_DM) - TABLE_4_1_DS_M))),
            "monotone": _monotone(c.coefficients, grid),
        }
        for d, c in trend.items()
    }
    t6 = trend_fit[str(TREND_MAX_DEGREE)]
    return {
        "title": "Line sensor calibration ΔM → ΔS (Table 4.1, Fig. 4.3)",
        "protocol": "Fit ΔS (m) as a polynomial of ΔM = left − right reading to the 21 points of Table 4.1. "
        "Degree chosen by leave-one-out cross-validation among the degrees whose fit is monotone "
        "over the measured range (a calibration that is not cannot be inverted between points). "
        f"The thesis fits a spreadsheet trend line ('linha de tendência', degree ≤ {TREND_MAX_DEGREE}): "
        "each such degree is fitted too.",
        "behaviours": {},
        "modes": "no simulation",
        "parameters": {"max_degree": 10, "points": len(TABLE_4_1_DM), "trend_line_max_degree": TREND_MAX_DEGREE},
        "results": {
            "degree": cal.degree,
            "coefficients": list(cal.coefficients),
            "rms_residual_m": cal.rms_residual_m,
            "max_abs_residual_m": float(np.max(np.abs(res))),
            "cv_rms_m_by_degree": cv,
            "linear_rms_residual_m": lin.rms_residual_m,
            "dm_range": [cal.dm_min, cal.dm_max],
            "trend_line_by_degree": trend_fit,
            "trend_line_coefficients": list(trend[TREND_MAX_DEGREE].coefficients),
        },
        "findings": [
            finding(
                "ΔS vs ΔM is a smooth, monotone, S-shaped curve over ±10 mm, fitted by a polynomial (Fig. 4.3; "
                "the degree is not stated)",
                f"degree {cal.degree} by cross-validation (LOO rms {cal.cv_rms_m[cal.degree] * 1000:.2f} mm); "
                f"residual rms {cal.rms_residual_m * 1000:.2f} mm, max {np.max(np.abs(res)) * 1000:.2f} mm; a "
                f"straight line leaves {lin.rms_residual_m * 1000:.2f} mm rms; the trend line of degree "
                f"{TREND_MAX_DEGREE} leaves {t6['rms_residual_m'] * 1000:.2f} mm rms, max "
                f"{t6['max_abs_residual_m'] * 1000:.2f} mm",
                _shape_verdict(t6),
                "the S shape (flat beyond ±7 mm, where a sensor leaves the line) needs a high degree",
            ),
            _degree_finding(trend_fit),
        ],
        "tables": {"calibration": rows},
        "series": {
            "ds": TABLE_4_1_DS_M.tolist(),
            "dm": TABLE_4_1_DM.tolist(),
            "grid_dm": grid.tolist(),
            "grid_ds": np.polyval(cal.coefficients, grid).tolist(),
            "grid_ds_linear": np.polyval(lin.coefficients, grid).tolist(),
            "grid_ds_trend": np.polyval(trend[TREND_MAX_DEGREE].coefficients, grid).tolist(),
            "trend_degree": TREND_MAX_DEGREE,
            "residual": res.tolist(),
            "degree": cal.degree,
        },
    }


def _degree_finding(trend_fit: dict[str, dict[str, Any]]) -> dict[str, str]:
    """§4.2: a lower degree means less processing — Horner's rule takes d multiplications and d additions per
    reading — at the cost the fit's residual shows."""
    degrees = sorted(int(d) for d in trend_fit)
    ops = {d: 2 * d for d in degrees}
    v = verdict(
        "compare",
        [
            part(
                f"degree {d - 1} takes less processing than {d}",
                compare(ops[d - 1], ops[d]) < 0,
                f"{ops[d - 1]} vs {ops[d]} operations",
            )
            for d in degrees[1:]
        ],
    )
    return finding(
        "reducing the calibration polynomial's degree reduces the processing time (§4.2)",
        "per reading, Horner's rule (d multiplications, d additions) and the fit's rms residual: "
        + ", ".join(
            f"degree {d}: {ops[d]} operations, {trend_fit[str(d)]['rms_residual_m'] * 1000:.2f} mm" for d in degrees
        ),
        v,
        "processing counted in floating-point operations per reading evaluated on line (the ASURO's "
        "ATmega8 has no floating-point unit: each is a software routine); what a lower degree gives up is "
        "the residual beside it. Our kernel and firmware look ΔS up in a table over the integer ΔM the "
        "calibration covers (firmware.tables), built once, so there the degree costs nothing per reading",
    )


def _monotone(coefficients, grid: np.ndarray) -> bool:
    d = np.diff(np.polyval(coefficients, grid))
    return bool(np.all(d <= 0) or np.all(d >= 0))


def _shape_verdict(trend: dict[str, Any]):
    """Monotone data, S-shaped (ΔM saturates at both ends), and a trend line that fits within the table's step."""
    ds, dm = TABLE_4_1_DS_M, TABLE_4_1_DM
    steps = np.diff(dm)
    centre = np.abs(ds) <= 0.003
    slope_c = float(np.ptp(dm[centre]) / np.ptp(ds[centre]))
    slope_ends = [float(np.ptp(dm[sel]) / np.ptp(ds[sel])) for sel in (ds >= 0.007, ds <= -0.007)]
    step_m = float(np.min(np.abs(np.diff(ds))))
    return verdict(
        "shape",
        [
            part("monotone", bool(np.all(steps < 0) or np.all(steps > 0)), "ΔM changes one way over the 21 points"),
            part(
                "S-shaped",
                max(slope_ends) < 0.5 * slope_c,
                f"|dΔM/dΔS| {slope_c / 1000:.1f}/mm within ±3 mm, {max(slope_ends) / 1000:.1f}/mm beyond ±7 mm",
            ),
            part(
                f"a trend line of degree ≤ {TREND_MAX_DEGREE} fits it",
                trend["monotone"] and trend["max_abs_residual_m"] <= step_m,
                f"monotone, max residual {trend['max_abs_residual_m'] * 1000:.2f} mm vs the table's "
                f"{step_m * 1000:g} mm step",
            ),
        ],
    )
