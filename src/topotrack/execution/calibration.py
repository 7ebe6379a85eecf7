"""Perceptual schemas: the line sensor's calibration ΔM → ΔS (thesis section 4.2, Table 4.1).

The thesis moved the robot across a 2 cm line in 1 mm steps and noted ΔM = left − right
phototransistor reading (Table 4.1). Its sign convention: ΔS > 0 when the robot's centre line
is to the LEFT of the line's centre (and then ΔM > 0: the right sensor is over the dark line).
The line-following law (eq. 3.15) uses the opposite sign — the line's offset from the robot,
left positive, as the CDRT block computes it (annex F.3) — so the controller negates this ΔS.

>>> cal = default_calibration()
>>> cal.degree, round(cal.rms_residual_m * 1000, 3), round(cal.offset_m(0.0) * 1000, 2)
(9, 0.155, 0.07)
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..robot import LineCalibration

__all__ = [
    "TABLE_4_1_DS_M",
    "TABLE_4_1_DM",
    "LineCalibration",
    "fit_line_calibration",
    "default_calibration",
    "MAX_POINTS",
]

#: the most measurements a calibration takes (the leave-one-out choice of degree costs n fits per degree)
MAX_POINTS = 2000

#: Table 4.1: ΔS [m] from +10 mm to −10 mm, and ΔM (left − right reading) at each.
TABLE_4_1_DS_M = np.arange(10, -11, -1) * 1e-3
TABLE_4_1_DM = np.array(
    [49, 48, 47, 44, 37, 35, 27, 19, 7.2, 3.7, 1, -5, -8, -14, -19, -26, -34, -39, -41, -42, -43], dtype=float
)


def fit_line_calibration(
    ds_m: np.ndarray, dm: np.ndarray, degree: int | None = None, max_degree: int = 10
) -> LineCalibration:
    """Fit ΔS as a polynomial of ΔM; with ``degree=None`` choose it by leave-one-out cross-validation.

    Only degrees whose fit is monotone over the measured ΔM range are candidates (a calibration
    that is not cannot be trusted between its points).

    Raises:
        ValueError: fewer points than the degree needs, more than ``MAX_POINTS``, non-finite values,
            measurements that do not vary, or a fit that is not monotone (it could not be inverted).
    """
    ds_m = np.asarray(ds_m, dtype=float)
    dm = np.asarray(dm, dtype=float)
    if ds_m.shape != dm.shape or ds_m.ndim != 1:
        raise ValueError(f"ΔS and ΔM must be two columns of equal length [got {ds_m.shape} and {dm.shape}]")
    if not (np.all(np.isfinite(ds_m)) and np.all(np.isfinite(dm))):
        raise ValueError("calibration values must be finite")
    n = len(dm)
    if n > MAX_POINTS:
        raise ValueError(
            f"a calibration takes at most {MAX_POINTS} points [got {n}]; Table 4.1 has 21, and the "
            "leave-one-out choice of degree costs n fits per degree"
        )
    distinct = len(np.unique(dm))
    if distinct < 3 or len(np.unique(ds_m)) < 2:
        raise ValueError(f"ΔM and ΔS must vary over the measurements [got {distinct} distinct ΔM value(s)]")
    top = min(max_degree, n - 2, distinct - 1)
    if degree is not None and not 1 <= degree <= n - 1:
        raise ValueError(f"degree {degree} needs at least {degree + 1} points [got {n}]")
    if degree is None and top < 1:
        raise ValueError(f"a calibration needs at least 3 points [got {n}]")
    scale = max(1.0, float(np.max(np.abs(dm))))
    cv: dict[int, float] = {}
    for d in range(1, top + 1) if degree is None else [degree]:
        if degree is not None:
            break
        err = []
        for k in range(n):
            keep = np.arange(n) != k
            c = np.polyfit(dm[keep] / scale, ds_m[keep], d)
            err.append(np.polyval(c, dm[k] / scale) - ds_m[k])
        cv[d] = float(np.sqrt(np.mean(np.square(err))))
    grid = np.linspace(dm.min(), dm.max(), 512) / scale

    def monotone(d: int) -> bool:
        dy = np.diff(np.polyval(np.polyfit(dm / scale, ds_m, d), grid))
        return bool(np.all(dy > 0) or np.all(dy < 0))

    candidates = [d for d in cv if monotone(d)]
    chosen = degree if degree is not None else min(candidates, key=cv.get) if candidates else 0
    if not chosen or not monotone(chosen):
        what = f"the fit of degree {chosen} is not" if chosen else f"no fit of degree 1 to {top} is"
        raise ValueError(
            f"{what} monotone over the measured ΔM [{dm.min():g}, {dm.max():g}]: a calibration must "
            "give one ΔS per ΔM; check the measurements (out of order, zig-zag) or the degree"
        )
    c_scaled = np.polyfit(dm / scale, ds_m, chosen)
    coeffs = c_scaled / scale ** np.arange(chosen, -1, -1)
    res = np.polyval(coeffs, dm) - ds_m
    return LineCalibration(
        tuple(float(v) for v in coeffs), chosen, float(dm.min()), float(dm.max()), float(np.sqrt(np.mean(res**2))), cv
    )


@lru_cache(maxsize=1)
def default_calibration() -> LineCalibration:
    """The calibration fitted to the thesis' Table 4.1 (degree by cross-validation)."""
    return fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM)
