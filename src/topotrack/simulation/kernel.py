"""The compiled time-step loop: N robots stepped independently (``prange`` over robots).

One call simulates a batch: every robot drives the same planned segments on the same track
path, each with its own parameters (gain, weights, faults) and its own random stream. N = 1
is the same code. The loop is compiled by numba and cached on disk (``cache=True``), so a
second process does not compile again. Randomness comes from a per-robot splitmix64 stream
whose state the engine mixes from the robot's seed (:func:`mix_seeds`); normals by the
ziggurat method. No global random state, and a robot's results do not depend on which other
robots share its batch.

What a step costs was measured (in-process A/B runs, alternating variants): the path geometry
is one cache line per point, every parameter is read once before the loop, erf and the ΔM→ΔS
polynomial are table look-ups, cos θ and sin θ are carried by rotation, and :func:`locate`
decides the common case on a straight without walking. On 2 cores that is about 90 ns of
wall time per robot-step in a batch (11 M robot-steps/s; ``topotrack bench``), where it was
about 200 ns (4.8 M/s).

Per step, for each robot: perception (true offsets at the axle and at the sensors, the two
phototransistor readings of the painted line and node marks, bump switches, line lost),
the schema controller (follow-goal + follow-line weighted by state), actuation (kinematic:
wheels as commanded; dynamic: dead band, PID on encoder speed, PWM duty, PMDC motor
integrated exactly over the step, gearbox), faults, and the exact arc update of the true
pose and of the dead-reckoning estimate from encoder ticks.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit, prange

from .layout import (
    AD00, AD01, AD10, AD11, BD00, BD01, BD10, BD11, BIAS_L, BIAS_R, CONTRAST_L, CONTRAST_R, COULOMB, DEAD_BAND,
    DISTANCE, DT, DUTY_MAX, FF_GAIN, FINAL_S, FLOOR_L, FLOOR_R, FLOOR_SEEN, FRONT, GAIN_WIDTH,
    GOAL_DIST, HOLD_STEPS, KD, KI, KP, KR, KT, LINE_HALF_WIDTH, LOCATE_WINDOW, LOST_STEPS, MARK_HALF_LENGTH,
    MARK_RATIO, MAX_ERR, MODE, N_ERR, N_STEPS, NOISE_AMP, OBSTACLE_RADIUS, OFFSET_SOURCE, OUTCOME,
    PID_PERIOD_STEPS, PID_WINDOW, POLY_DEGREE, R_BUMP, R_DS, R_DUTY_L, R_DUTY_R, R_ERR, R_ERR_SENSOR, R_MARK,
    R_READ_L, R_READ_R, R_S, R_STATE, R_T, R_TH, R_THE, R_VCL, R_VCR, R_VL, R_VR, R_X, R_XE, R_Y, R_YE,
    READ_NOISE, RECORD_EVERY, SCHEDULE, SENS_FORWARD, SENS_HALF, SLIP_L, SLIP_R, STOP_ON_ALERT,
    STOP_S, STUCK_SIDE, STUCK_STEP, SUM_SQ_ERR, SUPPLY_V, T_END, TH0, TH_E_END, TH_END, TICK_LENGTH, V_MAX,
    W_FREE_GOAL, W_FREE_LINE, W_LOST_GOAL, W_LOST_LINE, W_OBST_GOAL, W_OBST_LINE, WHEEL_BASE, WHEEL_PER_MOTOR,
    X0, X_END, XE_END, Y0, Y_END, YE_END, POLY_DM_MIN, POLY_DM_MAX, LEFT_S, LEFT_T, STALL_STEPS, REANCHOR, COV_P0,
    COV_INV_STEP,
)

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_INV53 = 1.0 / 9007199254740992.0
_LOOKAHEAD = 25  # path segments (2 mm each) searched past a local minimum: 5 cm


@njit(cache=True, inline="always")
def _bits(state):
    """splitmix64: returns (new state, 64 random bits)."""
    z = state + _GOLDEN
    s = z
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return s, z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def _uniform(state):
    """Returns (new state, uniform in [0, 1)) from the top 53 of 64 random bits."""
    state, z = _bits(state)
    return state, float(np.int64(z >> np.uint64(11))) * _INV53


def _ziggurat_tables(layers: int = 256, r: float = 3.6541528853610088, v: float = 0.00492867323399):
    """Marsaglia & Tsang's (2000) ziggurat for the standard normal: 256 layers of equal area ``v``,
    the base layer reaching to ``r``; the layout of numpy's tables (52-bit magnitudes)."""
    m = 2.0**52
    k = np.zeros(layers, dtype=np.uint64)
    w = np.zeros(layers)
    f = np.zeros(layers)
    dn = tn = r
    q = v / math.exp(-0.5 * dn * dn)
    k[0] = np.uint64(dn / q * m)
    w[0] = q / m
    w[-1] = dn / m
    f[0] = 1.0
    f[-1] = math.exp(-0.5 * dn * dn)
    for i in range(layers - 2, 0, -1):
        dn = math.sqrt(-2.0 * math.log(v / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = np.uint64(dn / tn * m)
        tn = dn
        f[i] = math.exp(-0.5 * dn * dn)
        w[i] = dn / m
    return k, w, f


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
_ZIG_R = 3.6541528853610088
_MASK52 = np.uint64(0x000FFFFFFFFFFFFF)


@njit(cache=True, inline="always")
def _ziggurat_draw(state):
    """One 64-bit draw: (new state, layer, candidate x, whether x is accepted at once)."""
    state, z = _bits(state)
    idx = int(z & np.uint64(0xFF))
    z = z >> np.uint64(8)
    mag = (z >> np.uint64(1)) & _MASK52
    x = float(np.int64(mag)) * _ZIG_W[idx]
    if z & np.uint64(1):
        x = -x
    return state, idx, x, mag < _ZIG_K[idx]


@njit(cache=True)
def _normal_slow(state, idx, x):
    """The ziggurat's rare branch (< 1.3 % of draws): the wedge of layer ``idx`` or the tail."""
    while True:
        if idx == 0:
            # the tail beyond r (Marsaglia 1964)
            while True:
                state, u1 = _uniform(state)
                state, u2 = _uniform(state)
                xx = -math.log1p(-u1) / _ZIG_R
                yy = -math.log1p(-u2)
                if yy + yy > xx * xx:
                    return state, (_ZIG_R + xx) if x >= 0.0 else -(_ZIG_R + xx)
        state, u = _uniform(state)
        if (_ZIG_F[idx - 1] - _ZIG_F[idx]) * u + _ZIG_F[idx] < math.exp(-0.5 * x * x):
            return state, x
        state, idx, x, accepted = _ziggurat_draw(state)  # rejected: a fresh draw
        if accepted:
            return state, x


@njit(cache=True, inline="always")
def _normal(state):
    """Returns (new state, a standard normal): the ziggurat, one 64-bit draw in 98.8 % of calls."""
    state, idx, x, accepted = _ziggurat_draw(state)
    if accepted:
        return state, x
    return _normal_slow(state, idx, x)


@njit(cache=True)
def mix_seeds(seeds):
    """Each robot's stream state from its seed (uint64 array): splitmix64's output function, twice."""
    out = np.empty_like(seeds)
    for j in range(seeds.shape[0]):
        _, z = _bits(seeds[j])
        _, out[j] = _bits(z)
    return out


@njit(cache=True)
def standard_normals(seed, n):
    """``n`` standard normals from the kernel's stream seeded with ``seed`` (uint64), for tests."""
    out = np.empty(n)
    state = np.uint64(seed)
    for j in range(n):
        state, out[j] = _normal(state)
    return out


# columns of the path geometry ``geo`` (one row of 8 float64 per path point: a cache line);
# the segment columns describe segment k = point k → point k + 1 (zero on the last row)
G_X, G_Y, G_S, G_DX, G_DY, G_INV_L2, G_UX, G_UY = range(8)


def path_geometry(xy: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The kernel's ``geo`` array for a polyline ``xy`` (n × 2) with arc lengths ``s``."""
    n = len(xy)
    geo = np.zeros((n, 8))
    geo[:, G_X] = xy[:, 0]
    geo[:, G_Y] = xy[:, 1]
    geo[:, G_S] = s
    d = np.diff(xy, axis=0)
    l2 = np.einsum("ij,ij->i", d, d)
    geo[:-1, G_DX] = d[:, 0]
    geo[:-1, G_DY] = d[:, 1]
    ok = l2 > 0.0
    geo[:-1, G_INV_L2] = np.divide(1.0, l2, out=np.zeros_like(l2), where=ok)
    ln = np.sqrt(l2)
    geo[:-1, G_UX] = np.divide(d[:, 0], ln, out=np.ones_like(ln), where=ok)
    geo[:-1, G_UY] = np.divide(d[:, 1], ln, out=np.zeros_like(ln), where=ok)
    return geo


@njit(cache=True, inline="always")
def _seg_dist2(geo, k, x, y):
    dx = geo[k, G_DX]
    dy = geo[k, G_DY]
    rx = x - geo[k, G_X]
    ry = y - geo[k, G_Y]
    t = min(max((rx * dx + ry * dy) * geo[k, G_INV_L2], 0.0), 1.0)
    qx = t * dx - rx
    qy = t * dy - ry
    return qx * qx + qy * qy, t


# The functions the step loop calls with arrays are compiled without numba's reference counting
# (``_nrt=False``: they only read and write elements). Otherwise every call increments and
# decrements the arrays' shared counters atomically, and with two threads those counters bounce
# between the cores (15 % of a step). Inlining them instead (``inline="always"``) was 7 % faster
# still but more than doubled the kernel's compile time (25 s → 58 s).

#: bits of ``seg_flags``: a corner within the look-ahead; the segment and its neighbours on one line
TURN_AHEAD = 1
STRAIGHT = 2


@njit(cache=True, _nrt=False)
def locate(geo, seg_flags, k, x, y, window):
    """Nearest path segment to (x, y) found by walking from segment ``k`` (at most ``window`` steps).

    Returns (segment, progress s [m], signed offset [m, left positive]); the path's unit tangent
    there is ``geo[segment, G_UX:G_UY + 1]``.
    Walking locally is what keeps the match on the stretch being driven at a crossing.
    ``seg_flags[k] & TURN_AHEAD`` marks segments with a corner within the look-ahead: only there
    can a small rise in distance hide a closer stretch just past the corner.
    """
    rx = x - geo[k, G_X]
    ry = y - geo[k, G_Y]
    t0 = (rx * geo[k, G_DX] + ry * geo[k, G_DY]) * geo[k, G_INV_L2]
    if 0.01 < t0 < 0.99 and seg_flags[k] & STRAIGHT:
        # the common case, decided without the walk: on a straight, a point projecting inside segment k
        # (by more than 1 % of it) is strictly closer to k than to its neighbours on the same line,
        # by far more than their deviation from it (< 1e-9 rad)
        return k, geo[k, G_S] + t0 * (geo[k + 1, G_S] - geo[k, G_S]), geo[k, G_UX] * ry - geo[k, G_UY] * rx
    last = geo.shape[0] - 2
    best, bt = _seg_dist2(geo, k, x, y)
    # forward through ties: past a corner the incoming straight is a plateau of equal distances,
    # and the robot drives forward along its path; backward only on a strict improvement
    start = k
    steps = 0
    kk, bb, tt = k, best, bt
    while steps < window and kk < last:
        d, t = _seg_dist2(geo, kk + 1, x, y)
        if d <= bb:
            kk, bb, tt = kk + 1, d, t
            steps += 1
            continue
        # a small bump before a corner (the robot a little outside it): look a few segments further
        if not seg_flags[kk] & TURN_AHEAD:
            break
        jump = -1
        for j in range(kk + 2, min(kk + 2 + _LOOKAHEAD, last + 1)):
            d, t = _seg_dist2(geo, j, x, y)
            if d < bb:
                jump, bb, tt = j, d, t
                break
        if jump < 0:
            break
        steps += jump - kk
        kk = jump
    if bb < best or kk != start:
        k, best, bt = kk, bb, tt
    if k == start:
        steps = 0
        while steps < window and k > 0:
            d, t = _seg_dist2(geo, k - 1, x, y)
            if d < best:
                best, bt, k = d, t, k - 1
                steps += 1
            else:
                break
    dx = geo[k, G_DX]
    dy = geo[k, G_DY]
    rx = x - geo[k, G_X]
    ry = y - geo[k, G_Y]
    cross = dx * ry - dy * rx
    ds = geo[k + 1, G_S] - geo[k, G_S]
    inv_l2 = geo[k, G_INV_L2]
    if inv_l2 > 0.0 and (k == 0 or k == last):
        t_raw = (rx * dx + ry * dy) * inv_l2
        if (k == 0 and t_raw < 0.0) or (k == last and t_raw > 1.0):
            # before the start or past the end: the offset from the path's end line, not from its end point
            return k, geo[k, G_S] + t_raw * ds, cross * math.sqrt(inv_l2)
    off = math.sqrt(best)
    if cross < 0.0:
        off = -off
    return k, geo[k, G_S] + bt * ds, off


#: coverage-table points per unit of p / (σ √2): cubic Hermite interpolation then errs by < 2e-9
#: (tested), which moves a sensor reading (≈ 50 units of contrast) by < 1e-7 of a unit
COVERAGE_PER_UNIT = 64


@functools.lru_cache(maxsize=32)
def coverage_table(line_half_width_m: float, mark_half_width_m: float, sigma_m: float
                   ) -> tuple[np.ndarray, float, float]:
    """The fraction of a Gaussian sensor spot (σ = ``sigma_m``) on the line and on a node mark, by
    the spot's lateral position p [m] from the stripe's centre, tabulated for the kernel.

    Coverage is ½ (erf((w − p)/(σ√2)) − erf((−w − p)/(σ√2))) for a stripe of half width w. The
    kernel reads it from this table (a cubic Hermite interpolation of value and slope) instead of
    two ``erf`` calls per sensor and step, which were a quarter of the step's cost.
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
        table[j, :, 1] = (a / math.sqrt(math.pi) * (np.exp(-(((w + p) * a) ** 2)) - np.exp(-(((w - p) * a) ** 2)))
                          * step)
    table.setflags(write=False)
    return table, p0, 1.0 / step


@njit(cache=True, inline="always")
def _coverage(table, stripe, p0, inv_step, p):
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
    return (y0 + t * (2.0 * y0 + table[stripe, k, 1])) * s * s + t * t * (y1 * (3.0 - 2.0 * t)
                                                                         - table[stripe, k + 1, 1] * s)


@njit(cache=True, inline="always")
def _arc_cs(x, y, th, cth, sth, vl, vr, dt, l):
    """The exact arc of a step at constant wheel speeds from (x, y, θ), given cth = cos θ, sth = sin θ.

    Returns (x, y, θ, cos θ, sin θ) at the end: the new cosine and sine by rotating the old ones
    by Δθ, so that a step needs no trigonometric call (|Δθ| < 0.02 rad, nearly always)."""
    v = 0.5 * (vl + vr)
    dth = (vr - vl) / l * dt
    h = 0.5 * dth
    h2 = h * h
    th2 = th + dth
    if abs(h) < 0.01:
        # series of sin(h)/h and cos(h); the first omitted terms (h⁶/5040, h⁸/40320) are below 2e-16
        f = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0)
        ch = 1.0 - 0.5 * h2 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0))
        sh = h * f
        c2 = 1.0 - 2.0 * sh * sh  # cos 2h, sin 2h
        s2 = 2.0 * sh * ch
        cth2 = cth * c2 - sth * s2
        sth2 = sth * c2 + cth * s2
    else:
        sh = math.sin(h)
        ch = math.cos(h)
        f = sh / h
        cth2 = math.cos(th2)
        sth2 = math.sin(th2)
    c = v * dt * f
    return x + c * (cth * ch - sth * sh), y + c * (sth * ch + cth * sh), th2, cth2, sth2


@njit(cache=True, inline="always")
def _arc(x, y, th, vl, vr, dt, l):
    x, y, th, _, _ = _arc_cs(x, y, th, math.cos(th), math.sin(th), vl, vr, dt, l)
    return x, y, th


@njit(cache=True)
def _delta_s_table(poly, degree, dm_min, dm_max):
    """ΔS for every ΔM a pair of 8-bit readings can give (−255 … 255, index ΔM + 255): the
    calibration polynomial of ΔM clamped to its range, negated (robot left of the line > 0).
    Readings are whole numbers, so the table is exact, and one load replaces a degree-9 Horner
    evaluation each step."""
    out = np.empty(511)
    for k in range(511):
        out[k] = -_polyval(poly, degree, min(max(float(k - 255), dm_min), dm_max))
    return out


@njit(cache=True)
def _polyval(poly, degree, x):
    acc = 0.0
    for k in range(degree + 1):
        acc = acc * x + poly[k]
    return acc


@njit(cache=True, _nrt=False)
def _motor_step(sp, cur, w, volt, stuck):
    """One exact (zero-order-hold) step of the PMDC motor with dry friction; returns (current, speed)."""
    if stuck:
        # a blocked rotor: only the electrical part moves (w = 0)
        return sp[AD00] * cur + sp[BD00] * volt, 0.0
    tau_c = sp[COULOMB]
    drive = sp[KT] * cur
    if w == 0.0 and abs(drive) <= tau_c:
        return sp[AD00] * cur + sp[BD00] * volt, 0.0  # stiction holds
    load = tau_c if (w > 0.0 or (w == 0.0 and drive > 0.0)) else -tau_c
    cur2 = sp[AD00] * cur + sp[AD01] * w + sp[BD00] * volt + sp[BD01] * load
    w2 = sp[AD10] * cur + sp[AD11] * w + sp[BD10] * volt + sp[BD11] * load
    if w != 0.0 and w2 * w < 0.0:
        w2 = 0.0  # friction stops the rotor within the step
    return cur2, w2


@njit(cache=True, inline="always")
def _keep_turning(v, planned, dead_band):
    """A wheel the plan drives (|planned| ≥ dead band) is not commanded into the dead band."""
    if abs(planned) >= dead_band and abs(v) < dead_band:
        return math.copysign(dead_band, planned)
    return v


@njit(cache=True, inline="always")
def _command(seg, n_seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, dead_band):
    """Weighted sum of follow-goal (segment ``seg``'s planned speeds) and follow-line (eq. 3.15-3.16)."""
    if seg >= n_seg:
        return 0.0, 0.0
    g_l = seg_vl[seg]
    g_r = seg_vr[seg]
    if g_l * g_r < 0.0:
        # a rotation in place: eq. 3.15-3.16 assume driving along the line; follow the plan
        return (pg + pl) * g_l, (pg + pl) * g_r
    line_l = min(max(g_l - kr * ds * g_l * gain, -vmax), vmax)
    line_r = min(max(g_r + kr * ds * g_r * gain, -vmax), vmax)
    v_l = pg * g_l + pl * line_l
    v_r = pg * g_r + pl * line_r
    if pg + pl > 0.0:
        v_l = _keep_turning(v_l, g_l, dead_band)
        v_r = _keep_turning(v_r, g_r, dead_band)
    return v_l, v_r


@njit(cache=True, inline="always")
def _record(rec, i, k, t, x, y, th, xe, ye, the, vc_l, vc_r, vl, vr, e_a, s_a, e_s, read_l, read_r, ds, state, switches,
            on_mark, duty_l, duty_r):
    """Write row ``k`` of robot ``i``'s recorded time series (columns: ``layout.REC_NAMES``); element by
    element, as a row view would cost a reference count each time."""
    rec[i, k, R_T] = t
    rec[i, k, R_X] = x
    rec[i, k, R_Y] = y
    rec[i, k, R_TH] = th
    rec[i, k, R_XE] = xe
    rec[i, k, R_YE] = ye
    rec[i, k, R_THE] = the
    rec[i, k, R_VCL] = vc_l
    rec[i, k, R_VCR] = vc_r
    rec[i, k, R_VL] = vl
    rec[i, k, R_VR] = vr
    rec[i, k, R_ERR] = e_a
    rec[i, k, R_S] = s_a
    rec[i, k, R_ERR_SENSOR] = e_s
    rec[i, k, R_READ_L] = read_l
    rec[i, k, R_READ_R] = read_r
    rec[i, k, R_DS] = ds
    rec[i, k, R_STATE] = state
    rec[i, k, R_BUMP] = float(switches)
    rec[i, k, R_MARK] = 1.0 if on_mark else 0.0
    rec[i, k, R_DUTY_L] = duty_l
    rec[i, k, R_DUTY_R] = duty_r


@njit(cache=True, _nrt=False)
def _is_rotation(k, seg_vl, seg_vr):
    return seg_vl[k] * seg_vr[k] < 0.0 and abs(seg_vl[k] + seg_vr[k]) < 1e-12


@njit(cache=True, _nrt=False)
def _reanchor_odometry(odo, target, seg, n_seg, seg_travel_end, seg_vl, seg_vr):
    """The odometry re-anchored at a node mark: ``target``, unless that moves it across or into a
    rotation in place (which would skip part of it or run it twice) or by more than 10 cm of wheel
    travel (a mark mistaken for another node's)."""
    if abs(target - odo) > 0.1 or n_seg == 0:
        return odo
    lo = min(odo, target)
    hi = max(odo, target)
    k = min(seg, n_seg - 1)
    while k >= 0:  # the current segment and those before it that reach into (lo, hi)
        start = seg_travel_end[k - 1] if k > 0 else 0.0
        if seg_travel_end[k] <= lo:
            break
        if start < hi and _is_rotation(k, seg_vl, seg_vr):
            return odo
        k -= 1
    k = min(seg, n_seg - 1) + 1
    while k < n_seg and seg_travel_end[k - 1] < hi:  # the segments after it that begin before hi
        if _is_rotation(k, seg_vl, seg_vr):
            return odo
        k += 1
    return target


@njit(cache=True)
def _simulate_one(i, sp, rp, seed, k_init, geo, seg_flags, node_s, node_x, node_y, node_odo, obstacles,
                  seg_t_end, seg_travel_end, seg_vl, seg_vr, ds_table, cov_table, out, rec):
    # every parameter read once into a local: the loop's stores to out/rec could alias sp/rp
    dt = sp[DT]
    l = sp[WHEEL_BASE]
    vmax = sp[V_MAX]
    dead_band = sp[DEAD_BAND]
    line_half_width = sp[LINE_HALF_WIDTH]
    mode = int(sp[MODE])
    schedule = int(sp[SCHEDULE])
    source = int(sp[OFFSET_SOURCE])
    window = int(sp[LOCATE_WINDOW])
    n_steps = int(sp[N_STEPS])
    rec_every = int(sp[RECORD_EVERY])
    fwd = sp[SENS_FORWARD]
    sens_half = sp[SENS_HALF]
    cov_p0 = sp[COV_P0]
    cov_inv_step = sp[COV_INV_STEP]
    floor_l = sp[FLOOR_L]
    floor_r = sp[FLOOR_R]
    contrast_l = sp[CONTRAST_L]
    contrast_r = sp[CONTRAST_R]
    mark_ratio = sp[MARK_RATIO]
    mark_half_len = sp[MARK_HALF_LENGTH]
    read_noise = sp[READ_NOISE]
    floor_seen_l = floor_l - sp[FLOOR_SEEN] * contrast_l
    floor_seen_r = floor_r - sp[FLOOR_SEEN] * contrast_r
    mark_read_l = floor_l - mark_ratio * contrast_l
    mark_read_r = floor_r - mark_ratio * contrast_r
    obst_radius = sp[OBSTACLE_RADIUS]
    front = sp[FRONT]
    tick = sp[TICK_LENGTH]
    period = int(sp[PID_PERIOD_STEPS])
    n_win = int(sp[PID_WINDOW])
    ff_gain = sp[FF_GAIN]
    kp = sp[KP]
    ki = sp[KI]
    kd = sp[KD]
    duty_max = sp[DUTY_MAX]
    volt_per_duty = sp[SUPPLY_V] / duty_max
    wheel_per_motor = sp[WHEEL_PER_MOTOR]
    stall_steps = int(sp[STALL_STEPS])
    reanchor = sp[REANCHOR] > 0.0
    gain = 2.0 / sp[GAIN_WIDTH]
    n_rec = rec.shape[1]
    n_seg = seg_vl.shape[0]
    n_marks = node_s.shape[0]
    n_obst = obstacles.shape[0]
    path_end_x = geo[geo.shape[0] - 1, G_X]
    path_end_y = geo[geo.shape[0] - 1, G_Y]

    hold = max(1, int(rp[i, HOLD_STEPS]))
    lost_steps = int(rp[i, LOST_STEPS])
    stuck_side = int(rp[i, STUCK_SIDE])
    stuck_step = int(rp[i, STUCK_STEP])
    noise_amp = rp[i, NOISE_AMP]
    kr = rp[i, KR]
    bias_l = rp[i, BIAS_L]
    bias_r = rp[i, BIAS_R]
    grip_l = 1.0 - rp[i, SLIP_L]
    grip_r = 1.0 - rp[i, SLIP_R]
    stop_on_alert = rp[i, STOP_ON_ALERT] > 0.0
    w_free_goal = rp[i, W_FREE_GOAL]
    w_free_line = rp[i, W_FREE_LINE]
    w_obst_goal = rp[i, W_OBST_GOAL]
    w_obst_line = rp[i, W_OBST_LINE]
    w_lost_goal = rp[i, W_LOST_GOAL]
    w_lost_line = rp[i, W_LOST_LINE]

    rs = seed
    x = rp[i, X0]
    y = rp[i, Y0]
    th = rp[i, TH0]
    xe, ye, the = x, y, th
    cth = math.cos(th)
    sth = math.sin(th)
    ka = k_init[0]
    ks = k_init[1]
    ka, s_a, e_a = locate(geo, seg_flags, ka, x, y, window)
    jm = 0
    jo = 0
    seg = 0
    t = 0.0
    odo = 0.0
    enc_l = 0.0
    enc_r = 0.0
    tick_l = 0
    tick_r = 0
    cur_l = 0.0
    cur_r = 0.0
    w_l = 0.0
    w_r = 0.0
    integ_l = 0.0
    integ_r = 0.0
    prev_err_l = 0.0
    prev_err_r = 0.0
    duty_l = 0.0
    duty_r = 0.0
    hist_l = np.zeros(n_win + 1, dtype=np.int64)
    hist_r = np.zeros(n_win + 1, dtype=np.int64)
    hist_pos = 0
    n_lost = 0
    noise_l = 0.0
    noise_r = 0.0
    max_err = 0.0
    sum_sq = 0.0
    n_err = 0
    dist = 0.0
    outcome = 3
    state = 0
    vl_act = 0.0
    vr_act = 0.0
    k_rec = 0
    stop_s = -1.0
    left_s = -1.0
    left_t = -1.0
    vc_l = vc_r = 0.0
    e_s = 0.0
    read_l = read_r = 0.0
    ds = 0.0
    switches = 0
    on_mark = False
    still_steps = 0
    was_mark = False
    next_node = 1
    hold_left = 0  # steps until the wheel noise is drawn again (each `hold` steps from step 0)
    pid_left = 0  # steps until the speed controller runs again (each `period` steps from step 0)

    for step in range(n_steps):
        if (step & 1023) == 0:
            out[i, T_END] = t  # progress, for a caller watching from another thread (final value below)
        # ---- perception --------------------------------------------------------------------------
        if (step & 1023) == 0:
            # cos θ and sin θ are carried from step to step by rotation (_arc_cs); recomputed here
            # every 1024 steps, their rounding error never exceeds 1e-13
            cth = math.cos(th)
            sth = math.sin(th)
        sx = x + fwd * cth
        sy = y + fwd * sth
        ks, s_s, e_s = locate(geo, seg_flags, ks, sx, sy, window)
        # half the sensor spacing across the line: cos(θ − path heading) from the unit tangent
        lat = sens_half * (cth * geo[ks, G_UX] + sth * geo[ks, G_UY])
        while jm < n_marks - 1 and node_s[jm] < s_s - mark_half_len:
            jm += 1
        on_mark = n_marks > 0 and abs(node_s[jm] - s_s) <= mark_half_len
        if on_mark:
            stripe = 1
            ratio = mark_ratio
        else:
            stripe = 0
            ratio = 1.0
        cov_l = _coverage(cov_table, stripe, cov_p0, cov_inv_step, e_s + lat)
        cov_r = _coverage(cov_table, stripe, cov_p0, cov_inv_step, e_s - lat)
        rs, n1 = _normal(rs)
        rs, n2 = _normal(rs)
        read_l = float(round(floor_l - ratio * contrast_l * cov_l + read_noise * n1))
        read_r = float(round(floor_r - ratio * contrast_r * cov_r + read_noise * n2))
        read_l = min(max(read_l, 0.0), 255.0)
        read_r = min(max(read_r, 0.0), 255.0)
        floor_seen = read_l > floor_seen_l and read_r > floor_seen_r
        n_lost = n_lost + 1 if floor_seen else 0
        bump = False
        switches = 0
        while jo < n_obst and obstacles[jo] < s_a - obst_radius:
            jo += 1
        if jo < n_obst and s_a + front >= obstacles[jo] - obst_radius and abs(e_a) < 0.06:
            bump = True
            # six switches across the 10 cm front, left (bit 0) to right (bit 5); the obstacle stands on
            # the line, -e_a to the left of the robot's centre line, and is 2 × radius wide
            for b in range(6):
                lo_b = 0.05 - (b + 1) * (0.1 / 6.0)
                hi_b = lo_b + 0.1 / 6.0
                if -e_a + obst_radius > lo_b and -e_a - obst_radius < hi_b:
                    switches |= 1 << b
        if bump:
            state = 1
        elif lost_steps > 0 and n_lost >= lost_steps:
            state = 2
        else:
            state = 0

        # ---- schema controller -------------------------------------------------------------------
        if schedule == 0:
            while seg < n_seg and t >= seg_t_end[seg]:
                seg += 1
        else:
            while seg < n_seg and odo >= seg_travel_end[seg]:
                seg += 1
        done = seg >= n_seg
        # a node mark as the sensors perceive it: both readings in the mark's grey band
        seen_mark = (abs(read_l - mark_read_l) < 0.2 * contrast_l and abs(read_r - mark_read_r) < 0.2 * contrast_r)
        if reanchor and seen_mark and not was_mark and next_node < n_marks:
            # localisation at a node mark (thesis 3.2): which of the next nodes is it? the one nearest
            # to where the robot believes its sensors are
            ex = xe + fwd * math.cos(the)
            ey = ye + fwd * math.sin(the)
            best_j = -1
            best_d = 0.3
            for j in range(next_node, min(next_node + 3, n_marks)):
                d = math.hypot(node_x[j] - ex, node_y[j] - ey)
                if d < best_d:
                    best_d = d
                    best_j = j
            if best_j >= 0:
                # the sensors meet the mark's near edge: the axle is a sensor lead plus half a mark short
                lead = fwd + mark_half_len
                xe = node_x[best_j] - lead * math.cos(the)
                ye = node_y[best_j] - lead * math.sin(the)
                if node_odo[best_j] >= 0.0:
                    odo = _reanchor_odometry(odo, node_odo[best_j] - 2.0 * lead, seg, n_seg, seg_travel_end,
                                             seg_vl, seg_vr)
                next_node = best_j + 1
        was_mark = seen_mark
        if source == 0:
            if floor_seen or seen_mark:
                ds = 0.0  # no line in sight (or a mark under both sensors): the line schema has nothing to say
            else:
                ds = ds_table[int(read_l - read_r) + 255]  # Table 4.1's ΔS: robot left of line > 0
        elif source == 1:
            ds = -e_a
        else:
            ds = -e_s
        if state == 0:
            pg = w_free_goal
            pl = w_free_line
        elif state == 1:
            pg = w_obst_goal
            pl = w_obst_line
        else:  # lost (or stalled)
            pg = w_lost_goal
            pl = w_lost_line
        vc_l, vc_r = _command(seg, n_seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, dead_band)

        if stall_steps > 0 and not done and state == 0:
            if still_steps >= stall_steps:
                state = 3  # commanded to move, not moving: stalled
        stopping = state != 0 and stop_on_alert
        finishing = done and (mode == 0 or (abs(w_l) + abs(w_r) == 0.0))
        if n_rec > 0 and (step % rec_every == 0 or stopping or finishing) and k_rec < n_rec:
            _record(rec, i, k_rec, t, x, y, th, xe, ye, the, vc_l, vc_r, vl_act, vr_act, e_a, s_a, e_s, read_l,
                    read_r, ds, state, switches, on_mark, duty_l, duty_r)
            k_rec += 1

        if stopping:
            outcome = 4 if state == 3 else state
            stop_s = s_a
            break
        if finishing:
            outcome = 0
            break

        # ---- actuation ---------------------------------------------------------------------------
        if hold_left == 0:
            hold_left = hold
            if noise_amp > 0.0:
                rs, u1 = _uniform(rs)
                rs, u2 = _uniform(rs)
                noise_l = noise_amp * (2.0 * u1 - 1.0)
                noise_r = noise_amp * (2.0 * u2 - 1.0)
        hold_left -= 1
        stuck_l = stuck_side == 1 and step >= stuck_step
        stuck_r = stuck_side == 2 and step >= stuck_step
        moved = False
        if mode == 0:
            wheel_l = vc_l + noise_l
            wheel_r = vc_r + noise_r
            if schedule == 0:
                # split the step where a planned segment ends, so that each segment runs exactly its duration
                rem = dt
                tc = t
                dl_sum = 0.0
                dr_sum = 0.0
                while True:
                    piece = rem
                    if seg < n_seg and seg_t_end[seg] - tc < rem:
                        piece = max(seg_t_end[seg] - tc, 0.0)
                    ul = (wheel_l + bias_l) * grip_l
                    ur = (wheel_r + bias_r) * grip_r
                    if stuck_l:
                        ul = 0.0
                    if stuck_r:
                        ur = 0.0
                    if piece > 0.0:
                        x, y, th = _arc(x, y, th, ul, ur, piece, l)
                        dist += abs(0.5 * (ul + ur)) * piece
                        dl_sum += (0.0 if stuck_l else wheel_l) * piece
                        dr_sum += (0.0 if stuck_r else wheel_r) * piece
                    rem -= piece
                    tc += piece
                    if rem <= 1e-15 * dt:
                        break
                    seg += 1
                    vc_l, vc_r = _command(seg, n_seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, dead_band)
                    wheel_l = vc_l + noise_l
                    wheel_r = vc_r + noise_r
                vl_act = ul
                vr_act = ur
                moved = True
                cth = math.cos(th)
                sth = math.sin(th)
        else:
            if pid_left == 0:
                pid_left = period
                hist_pos = (hist_pos + 1) % (n_win + 1)
                hist_l[hist_pos] = tick_l
                hist_r[hist_pos] = tick_r
                old = (hist_pos + 1) % (n_win + 1)
                win_t = n_win * period * dt
                meas_l = (tick_l - hist_l[old]) * tick / win_t
                meas_r = (tick_r - hist_r[old]) * tick / win_t
                ctl_dt = period * dt
                for side in range(2):
                    ref = vc_l if side == 0 else vc_r
                    meas = meas_l if side == 0 else meas_r
                    integ = integ_l if side == 0 else integ_r
                    prev = prev_err_l if side == 0 else prev_err_r
                    if abs(ref) < dead_band:
                        duty = 0.0
                        integ = 0.0
                        err = 0.0
                    else:
                        err = ref - meas
                        integ_new = integ + err * ctl_dt
                        duty = ff_gain * ref + kp * err + ki * integ_new + kd * (err - prev) / ctl_dt
                        if abs(duty) > duty_max:
                            duty = math.copysign(duty_max, duty)  # saturated: hold the integrator
                        else:
                            integ = integ_new
                        duty = float(round(duty))
                    if side == 0:
                        duty_l, integ_l, prev_err_l = duty, integ, err
                    else:
                        duty_r, integ_r, prev_err_r = duty, integ, err
            pid_left -= 1
            cur_l, w_l = _motor_step(sp, cur_l, w_l, duty_l * volt_per_duty, stuck_l)
            cur_r, w_r = _motor_step(sp, cur_r, w_r, duty_r * volt_per_duty, stuck_r)
            wheel_l = w_l * wheel_per_motor + noise_l
            wheel_r = w_r * wheel_per_motor + noise_r
        if stuck_l:
            wheel_l = 0.0
        if stuck_r:
            wheel_r = 0.0

        # ---- motion, encoders, dead reckoning ----------------------------------------------------
        if moved:
            enc_l += dl_sum
            enc_r += dr_sum
        else:
            vl_act = (wheel_l + bias_l) * grip_l
            vr_act = (wheel_r + bias_r) * grip_r
            x, y, th, cth, sth = _arc_cs(x, y, th, cth, sth, vl_act, vr_act, dt, l)
            dist += abs(0.5 * (vl_act + vr_act)) * dt
            enc_l += wheel_l * dt
            enc_r += wheel_r * dt
        new_l = int(math.floor(enc_l / tick))
        new_r = int(math.floor(enc_r / tick))
        if new_l != tick_l or new_r != tick_r:
            dl = (new_l - tick_l) * tick
            dr = (new_r - tick_r) * tick
            tick_l = new_l
            tick_r = new_r
            odo += abs(dl) + abs(dr)
            xe, ye, the = _arc(xe, ye, the, dl, dr, 1.0, l)
        if abs(vl_act) + abs(vr_act) < 1e-9:
            still_steps += 1
        else:
            still_steps = 0
        t += dt
        ka, s_a, e_a = locate(geo, seg_flags, ka, x, y, window)
        ae = abs(e_a)
        if ae > max_err:
            max_err = ae
            if left_s < 0.0 and ae > line_half_width:
                left_s = s_a
                left_t = t
        sum_sq += e_a * e_a
        n_err += 1

    out[i, MAX_ERR] = max_err
    out[i, SUM_SQ_ERR] = sum_sq
    out[i, N_ERR] = n_err
    out[i, T_END] = t
    out[i, DISTANCE] = dist
    out[i, OUTCOME] = outcome
    out[i, FINAL_S] = s_a
    out[i, GOAL_DIST] = math.hypot(x - path_end_x, y - path_end_y)
    out[i, X_END] = x
    out[i, Y_END] = y
    out[i, TH_END] = th
    out[i, XE_END] = xe
    out[i, YE_END] = ye
    out[i, TH_E_END] = the
    out[i, STOP_S] = stop_s if stop_s >= 0.0 else s_a
    out[i, LEFT_S] = left_s
    out[i, LEFT_T] = left_t
    if n_rec > 0 and k_rec < n_rec and outcome == 3:
        # timed out: the final state, so that a recording always ends where the run did
        _record(rec, i, k_rec, t, x, y, th, xe, ye, the, vc_l, vc_r, vl_act, vr_act, e_a, s_a, e_s, read_l, read_r,
                ds, state, switches, on_mark, duty_l, duty_r)
        k_rec += 1
    return k_rec  # number of records written


@njit(cache=True, parallel=True, nogil=True)
def run_batch(sp, rp, seeds, k_init, geo, seg_flags, node_s, node_x, node_y, node_odo, obstacles, seg_t_end,
              seg_travel_end, seg_vl, seg_vr, poly, cov_table, out, rec, n_written):
    """Simulate every robot of the batch (rows of ``rp``); results into ``out``, ``rec`` and ``n_written``."""
    ds_table = _delta_s_table(poly, int(sp[POLY_DEGREE]), sp[POLY_DM_MIN], sp[POLY_DM_MAX])
    for i in prange(rp.shape[0]):
        n_written[i] = _simulate_one(i, sp, rp, seeds[i], k_init[i], geo, seg_flags, node_s, node_x, node_y,
                                     node_odo, obstacles, seg_t_end, seg_travel_end, seg_vl, seg_vr, ds_table, cov_table, out,
                                     rec)
