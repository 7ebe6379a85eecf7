"""The time loop: N robots stepped independently (``prange`` over robots), one call per phase.

Each step of each robot:

1. perception — the sensors' point on the track, the two readings of the line and the node
   marks (``line_sensors``), the bump switches (``bumpers``), the state free / obstructed /
   lost (``perception``);
2. the schema controller — the planned segment, localisation at a node mark, the line offset
   ΔS, follow-goal + follow-line weighted by the state's weights (``schemas``);
3. actuation — the faults' wheel noise (``faults``); kinematic: the wheels do as commanded;
   dynamic: the PI wheel-speed loops (``speed_control``) drive the PMDC motors (``motor``);
4. motion — the exact arc of the true pose (``motion``), the encoders and the dead-reckoned
   pose (``odometry``), the lateral error against the track (``geometry``), summed for eq. 4.1's
   Δx = sqrt(Σ e² / (n (n − 1))) and its maximum (the thesis' "left the track" above half the line).

Every robot's randomness comes from its own stream (``rng``); a run does not depend on which
other robots share its batch. Times [s], lengths [m], speeds [m/s], angles [rad].
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit, prange

from . import bumpers, faults, line_laws, line_sensors, motor, perception, recovery, schemas, speed_control
from .faults import ground_speed
from .geometry import G_S, G_UX, G_UY, G_X, G_Y, LOCATE_WINDOW, locate
from .layout import MODES, OUTCOMES, SCHEDULES
from .motion import arc, arc_cs
from .odometry import count_ticks, wheels_still
from .recording import record

__all__ = ["run_batch", "perceive", "worst_error", "finish"]

_KINEMATIC = MODES.index("kinematic")
_BY_ODOMETRY = SCHEDULES.index("odometry")
_DONE, _TIMEOUT, _STALLED = (OUTCOMES.index(k) for k in ("done", "timeout", "stalled"))
#: cos θ and sin θ are carried from step to step by rotation (motion.arc_cs) and recomputed every
#: this many steps (a power of two), so that their rounding error never exceeds 1e-13
_REFRESH_MASK = 1023


@njit(cache=True, _nrt=False)
def _kinematic_timed(x, y, th, seg, t, dist, noise_l, noise_r, vc_l, vc_r, stuck_l, stuck_r, fp, seg_t_end, seg_vl,
                     seg_vr, ds, kr, gain, vmax, pg, pl, dead_band, dt, l):
    """A kinematic step on the time schedule, split where planned segments end so that each segment
    runs exactly its duration. Returns (x, y, θ, segment, distance, left and right wheel travel
    the encoders see, left and right ground speed, left and right command)."""
    n_seg = seg_t_end.shape[0]
    wheel_l = vc_l + noise_l
    wheel_r = vc_r + noise_r
    rem = dt
    tc = t
    dl_sum = 0.0
    dr_sum = 0.0
    while True:
        piece = rem
        if seg < n_seg and seg_t_end[seg] - tc < rem:
            piece = max(seg_t_end[seg] - tc, 0.0)
        ul = ground_speed(wheel_l, fp.bias_left_m_s, fp.grip_left)
        ur = ground_speed(wheel_r, fp.bias_right_m_s, fp.grip_right)
        if stuck_l:
            ul = 0.0
        if stuck_r:
            ur = 0.0
        if piece > 0.0:
            x, y, th = arc(x, y, th, ul, ur, piece, l)
            dist += abs(0.5 * (ul + ur)) * piece
            dl_sum += (0.0 if stuck_l else wheel_l) * piece
            dr_sum += (0.0 if stuck_r else wheel_r) * piece
        rem -= piece
        tc += piece
        if rem <= 1e-15 * dt:
            break
        seg += 1
        vc_l, vc_r = schemas.command(seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, dead_band)
        wheel_l = vc_l + noise_l
        wheel_r = vc_r + noise_r
    return x, y, th, seg, dist, dl_sum, dr_sum, ul, ur, vc_l, vc_r


@njit(cache=True, inline="always")
def _dynamic_wheels(sc, mp, pid_left, hist, hist_pos, tick_l, tick_r, tick_m, vc_l, vc_r, pi_l, pi_r, mot_l, mot_r,
                    stuck_l, stuck_r):
    """The dynamic robot's step: every control period the PI loops set each wheel's duty from its
    encoder speed; each motor then steps at duty × volts per duty. ``pi_*`` = (duty, integrator,
    error), ``mot_*`` = (current [A], speed [rad/s]). Returns (steps to the next control period,
    ring position, pi_l, pi_r, mot_l, mot_r)."""
    if pid_left == 0:
        pid_left = sc.period_steps
        hist_pos, meas_l, meas_r = speed_control.window_speeds(sc, hist, hist_pos, tick_l, tick_r, tick_m)
        pi_l = speed_control.pi_duty(sc, vc_l, meas_l, pi_l[1], pi_l[2])
        pi_r = speed_control.pi_duty(sc, vc_r, meas_r, pi_r[1], pi_r[2])
    mot_l = motor.motor_step(mp, mot_l[0], mot_l[1], pi_l[0] * mp.volt_per_duty, stuck_l)
    mot_r = motor.motor_step(mp, mot_r[0], mot_r[1], pi_r[0] * mp.volt_per_duty, stuck_r)
    return pid_left - 1, hist_pos, pi_l, pi_r, mot_l, mot_r


RunParams = namedtuple("RunParams", [
    "dt", "l", "vmax", "dead_band", "mode", "by_odometry", "source", "n_steps", "rec_every", "line_half_width",
    "tick_m", "stall_steps", "reanchor", "gain", "kr", "lost_steps", "stop_on_alert", "close_rotations",
    "rotation_window", "recovery", "approach"])


@njit(cache=True)
def _run_params(p, r):
    """The run's own fields of the shared record ``p`` and robot record ``r``; ``gain`` is 2/w of eq. 3.15."""
    return RunParams(p["dt_s"], p["wheel_base_m"], p["max_speed_m_s"], p["dead_band_m_s"], p["mode"],
                     p["schedule"] == _BY_ODOMETRY, p["offset_source"], p["n_steps"], p["record_every_steps"],
                     p["line_half_width_m"], p["tick_length_m"], p["stall_steps"], p["reanchor_at_marks"],
                     2.0 / p["gain_width_m"], r["k_r"], r["lost_steps"], r["stop_on_alert"], p["close_rotations"],
                     p["rotation_window_rad"], p["recovery"], p["approach_speed_m_s"])


