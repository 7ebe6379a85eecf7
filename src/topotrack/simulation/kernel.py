"""The compiled time-step loop: N robots stepped independently (``prange`` over robots).

One call simulates a batch: every robot drives the same planned segments on the same track
path, each with its own parameters (gain, weights, faults) and its own random stream. N = 1
is the same code. The loop is compiled by numba and cached on disk (``cache=True``), so a
second process does not compile again. Randomness comes from a per-robot splitmix64 stream
seeded by the engine from ``numpy.random.Generator``: no global random state, and a robot's
results do not depend on which other robots share its batch.

Per step, for each robot: perception (true offsets at the axle and at the sensors, the two
phototransistor readings of the painted line and node marks, bump switches, line lost),
the schema controller (follow-goal + follow-line weighted by state), actuation (kinematic:
wheels as commanded; dynamic: dead band, PID on encoder speed, PWM duty, PMDC motor
integrated exactly over the step, gearbox), faults, and the exact arc update of the true
pose and of the dead-reckoning estimate from encoder ticks.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .layout import (
    AD00, AD01, AD10, AD11, BD00, BD01, BD10, BD11, BIAS_L, BIAS_R, CONTRAST_L, CONTRAST_R, COULOMB, DEAD_BAND,
    DISTANCE, DT, DUTY_MAX, FF_GAIN, FINAL_S, FLOOR_L, FLOOR_R, FLOOR_SEEN, FRONT, GAIN_WIDTH,
    GOAL_DIST, HOLD_STEPS, KD, KI, KP, KR, KT, LINE_HALF_WIDTH, LOCATE_WINDOW, LOST_STEPS, MARK_HALF_LENGTH,
    MARK_HALF_WIDTH, MARK_RATIO, MAX_ERR, MODE, N_ERR, N_STEPS, NOISE_AMP, OBSTACLE_RADIUS, OFFSET_SOURCE, OUTCOME,
    PID_PERIOD_STEPS, PID_WINDOW, POLY_DEGREE, R_BUMP, R_DS, R_DUTY_L, R_DUTY_R, R_ERR, R_ERR_SENSOR, R_MARK,
    R_READ_L, R_READ_R, R_S, R_STATE, R_T, R_TH, R_THE, R_VCL, R_VCR, R_VL, R_VR, R_X, R_XE, R_Y, R_YE,
    READ_NOISE, RECORD_EVERY, SCHEDULE, SENS_FORWARD, SENS_HALF, SENS_SIGMA, SLIP_L, SLIP_R, STOP_ON_ALERT,
    STOP_S, STUCK_SIDE, STUCK_STEP, SUM_SQ_ERR, SUPPLY_V, T_END, TH0, TH_E_END, TH_END, TICK_LENGTH, V_MAX,
    W_FREE_GOAL, W_FREE_LINE, W_LOST_GOAL, W_LOST_LINE, W_OBST_GOAL, W_OBST_LINE, WHEEL_BASE, WHEEL_PER_MOTOR,
    X0, X_END, XE_END, Y0, Y_END, YE_END, POLY_DM_MIN, POLY_DM_MAX, LEFT_S, LEFT_T, STALL_STEPS, REANCHOR,
)

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_INV53 = 1.0 / 9007199254740992.0
_SQRT2 = math.sqrt(2.0)
_LOOKAHEAD = 25  # path segments (2 mm each) searched past a local minimum: 5 cm


@njit(cache=True, inline="always")
def _uniform(state):
    """splitmix64: returns (new state, uniform in [0, 1))."""
    z = state + _GOLDEN
    s = z
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    z = z ^ (z >> np.uint64(31))
    return s, float(z >> np.uint64(11)) * _INV53


@njit(cache=True, inline="always")
def _normal_pair(state):
    """Two independent standard normals (Box–Muller)."""
    state, u1 = _uniform(state)
    state, u2 = _uniform(state)
    r = math.sqrt(-2.0 * math.log(1.0 - u1))
    a = 2.0 * math.pi * u2
    return state, r * math.cos(a), r * math.sin(a)


@njit(cache=True)
def _seg_dist2(px, py, k, x, y):
    dx = px[k + 1] - px[k]
    dy = py[k + 1] - py[k]
    l2 = dx * dx + dy * dy
    t = 0.0
    if l2 > 0.0:
        t = ((x - px[k]) * dx + (y - py[k]) * dy) / l2
        t = min(max(t, 0.0), 1.0)
    qx = px[k] + t * dx - x
    qy = py[k] + t * dy - y
    return qx * qx + qy * qy, t


@njit(cache=True)
def locate(px, py, ps, turn_ahead, k, x, y, window):
    """Nearest path segment to (x, y) found by walking from segment ``k`` (at most ``window`` steps).

    Returns (segment, progress s [m], signed offset [m, left positive]); the path's heading
    there is :func:`_heading` of the segment.
    Walking locally is what keeps the match on the stretch being driven at a crossing.
    ``turn_ahead[k]`` marks segments with a corner within the look-ahead: only there can a
    small rise in distance hide a closer stretch just past the corner.
    """
    last = px.shape[0] - 2
    best, bt = _seg_dist2(px, py, k, x, y)
    # forward through ties: past a corner the incoming straight is a plateau of equal distances,
    # and the robot drives forward along its path; backward only on a strict improvement
    start = k
    steps = 0
    kk, bb, tt = k, best, bt
    while steps < window and kk < last:
        d, t = _seg_dist2(px, py, kk + 1, x, y)
        if d <= bb:
            kk, bb, tt = kk + 1, d, t
            steps += 1
            continue
        # a small bump before a corner (the robot a little outside it): look a few segments further
        if not turn_ahead[kk]:
            break
        jump = -1
        for j in range(kk + 2, min(kk + 2 + _LOOKAHEAD, last + 1)):
            d, t = _seg_dist2(px, py, j, x, y)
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
            d, t = _seg_dist2(px, py, k - 1, x, y)
            if d < best:
                best, bt, k = d, t, k - 1
                steps += 1
            else:
                break
    dx = px[k + 1] - px[k]
    dy = py[k + 1] - py[k]
    cross = dx * (y - py[k]) - dy * (x - px[k])
    l2 = dx * dx + dy * dy
    t_raw = ((x - px[k]) * dx + (y - py[k]) * dy) / l2 if l2 > 0.0 else 0.0
    if l2 > 0.0 and ((k == 0 and t_raw < 0.0) or (k == last and t_raw > 1.0)):
        # before the start or past the end: the offset from the path's end line, not from its end point
        return k, ps[k] + t_raw * (ps[k + 1] - ps[k]), cross / math.sqrt(l2)
    off = math.sqrt(best)
    if cross < 0.0:
        off = -off
    return k, ps[k] + bt * (ps[k + 1] - ps[k]), off


@njit(cache=True, inline="always")
def _heading(px, py, k):
    return math.atan2(py[k + 1] - py[k], px[k + 1] - px[k])


@njit(cache=True, inline="always")
def _coverage(p, half_width, sigma):
    """Fraction of a Gaussian sensor spot at lateral position p that falls on a stripe of this half width."""
    a = 1.0 / (sigma * _SQRT2)
    return 0.5 * (math.erf((half_width - p) * a) - math.erf((-half_width - p) * a))


@njit(cache=True, inline="always")
def _arc(x, y, th, vl, vr, dt, l):
    v = 0.5 * (vl + vr)
    dth = (vr - vl) / l * dt
    h = 0.5 * dth
    h2 = h * h
    # sin(h)/h; the series' first omitted term, h⁶/5040, is below 2e-16 for |h| < 0.01
    f = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0) if abs(h) < 0.01 else math.sin(h) / h
    c = v * dt * f
    m = th + h
    return x + c * math.cos(m), y + c * math.sin(m), th + dth


@njit(cache=True)
def _polyval(poly, degree, x):
    acc = 0.0
    for k in range(degree + 1):
        acc = acc * x + poly[k]
    return acc


@njit(cache=True)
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
def _record(r, t, x, y, th, xe, ye, the, vc_l, vc_r, vl, vr, e_a, s_a, e_s, read_l, read_r, ds, state, switches,
            on_mark, duty_l, duty_r):
    """Write one row of the recorded time series (columns: ``layout.REC_NAMES``)."""
    r[R_T] = t
    r[R_X] = x
    r[R_Y] = y
    r[R_TH] = th
    r[R_XE] = xe
    r[R_YE] = ye
    r[R_THE] = the
    r[R_VCL] = vc_l
    r[R_VCR] = vc_r
    r[R_VL] = vl
    r[R_VR] = vr
    r[R_ERR] = e_a
    r[R_S] = s_a
    r[R_ERR_SENSOR] = e_s
    r[R_READ_L] = read_l
    r[R_READ_R] = read_r
    r[R_DS] = ds
    r[R_STATE] = state
    r[R_BUMP] = float(switches)
    r[R_MARK] = 1.0 if on_mark else 0.0
    r[R_DUTY_L] = duty_l
    r[R_DUTY_R] = duty_r


@njit(cache=True)
def _is_rotation(k, seg_vl, seg_vr):
    return seg_vl[k] * seg_vr[k] < 0.0 and abs(seg_vl[k] + seg_vr[k]) < 1e-12


@njit(cache=True)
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
def _simulate_one(i, sp, rp, seed, k_init, px, py, ps, turn_ahead, node_s, node_x, node_y, node_odo, obstacles,
                  seg_t_end, seg_travel_end, seg_vl, seg_vr, poly, out, rec):
    dt = sp[DT]
    l = sp[WHEEL_BASE]
    vmax = sp[V_MAX]
    mode = int(sp[MODE])
    schedule = int(sp[SCHEDULE])
    source = int(sp[OFFSET_SOURCE])
    window = int(sp[LOCATE_WINDOW])
    n_steps = int(sp[N_STEPS])
    rec_every = int(sp[RECORD_EVERY])
    n_rec = rec.shape[1]
    n_seg = seg_vl.shape[0]
    n_marks = node_s.shape[0]
    n_obst = obstacles.shape[0]
    path_end_x = px[px.shape[0] - 1]
    path_end_y = py[py.shape[0] - 1]
    tick = sp[TICK_LENGTH]
    period = int(sp[PID_PERIOD_STEPS])
    n_win = int(sp[PID_WINDOW])
    hold = max(1, int(rp[i, HOLD_STEPS]))
    lost_steps = int(rp[i, LOST_STEPS])
    stuck_side = int(rp[i, STUCK_SIDE])
    stuck_step = int(rp[i, STUCK_STEP])
    noise_amp = rp[i, NOISE_AMP]
    kr = rp[i, KR]
    gain = 2.0 / sp[GAIN_WIDTH]

    rs = seed
    x = rp[i, X0]
    y = rp[i, Y0]
    th = rp[i, TH0]
    xe, ye, the = x, y, th
    ka = k_init[0]
    ks = k_init[1]
    ka, s_a, e_a = locate(px, py, ps, turn_ahead, ka, x, y, window)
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
    stall_steps = int(sp[STALL_STEPS])
    was_mark = False
    next_node = 1
    reanchor = sp[REANCHOR] > 0.0
    fwd = sp[SENS_FORWARD]

    for step in range(n_steps):
        if (step & 1023) == 0:
            out[i, T_END] = t  # progress, for a caller watching from another thread (final value below)
        # ---- perception --------------------------------------------------------------------------
        cth = math.cos(th)
        sth = math.sin(th)
        sx = x + sp[SENS_FORWARD] * cth
        sy = y + sp[SENS_FORWARD] * sth
        ks, s_s, e_s = locate(px, py, ps, turn_ahead, ks, sx, sy, window)
        psi = th - _heading(px, py, ks)
        lat = sp[SENS_HALF] * math.cos(psi)
        while jm < n_marks - 1 and node_s[jm] < s_s - sp[MARK_HALF_LENGTH]:
            jm += 1
        on_mark = n_marks > 0 and abs(node_s[jm] - s_s) <= sp[MARK_HALF_LENGTH]
        if on_mark:
            half_w = sp[MARK_HALF_WIDTH]
            ratio = sp[MARK_RATIO]
        else:
            half_w = sp[LINE_HALF_WIDTH]
            ratio = 1.0
        cov_l = _coverage(e_s + lat, half_w, sp[SENS_SIGMA])
        cov_r = _coverage(e_s - lat, half_w, sp[SENS_SIGMA])
        rs, n1, n2 = _normal_pair(rs)
        read_l = float(round(sp[FLOOR_L] - ratio * sp[CONTRAST_L] * cov_l + sp[READ_NOISE] * n1))
        read_r = float(round(sp[FLOOR_R] - ratio * sp[CONTRAST_R] * cov_r + sp[READ_NOISE] * n2))
        read_l = min(max(read_l, 0.0), 255.0)
        read_r = min(max(read_r, 0.0), 255.0)
        floor_seen = (read_l > sp[FLOOR_L] - sp[FLOOR_SEEN] * sp[CONTRAST_L]
                      and read_r > sp[FLOOR_R] - sp[FLOOR_SEEN] * sp[CONTRAST_R])
        n_lost = n_lost + 1 if floor_seen else 0
        bump = False
        switches = 0
        while jo < n_obst and obstacles[jo] < s_a - sp[OBSTACLE_RADIUS]:
            jo += 1
        if jo < n_obst and s_a + sp[FRONT] >= obstacles[jo] - sp[OBSTACLE_RADIUS] and abs(e_a) < 0.06:
            bump = True
            # six switches across the 10 cm front, left (bit 0) to right (bit 5); the obstacle stands on
            # the line, -e_a to the left of the robot's centre line, and is 2 × radius wide
            for b in range(6):
                lo_b = 0.05 - (b + 1) * (0.1 / 6.0)
                hi_b = lo_b + 0.1 / 6.0
                if -e_a + sp[OBSTACLE_RADIUS] > lo_b and -e_a - sp[OBSTACLE_RADIUS] < hi_b:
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
        seen_mark = (abs(read_l - (sp[FLOOR_L] - sp[MARK_RATIO] * sp[CONTRAST_L])) < 0.2 * sp[CONTRAST_L]
                     and abs(read_r - (sp[FLOOR_R] - sp[MARK_RATIO] * sp[CONTRAST_R])) < 0.2 * sp[CONTRAST_R])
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
                lead = fwd + sp[MARK_HALF_LENGTH]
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
                dm = min(max(read_l - read_r, sp[POLY_DM_MIN]), sp[POLY_DM_MAX])
                ds = -_polyval(poly, int(sp[POLY_DEGREE]), dm)  # Table 4.1's ΔS: robot left of line > 0
        elif source == 1:
            ds = -e_a
        else:
            ds = -e_s
        if state == 0:
            pg = rp[i, W_FREE_GOAL]
            pl = rp[i, W_FREE_LINE]
        elif state == 1:
            pg = rp[i, W_OBST_GOAL]
            pl = rp[i, W_OBST_LINE]
        else:  # lost (or stalled)
            pg = rp[i, W_LOST_GOAL]
            pl = rp[i, W_LOST_LINE]
        vc_l, vc_r = _command(seg, n_seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, sp[DEAD_BAND])

        if stall_steps > 0 and not done and state == 0:
            if still_steps >= stall_steps:
                state = 3  # commanded to move, not moving: stalled
        stopping = state != 0 and rp[i, STOP_ON_ALERT] > 0.0
        finishing = done and (mode == 0 or (abs(w_l) + abs(w_r) == 0.0))
        if n_rec > 0 and (step % rec_every == 0 or stopping or finishing) and k_rec < n_rec:
            _record(rec[i, k_rec], t, x, y, th, xe, ye, the, vc_l, vc_r, vl_act, vr_act, e_a, s_a, e_s, read_l,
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
        if step % hold == 0 and noise_amp > 0.0:
            rs, u1 = _uniform(rs)
            rs, u2 = _uniform(rs)
            noise_l = noise_amp * (2.0 * u1 - 1.0)
            noise_r = noise_amp * (2.0 * u2 - 1.0)
        stuck_l = stuck_side == 1 and step >= stuck_step
        stuck_r = stuck_side == 2 and step >= stuck_step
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
                    ul = (wheel_l + rp[i, BIAS_L]) * (1.0 - rp[i, SLIP_L])
                    ur = (wheel_r + rp[i, BIAS_R]) * (1.0 - rp[i, SLIP_R])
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
                    vc_l, vc_r = _command(seg, n_seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, sp[DEAD_BAND])
                    wheel_l = vc_l + noise_l
                    wheel_r = vc_r + noise_r
                vl_act = ul
                vr_act = ur
                moved = True
            else:
                moved = False
        else:
            moved = False
            if step % period == 0:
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
                    if abs(ref) < sp[DEAD_BAND]:
                        duty = 0.0
                        integ = 0.0
                        err = 0.0
                    else:
                        err = ref - meas
                        integ_new = integ + err * ctl_dt
                        duty = sp[FF_GAIN] * ref + sp[KP] * err + sp[KI] * integ_new + sp[KD] * (err - prev) / ctl_dt
                        if abs(duty) > sp[DUTY_MAX]:
                            duty = math.copysign(sp[DUTY_MAX], duty)  # saturated: hold the integrator
                        else:
                            integ = integ_new
                        duty = float(round(duty))
                    if side == 0:
                        duty_l, integ_l, prev_err_l = duty, integ, err
                    else:
                        duty_r, integ_r, prev_err_r = duty, integ, err
            cur_l, w_l = _motor_step(sp, cur_l, w_l, duty_l / sp[DUTY_MAX] * sp[SUPPLY_V], stuck_l)
            cur_r, w_r = _motor_step(sp, cur_r, w_r, duty_r / sp[DUTY_MAX] * sp[SUPPLY_V], stuck_r)
            wheel_l = w_l * sp[WHEEL_PER_MOTOR] + noise_l
            wheel_r = w_r * sp[WHEEL_PER_MOTOR] + noise_r
        if stuck_l:
            wheel_l = 0.0
        if stuck_r:
            wheel_r = 0.0
        if not moved:
            vl_act = (wheel_l + rp[i, BIAS_L]) * (1.0 - rp[i, SLIP_L])
            vr_act = (wheel_r + rp[i, BIAS_R]) * (1.0 - rp[i, SLIP_R])

        # ---- motion, encoders, dead reckoning ----------------------------------------------------
        if moved:
            enc_l += dl_sum
            enc_r += dr_sum
        else:
            x, y, th = _arc(x, y, th, vl_act, vr_act, dt, l)
            dist += abs(0.5 * (vl_act + vr_act)) * dt
            enc_l += wheel_l * dt
            enc_r += wheel_r * dt
        new_l = int(math.floor(enc_l / tick))
        new_r = int(math.floor(enc_r / tick))
        dl = (new_l - tick_l) * tick
        dr = (new_r - tick_r) * tick
        tick_l = new_l
        tick_r = new_r
        odo += abs(dl) + abs(dr)
        if abs(vl_act) + abs(vr_act) < 1e-9:
            still_steps += 1
        else:
            still_steps = 0
        if dl != 0.0 or dr != 0.0:
            xe, ye, the = _arc(xe, ye, the, dl, dr, 1.0, l)
        t += dt
        ka, s_a, e_a = locate(px, py, ps, turn_ahead, ka, x, y, window)
        ae = abs(e_a)
        if ae > max_err:
            max_err = ae
            if left_s < 0.0 and ae > sp[LINE_HALF_WIDTH]:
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
        _record(rec[i, k_rec], t, x, y, th, xe, ye, the, vc_l, vc_r, vl_act, vr_act, e_a, s_a, e_s, read_l, read_r,
                ds, state, switches, on_mark, duty_l, duty_r)
        k_rec += 1
    return k_rec  # number of records written


@njit(cache=True, parallel=True, nogil=True)
def run_batch(sp, rp, seeds, k_init, px, py, ps, turn_ahead, node_s, node_x, node_y, node_odo, obstacles, seg_t_end,
              seg_travel_end, seg_vl, seg_vr, poly, out, rec, n_written):
    """Simulate every robot of the batch (rows of ``rp``); results into ``out``, ``rec`` and ``n_written``."""
    for i in prange(rp.shape[0]):
        n_written[i] = _simulate_one(i, sp, rp, seeds[i], k_init[i], px, py, ps, turn_ahead, node_s, node_x, node_y,
                                     node_odo, obstacles, seg_t_end, seg_travel_end, seg_vl, seg_vr, poly, out, rec)
