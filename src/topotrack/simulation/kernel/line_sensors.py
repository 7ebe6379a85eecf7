"""The two line-follower phototransistors: what they read over the painted line and the node marks.

Each sensor sees a Gaussian spot (σ from the profile, fitted to Table 4.1) on the floor; its
reading is the floor's brightness less the contrast times the fraction of the spot on the dark
stripe — the 2 cm line, or a grey node mark (a fraction of the line's contrast) — plus noise,
rounded and clipped to the 8-bit range 0…255 (0 = dark). The sensors sit ``sensor_lead_m``
ahead of the wheel axle and ``sensor_half_spacing_m`` either side of the robot's centre line, so
the offset they see includes the heading.
"""

from __future__ import annotations

import functools
import math
from collections import namedtuple

import numpy as np
from numba import njit

from .geometry import seg_dist2
from .rng import normal

__all__ = [
    "LineSensorParams",
    "params",
    "coverage_table",
    "coverage",
    "sensor_point",
    "lateral_half_spacing",
    "past_ends",
    "darkness",
    "with_junction",
    "readings",
    "floor_seen",
    "COVERAGE_PER_UNIT",
]

LineSensorParams = namedtuple(
    "LineSensorParams",
    [
        "lead_m",
        "half_spacing_m",
        "floor_left",
        "floor_right",
        "contrast_left",
        "contrast_right",
        "mark_ratio",
        "noise_std",
        "floor_seen_left",
        "floor_seen_right",
        "coverage_p0_m",
        "coverage_points_per_m",
    ],
)


@njit(cache=True)
def params(p):
    """The line sensors' fields of the shared record ``p`` (``layout.SHARED``)."""
    return LineSensorParams(
        p["sensor_lead_m"],
        p["sensor_half_spacing_m"],
        p["floor_left"],
        p["floor_right"],
        p["contrast_left"],
        p["contrast_right"],
        p["mark_contrast_ratio"],
        p["reading_noise_std"],
        p["floor_left"] - p["floor_fraction"] * p["contrast_left"],
        p["floor_right"] - p["floor_fraction"] * p["contrast_right"],
        p["coverage_p0_m"],
        p["coverage_points_per_m"],
    )


#: coverage-table points per unit of p / (σ √2): cubic Hermite interpolation then errs by < 2e-9
#: (tested), which moves a sensor reading (≈ 50 units of contrast) by < 1e-7 of a unit
COVERAGE_PER_UNIT = 64