@njit(cache=True, inline="always")
def _wheels_and_arc(rn, sc, mp, fp, x, y, th, cth, sth, dist, enc_l, enc_r, vc_l, vc_r, noise_l, noise_r, stuck_l,
                    stuck_r, pid_left, hist, hist_pos, tick_l, tick_r, pi_l, pi_r, mot_l, mot_r):
    """A step at constant wheel speeds: kinematic (the commands) or dynamic (:func:`_dynamic_wheels`),
    with the faults' noise, a stuck wheel, bias and slip; the exact arc of the true pose and the
    wheel travel the encoders see. Returns the updated pose, distance, encoder travels, ground
    speeds and the dynamic robot's state."""
    if rn.mode == _KINEMATIC:
        wheel_l = vc_l + noise_l
        wheel_r = vc_r + noise_r
    else:
        pid_left, hist_pos, pi_l, pi_r, mot_l, mot_r = _dynamic_wheels(
            sc, mp, pid_left, hist, hist_pos, tick_l, tick_r, rn.tick_m, vc_l, vc_r, pi_l, pi_r, mot_l, mot_r,
            stuck_l, stuck_r)
        wheel_l = mot_l[1] * mp.wheel_per_motor_m_per_rad + noise_l
        wheel_r = mot_r[1] * mp.wheel_per_motor_m_per_rad + noise_r
    if stuck_l:
        wheel_l = 0.0
    if stuck_r:
        wheel_r = 0.0
    vl_act = ground_speed(wheel_l, fp.bias_left_m_s, fp.grip_left)
    vr_act = ground_speed(wheel_r, fp.bias_right_m_s, fp.grip_right)
    x, y, th, cth, sth = arc_cs(x, y, th, cth, sth, vl_act, vr_act, rn.dt, rn.l)
    dist += abs(0.5 * (vl_act + vr_act)) * rn.dt
    return (x, y, th, cth, sth, dist, enc_l + wheel_l * rn.dt, enc_r + wheel_r * rn.dt, vl_act, vr_act, pid_left,
            hist_pos, pi_l, pi_r, mot_l, mot_r)


@njit(cache=True, inline="always")
def _line(rn, mk, lp, law, ds_table, read_l, read_r, floor, e_a, e_s):
    """The line as the controller has it: a node mark seen, ΔS [m] (``perception.line_offset``) and the
    offset the follow-line law makes of it (``line_laws``). Returns (mark seen, ΔS, u [m], law state)."""
    seen_mark = perception.mark_seen(mk, read_l, read_r)
    ds = perception.line_offset(rn.source, ds_table, read_l, read_r, floor, seen_mark, e_a, e_s)
    u, law = line_laws.line_law(lp, law, ds, not (floor or seen_mark))
    return seen_mark, ds, u, law


@njit(cache=True, inline="always")
def _perceive(ls, mk, bp, rs, x, y, cth, sth, ks, jm, jw, jo, n_lost, lost_steps, s_a, e_a, geo, seg_flags, node_s,
              junctions, obstacles, cov_table):
    """The perceptual step: the sensors' point on the track, their readings of the line, of the other
    lines at a junction and of the marks, the bump switches and the state. Returns (sensors' path
    segment, their offset [m], next mark, junction window, on a mark, rs, readings left and right,
    bare floor, steps on bare floor, next obstacle, closed switches, state)."""
    chords, first, windows = junctions
    sx, sy = line_sensors.sensor_point(ls, x, y, cth, sth)
    ks, s_s, e_s = locate(geo, seg_flags, ks, sx, sy, LOCATE_WINDOW)
    lat = line_sensors.lateral_half_spacing(ls, cth, sth, geo[ks, G_UX], geo[ks, G_UY])
    jm, on_mark = perception.mark_under(node_s, jm, s_s, mk.half_length_m)
    e_line = line_sensors.past_ends(e_s, s_s, geo[geo.shape[0] - 1, G_S])
    dark_l, dark_r = line_sensors.darkness(ls, cov_table, e_line, lat, on_mark)
    jw, jn = perception.junction_at(windows, jw, s_s)
    if jn >= 0:
        dark_l, dark_r = line_sensors.with_junction(ls, cov_table, chords, first[jn], first[jn + 1], sx, sy, cth, sth,
                                                    dark_l, dark_r)
    rs, read_l, read_r = line_sensors.readings(ls, rs, dark_l, dark_r)
    floor = line_sensors.floor_seen(ls, read_l, read_r)
    n_lost = n_lost + 1 if floor else 0
    jo, bump, switches = bumpers.bump_switches(bp, obstacles, jo, s_a, e_a)
    return ks, e_s, jm, jw, on_mark, rs, read_l, read_r, floor, n_lost, jo, switches, perception.robot_state(
        bump, n_lost, lost_steps)