@functools.lru_cache(maxsize=32)
def coverage_table(
    line_half_width_m: float, mark_half_width_m: float, sigma_m: float
) -> tuple[np.ndarray, float, float]:
    """The fraction of a Gaussian sensor spot (σ = ``sigma_m``) on the line and on a node mark, by
    the spot's lateral position p [m] from the stripe's centre, tabulated for the kernel.

    Coverage is ½ (erf((w − p)/(σ√2)) − erf((−w − p)/(σ√2))) for a stripe of half width w. The
    kernel reads it from this table (a cubic Hermite interpolation of value and slope) instead of
    two ``erf`` calls per sensor and step.
    Returns (table [stripe (0 line, 1 mark), point, (value, slope × step)], first p [m],
    points per metre); beyond the table the coverage is 0 to within 1e-17.
    """
    a = 1.0 / (sigma_m * math.sqrt(2.0))
    step = 1.0 / (COVERAGE_PER_UNIT * a)
    reach = max(line_half_width_m, mark_half_width_m) + 6.5 / a
    n = 2 * int(math.ceil(reach / step)) + 1
    p0 = -(n // 2) * step
    p = p0 + step * np.arange(n)
    table = np.zeros((2, n, 2))
    for j, w in enumerate((line_half_width_m, mark_half_width_m)):
        table[j, :, 0] = [0.5 * (math.erf((w - q) * a) - math.erf((-w - q) * a)) for q in p]
        table[j, :, 1] = a / math.sqrt(math.pi) * (np.exp(-(((w + p) * a) ** 2)) - np.exp(-(((w - p) * a) ** 2))) * step
    table.setflags(write=False)
    return table, p0, 1.0 / step


@njit(cache=True, forceinline=True, _nrt=False)
def coverage(table, stripe, p0, inv_step, p):
    """The fraction of a sensor spot at lateral position p [m] on the stripe (:func:`coverage_table`)."""
    u = (p - p0) * inv_step
    if not (0.0 <= u < table.shape[1] - 1):
        return 0.0
    k = int(u)
    t = u - k
    s = 1.0 - t
    y0 = table[stripe, k, 0]
    y1 = table[stripe, k + 1, 0]
    # cubic Hermite basis: (1 + 2t)s², t s², t²(3 − 2t), −t² s
    return (y0 + t * (2.0 * y0 + table[stripe, k, 1])) * s * s + t * t * (
        y1 * (3.0 - 2.0 * t) - table[stripe, k + 1, 1] * s
    )


@njit(cache=True, forceinline=True, _nrt=False)
def sensor_point(ls, x, y, cth, sth):
    """Where the sensor pair's centre is [m] for the axle at (x, y) heading (cos θ, sin θ)."""
    return x + ls.lead_m * cth, y + ls.lead_m * sth


@njit(cache=True, forceinline=True, _nrt=False)
def lateral_half_spacing(ls, cth, sth, ux, uy):
    """Half the sensor spacing measured across the line [m]: cos(θ − track heading) from the
    track's unit tangent (ux, uy)."""
    return ls.half_spacing_m * (cth * ux + sth * uy)


@njit(cache=True, forceinline=True, _nrt=False)
def past_ends(offset_m, s_m, s_end_m):
    """The sensors' distance [m] from the path's line, which stops at the path's ends: beyond them,
    the distance from the end point (another edge carrying the line on is a junction line)."""
    if s_m > s_end_m:
        return math.hypot(offset_m, s_m - s_end_m)
    if s_m < 0.0:
        return math.hypot(offset_m, s_m)
    return offset_m


@njit(cache=True, forceinline=True, _nrt=False)
def darkness(ls, table, offset_m, lat_m, on_mark):
    """The fraction of each sensor's spot (left, right) on the dark stripe, weighted by its contrast
    (a node mark's is ``mark_ratio`` of the line's), for the sensors' centre ``offset_m`` from the
    stripe's centre (left positive) and ``lat_m`` of half-spacing across it."""
    if on_mark:
        stripe = 1
        ratio = ls.mark_ratio
    else:
        stripe = 0
        ratio = 1.0
    cov_l = coverage(table, stripe, ls.coverage_p0_m, ls.coverage_points_per_m, offset_m + lat_m)
    cov_r = coverage(table, stripe, ls.coverage_p0_m, ls.coverage_points_per_m, offset_m - lat_m)
    return ratio * cov_l, ratio * cov_r


@njit(cache=True, _nrt=False)
def with_junction(ls, table, chords, span, point, pose, dark):
    """The darkness (left, right) with the other lines of a junction (chords ``span`` = (q0, q1):
    q0 … q1 − 1 of ``maps.junctions`` as ``geometry.chord_geometry`` rows) under the sensors centred
    at ``point`` (x, y) [m], the robot heading ``pose``'s way (a ``state.Pose``): the darker of the
    path's stripe ``dark`` (left, right) and the nearest other line, for each sensor."""
    q0, q1 = span
    sx, sy = point
    dark_l, dark_r = dark
    hx = -ls.half_spacing_m * pose.sin_theta
    hy = ls.half_spacing_m * pose.cos_theta
    d_l = 1.0
    d_r = 1.0
    for q in range(q0, q1):
        d_l = min(d_l, seg_dist2(chords, q, sx + hx, sy + hy)[0])
        d_r = min(d_r, seg_dist2(chords, q, sx - hx, sy - hy)[0])
    c_l = coverage(table, 0, ls.coverage_p0_m, ls.coverage_points_per_m, math.sqrt(d_l))
    c_r = coverage(table, 0, ls.coverage_p0_m, ls.coverage_points_per_m, math.sqrt(d_r))
    return max(dark_l, c_l), max(dark_r, c_r)


@njit(cache=True, forceinline=True, _nrt=False)
def readings(ls, rs, dark_l, dark_r):
    """The two readings (left, right) [0…255] for the sensors' darkness (:func:`darkness`): the floor
    less the contrast times it, plus noise (two normals from the stream ``rs``), rounded and clipped.
    Returns (rs, reading left, reading right)."""
    rs, n1 = normal(rs)
    rs, n2 = normal(rs)
    read_l = float(round(ls.floor_left - ls.contrast_left * dark_l + ls.noise_std * n1))
    read_r = float(round(ls.floor_right - ls.contrast_right * dark_r + ls.noise_std * n2))
    return rs, min(max(read_l, 0.0), 255.0), min(max(read_r, 0.0), 255.0)


@njit(cache=True, forceinline=True, _nrt=False)
def floor_seen(ls, read_l, read_r):
    """Both sensors see bare floor (no line under either)."""
    return read_l > ls.floor_seen_left and read_r > ls.floor_seen_right