# The time loop and everything it calls per step are compiled without numba's reference counting
# (``_nrt=False``; they allocate nothing): otherwise every call that passes an array increments and
# decrements its shared counter atomically, which was 15 % of a step on one thread, and the
# counters bounce between the cores with two.
@njit(cache=True, _nrt=False)
def _simulate_one(i, sp, rp, seed, k_init, path, plan, obstacles, ds_table, cov_table, hists, out, rec, turns):
    """Robot ``i`` of the batch from start to stop (``hists[i]``: its speed loops' encoder counts, zeros);
    returns the number of records written."""
    geo, seg_flags, node_s, node_x, node_y, node_th, node_odo, chords, first, windows = path
    seg_t_end, seg_travel_end, seg_vl, seg_vr, _ = plan
    p, r = sp[0], rp[i]
    # every parameter read once, into named tuples: the loop's stores to out/rec could alias sp/rp
    rn, ls, mk, bp, mp, sc = _run_params(p, r), line_sensors.params(p), perception.params(p), bumpers.params(p), \
        motor.params(p), speed_control.params(p)
    fp, wt, sr, lp, n_rec = faults.params(r), schemas.weights(r), recovery.params(p), line_laws.params(p), rec.shape[1]
    line_ends = first[first.shape[0] - 1] == first[first.shape[0] - 2]  # no other line at the goal
    rs, hist, ks, turns_i = seed, hists[i], k_init[1], turns[i]
    x, y, th = r["x0_m"], r["y0_m"], r["theta0_rad"]
    xe, ye, the = x, y, th
    cth, sth = math.cos(th), math.sin(th)
    ka, s_a, e_a = locate(geo, seg_flags, k_init[0], x, y, LOCATE_WINDOW)
    t = odo = odo_anchor = enc_l = enc_r = dist = max_err = sum_sq = 0.0
    jm = jw = jo = seg = tick_l = tick_r = n_err = n_lost = k_rec = hist_pos = 0
    still = (0, 0)  # steps each wheel has been commanded without an encoder tick
    hold_left = pid_left = 0  # steps until the wheel noise is drawn again, until the speed loops run again
    # PI loops (duty, integrator, error) and motors (current [A], speed [rad/s])
    pi_l, pi_r, mot_l, mot_r = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0), (0.0, 0.0)
    noise_l = noise_r = vl_act = vr_act = vc_l = vc_r = e_s = read_l = read_r = ds = 0.0
    outcome, state, switches = _TIMEOUT, 0, 0
    stop_s = left_s = left_t = -1.0
    on_mark, was_mark, next_node = False, False, 1
    srch, law = (recovery.IDLE, 0, 0, 0.0, 0.0, 0, 0.0, 0.0), line_laws.INITIAL  # the search's and the law's states
    rot = (-1, 0, 0, 0, -1, 0, -1)  # rotation held (segment, state, start ticks), rotation driven, turns, segment
    for step in range(rn.n_steps):
        if (step & _REFRESH_MASK) == 0:
            out[i]["t_end_s"] = t  # progress, for a caller watching from another thread (final value below)
            cth, sth = math.cos(th), math.sin(th)
        # ---- perception --------------------------------------------------------------------------
        ks, e_s, jm, jw, on_mark, rs, read_l, read_r, floor, n_lost, jo, switches, state = _perceive(
            ls, mk, bp, rs, x, y, cth, sth, ks, jm, jw, jo, n_lost, rn.lost_steps, s_a, e_a, geo, seg_flags, node_s,
            (chords, first, windows), obstacles, cov_table)
        # ---- schema controller -------------------------------------------------------------------
        seen_mark, ds, u, law = _line(rn, mk, lp, law, ds_table, read_l, read_r, floor, e_a, e_s)
        seg, odo, rot = schemas.next_segment(rn, seg, t, odo, plan, rot, tick_l, tick_r, not (floor or seen_mark), ds,
                                             th, geo[ks, G_UX], geo[ks, G_UY], turns_i)
        done = seg >= seg_vl.shape[0]
        new_mark, line_end = seen_mark and not was_mark, line_ends and n_lost == perception.LINE_END_STEPS
        if rn.reanchor and (new_mark or line_end) and not (rot[1] > 0 and seg == rot[0]):  # not in a held rotation
            xe, ye, the, odo, odo_anchor, next_node = perception.localise(
                mk, ls.lead_m, new_mark, line_end, xe, ye, the, odo, odo_anchor, next_node, seg,
                (node_x, node_y, node_th, node_odo), plan)
        was_mark = seen_mark
        pg, pl = schemas.state_weights(wt, state)
        vc_l, vc_r = schemas.approach(schemas.command(seg, seg_vl, seg_vr, u, rn.kr, rn.gain, rn.vmax, pg, pl,
                                                      rn.dead_band), rn.approach, next_node >= node_x.shape[0])
        if rn.recovery:
            state, vc_l, vc_r, odo, srch = recovery.recover(sr, srch, state, done, seg, plan, odo, tick_l, tick_r,
                                                            rn.tick_m, rn.l, not floor, ds, vc_l, vc_r)
        if rn.stall_steps > 0 and not done and state == perception.FREE and max(still) >= rn.stall_steps:
            state = perception.STALLED  # a wheel commanded to turn that the encoder says does not
        stopping = state != perception.FREE and rn.stop_on_alert
        finishing = done and (rn.mode == _KINEMATIC or (abs(mot_l[1]) + abs(mot_r[1]) == 0.0))
        if n_rec > 0 and (step % rn.rec_every == 0 or stopping or finishing) and k_rec < n_rec:
            record(rec, i, k_rec, t, x, y, th, xe, ye, the, vc_l, vc_r, vl_act, vr_act, e_a, s_a, e_s, read_l, read_r,
                   ds, state, switches, on_mark, pi_l[0], pi_r[0], tick_l, tick_r)
            k_rec += 1
        if stopping:
            outcome = _STALLED if state == perception.STALLED else state
            stop_s = s_a
            break
        if finishing:
            outcome = _DONE
            break
        # ---- faults and actuation ----------------------------------------------------------------
        rs, hold_left, noise_l, noise_r = faults.wheel_noise(fp, rs, hold_left, noise_l, noise_r)
        stuck_l, stuck_r = faults.stuck_wheels(fp, step)
        if rn.mode == _KINEMATIC and not rn.by_odometry:
            x, y, th, seg, dist, dl, dr, vl_act, vr_act, vc_l, vc_r = _kinematic_timed(
                x, y, th, seg, t, dist, noise_l, noise_r, vc_l, vc_r, stuck_l, stuck_r, fp, seg_t_end, seg_vl,
                seg_vr, u, rn.kr, rn.gain, rn.vmax, pg, pl, rn.dead_band, rn.dt, rn.l)
            cth, sth = math.cos(th), math.sin(th)
            enc_l, enc_r = enc_l + dl, enc_r + dr
        else:
            (x, y, th, cth, sth, dist, enc_l, enc_r, vl_act, vr_act, pid_left, hist_pos, pi_l, pi_r, mot_l,
             mot_r) = _wheels_and_arc(rn, sc, mp, fp, x, y, th, cth, sth, dist, enc_l, enc_r, vc_l, vc_r, noise_l,
                                      noise_r, stuck_l, stuck_r, pid_left, hist, hist_pos, tick_l, tick_r, pi_l, pi_r,
                                      mot_l, mot_r)
        # ---- encoders, dead reckoning, the error against the track --------------------------------
        was_l, was_r = tick_l, tick_r
        tick_l, tick_r, odo, xe, ye, the = count_ticks(enc_l, enc_r, tick_l, tick_r, rn.tick_m, odo, xe, ye, the, rn.l)
        still = wheels_still(still, vc_l, vc_r, tick_l == was_l, tick_r == was_r)
        t += rn.dt
        ka, s_a, e_a = locate(geo, seg_flags, ka, x, y, LOCATE_WINDOW)
        max_err, left_s, left_t = _worst_error(e_a, s_a, t, max_err, left_s, left_t, rn.line_half_width)
        sum_sq += e_a * e_a
        n_err += 1

    _finish(out[i], geo, max_err, sum_sq, n_err, t, dist, outcome, s_a, x, y, th, xe, ye, the, stop_s, left_s, left_t,
            rot[5])
    if n_rec > 0 and k_rec < n_rec and outcome == _TIMEOUT:
        # timed out: the final state, so that a recording always ends where the run did
        record(rec, i, k_rec, t, x, y, th, xe, ye, the, vc_l, vc_r, vl_act, vr_act, e_a, s_a, e_s, read_l, read_r,
               ds, state, switches, on_mark, pi_l[0], pi_r[0], tick_l, tick_r)
        k_rec += 1
    return k_rec


@njit(cache=True, inline="always")
def _worst_error(e_a, s_a, t, max_err, left_s, left_t, line_half_width):
    """The largest |lateral error| [m] so far, and where and when it first exceeded half the line width."""
    ae = abs(e_a)
    if ae > max_err:
        max_err = ae
        if left_s < 0.0 and ae > line_half_width:
            return ae, s_a, t
    return max_err, left_s, left_t


@njit(cache=True, _nrt=False)
def _finish(o, geo, max_err, sum_sq, n_err, t, dist, outcome, s_a, x, y, th, xe, ye, the, stop_s, left_s, left_t,
            turns_done):
    """Write a robot's ``layout.RESULT`` record ``o``."""
    o["turns_done"] = turns_done
    o["max_error_m"], o["sum_sq_error_m2"], o["n_samples"], o["t_end_s"] = max_err, sum_sq, n_err, t
    o["distance_m"], o["outcome"], o["final_progress_m"] = dist, outcome, s_a
    o["goal_distance_m"] = math.hypot(x - geo[geo.shape[0] - 1, G_X], y - geo[geo.shape[0] - 1, G_Y])
    o["x_end_m"], o["y_end_m"], o["theta_end_rad"] = x, y, th
    o["x_est_end_m"], o["y_est_end_m"], o["theta_est_end_rad"] = xe, ye, the
    o["stop_progress_m"] = stop_s if stop_s >= 0.0 else s_a
    o["left_progress_m"], o["left_time_s"] = left_s, left_t


@njit(cache=True, parallel=True, nogil=True)
def run_batch(sp, rp, seeds, k_init, path, plan, obstacles, ds_values, cov_table, hists, out, rec, n_written, turns):
    """Simulate every robot of the batch (records of ``rp``).

    ``sp`` is one ``layout.SHARED`` record, ``rp`` and ``out`` one ``layout.ROBOT`` and
    ``layout.RESULT`` record per robot, ``rec`` (N, K) ``layout.RECORD`` rows; ``seeds`` the robots'
    stream states; ``k_init`` (N, 2) the path segments nearest the axle and the sensors at the start;
    ``path`` = (geometry rows, segment flags, node marks' arc lengths, x, y, track heading, planned
    odometry at each, the junctions' other lines as chord rows, where each node's start, and the stretches
    of the path near them (from, to [m], node));
    ``plan`` = (segment end times, wheel travel at segment ends, left and right wheel speeds, rotations
    that may close on the line);
    ``obstacles`` their sorted arc lengths; ``ds_values`` ΔS [m] for every ΔM (``perception.delta_s_table``);
    ``cov_table`` the sensors' coverage tables; ``hists`` (N, 2, control window + 1) zeros, the speed loops' encoder counts.
    Writes ``out``, ``rec``, the rows written per robot ``n_written`` and ``turns`` (N, R): each
    rotation in place's end-heading error [rad] (NaN-filled by the caller; R ≥ the plan's rotations).
    """
    # a copy made here: the compiler then knows that no store to out or rec can change it (an array
    # passed in could alias them), and keeps its loads out of the way; 5 % of a step at N = 400
    ds_table = ds_values.copy()
    for i in prange(rp.shape[0]):
        n_written[i] = _simulate_one(i, sp, rp, seeds[i], k_init[i], path, plan, obstacles, ds_table, cov_table,
                                     hists, out, rec, turns)


# The plant (``kernel.plant``) calls these three too. Public aliases rather than renamed functions:
# numba names the compiled code after the function, and renaming them moved the time loop's
# machine code enough to cost 5 % of a step (factory B → K, N = 400, one thread).
perceive, worst_error, finish = _perceive, _worst_error, _finish

