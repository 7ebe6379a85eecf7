"""The time loop: N robots stepped independently (threads over parts of the batch), one call per phase.

Each step of each robot (a ``state.Robot``: named groups, see ``state``):

1. perception (:func:`perceive`) — the sensors' point on the track, the two readings of the line
   and the node marks (``line_sensors``), the bump switches (``bumpers``), the state free /
   obstructed / lost (``perception``);
2. the schema controller (:func:`control`) — the line offset ΔS, the planned segment,
   localisation at a node mark, follow-goal + follow-line weighted by the state's weights
   (``schemas``), the lost-line search (``recovery``);
3. actuation (:func:`act`) — the faults' wheel noise (``faults``); kinematic: the wheels do as
   commanded; dynamic: the PI wheel-speed loops (``speed_control``) drive the PMDC motors
   (``motor``); the exact arc of the true pose (``motion``), the encoders and the dead-reckoned
   pose (``odometry``);
4. the score (:func:`score`) — the lateral error against the track (``geometry``), summed for
   eq. 4.1's Δx = sqrt(Σ e² / (n (n − 1))) and its maximum (the thesis' "left the track" above
   half the line).

:func:`run_batch` advances every robot of a batch up to a step and stops; the robots' state stays
in their ``state.STATE`` records between calls, so that a run cut into windows is the run made
in one. Every robot's randomness comes from its own stream (``rng``); a run does not depend on
which other robots share its batch. Times [s], lengths [m], speeds [m/s], angles [rad].
"""

from __future__ import annotations

import math

from numba import njit

from . import bumpers, line_laws, line_sensors, perception, recovery, schemas, state
from .actuation import act, commanded
from .geometry import G_S, G_UX, G_UY, G_X, G_Y, LOCATE_WINDOW, locate
from .layout import MODES, OUTCOMES
from .odometry import is_rotation
from .recording import record
from .start import Logs, params, scene
from .state import Control, Estimate, Place, Pose, Robot, Run, Senses

__all__ = ["run_batch", "perceive", "control", "act", "score", "finish"]

_KINEMATIC = MODES.index("kinematic")
_DONE, _TIMEOUT, _STALLED = (OUTCOMES.index(k) for k in ("done", "timeout", "stalled"))
#: cos θ and sin θ are carried from step to step by rotation (``motion.arc_pose``) and recomputed every
#: this many steps (a power of two), so that their rounding error never exceeds 1e-13
_REFRESH_MASK = 1023


@njit(cache=True, forceinline=True, _nrt=False)
def _follow(lp, st, ds, seen):
    """``line_laws.line_law``, or the P law (ΔS itself) when the run has no law of its own (``lp`` None)."""
    if lp is None:
        return ds, st
    return line_laws.line_law(lp, st, ds, seen)


@njit(cache=True, forceinline=True, _nrt=False)
def _recover(sr, rn, plan, ctl, wheels, odo, senses, done):
    """``recovery.recover``, or nothing when the run has no lost-line search (``sr`` None)."""
    if sr is None:
        return senses.state, wheels.cmd_left_m_s, wheels.cmd_right_m_s, odo, ctl.search
    return recovery.recover(sr, rn, plan, ctl, wheels, odo, senses, done)


@njit(cache=True, forceinline=True, _nrt=False)
def perceive(pr, sc, pose, place, senses):
    """The perceptual step: the sensors' point on the track, their readings of the line, of the other
    lines at a junction and of the marks, the bump switches and the state. Returns (place, senses)."""
    ls, mk, geo = pr.sensors, pr.marks, sc.geo
    chords, first, windows = sc.junctions
    sx, sy = line_sensors.sensor_point(ls, pose.x_m, pose.y_m, pose.cos_theta, pose.sin_theta)
    ks, s_s, e_s = locate(geo, sc.seg_flags, place.k_sensors, sx, sy, LOCATE_WINDOW, pose.cos_theta, pose.sin_theta)
    lat = line_sensors.lateral_half_spacing(ls, pose.cos_theta, pose.sin_theta, geo[ks, G_UX], geo[ks, G_UY])
    jm, on_mark = perception.mark_under(sc.node_s, place.next_mark, s_s, mk.half_length_m)
    e_line = line_sensors.past_ends(e_s, s_s, geo[geo.shape[0] - 1, G_S])
    dark_l, dark_r = line_sensors.darkness(ls, sc.cov_table, e_line, lat, on_mark)
    jw, jn = perception.junction_at(windows, place.junction, s_s)
    if jn >= 0:
        dark_l, dark_r = line_sensors.with_junction(
            ls, sc.cov_table, chords, (first[jn], first[jn + 1]), (sx, sy), pose, (dark_l, dark_r)
        )
    rs, read_l, read_r = line_sensors.readings(ls, senses.stream, dark_l, dark_r)
    floor = line_sensors.floor_seen(ls, read_l, read_r)
    n_lost = senses.off_line_steps + 1 if floor else 0
    jo, bump, switches = bumpers.bump_switches(
        pr.bumpers, sc.obstacles, place.next_obstacle, place.progress_m, place.error_m
    )
    return (
        Place(place.k_axle, place.progress_m, place.error_m, ks, e_s, jm, jw, jo),
        Senses(
            rs,
            read_l,
            read_r,
            floor,
            n_lost,
            on_mark,
            senses.was_mark,
            switches,
            perception.robot_state(bump, n_lost, pr.run.lost_steps),
        ),
    )


@njit(cache=True, forceinline=True, _nrt=False)
def control(pr, sc, lg, rb):
    """The schema controller: ΔS and the follow-line law (``line_laws``), the planned segment, the
    localisation at a mark or the line's end, the weighted commands, the lost-line search and the
    stall alert. Returns (robot, the law's offset u [m], (P_goal, P_line), plan done)."""
    pose, est, place, senses, wheels, drive, ctl, run = rb
    rn, mk, plan = pr.run, pr.marks, sc.plan
    floor, read_l, read_r = senses.floor, senses.read_left, senses.read_right
    seen_mark = perception.mark_seen(mk, read_l, read_r)
    ds = perception.line_offset(
        rn.source, sc.ds_table, read_l, read_r, floor, seen_mark, place.error_m, place.sensor_error_m
    )
    u, law = _follow(pr.law, ctl.law, ds, not (floor or seen_mark))
    ks = place.k_sensors
    ctl, est = schemas.next_segment(
        rn,
        plan,
        Control(ctl.segment, ds, ctl.rotation, ctl.search, law),
        wheels,
        est,
        run.t_s,
        not (floor or seen_mark),
        (lg.turns, pose.theta_rad, sc.geo[ks, G_UX], sc.geo[ks, G_UY]),
    )
    seg, rot = ctl.segment, ctl.rotation
    done = seg >= plan[2].shape[0]
    senses = Senses(
        senses.stream,
        read_l,
        read_r,
        floor,
        senses.off_line_steps,
        senses.on_mark,
        senses.was_mark,
        senses.switches,
        perception.turning_state(senses.state, not done and is_rotation(seg, plan[2], plan[3])),
    )
    new_mark = seen_mark and not senses.was_mark
    line_end = sc.line_ends and senses.off_line_steps == perception.LINE_END_STEPS
    if rn.reanchor and (new_mark or line_end) and not (rot[1] > 0 and seg == rot[0]):  # not in a held rotation
        est = perception.localise(mk, pr.sensors.lead_m, new_mark, line_end, est, seg, sc.nodes, plan)
    weights = schemas.state_weights(pr.weights, senses.state)
    vc_l, vc_r = schemas.approach(
        schemas.command(rn, plan[2], plan[3], seg, u, weights), rn.approach, est.next_node >= sc.nodes[0].shape[0]
    )
    wheels = commanded(wheels, vc_l, vc_r)
    st, vc_l, vc_r, odo, srch = _recover(pr.search, rn, plan, ctl, wheels, est.odometry_m, senses, done)
    wheels = commanded(wheels, vc_l, vc_r)
    if (
        rn.stall_steps > 0
        and not done
        and st == perception.FREE
        and max(wheels.still_left, wheels.still_right) >= rn.stall_steps
    ):
        st = perception.STALLED  # a wheel commanded to turn that the encoder says does not
    senses = Senses(
        senses.stream, read_l, read_r, floor, senses.off_line_steps, senses.on_mark, seen_mark, senses.switches, st
    )
    est = Estimate(est.x_m, est.y_m, est.theta_rad, odo, est.anchor_m, est.next_node)
    ctl = Control(seg, ds, rot, srch, law)
    return Robot(pose, est, place, senses, wheels, drive, ctl, run), u, weights, done


@njit(cache=True, forceinline=True, _nrt=False)
def score(pr, sc, pose, place, run):
    """The step's end: the time, the axle's place on the track and its lateral error, summed for
    eq. 4.1, the largest so far and where and when it first exceeded half the line width. Returns
    (place, run)."""
    rn = pr.run
    t = run.t_s + rn.dt
    ka, s_a, e_a = locate(
        sc.geo, sc.seg_flags, place.k_axle, pose.x_m, pose.y_m, LOCATE_WINDOW, pose.cos_theta, pose.sin_theta
    )
    max_err, left_s, left_t = run.max_error_m, run.left_s_m, run.left_t_s
    ae = abs(e_a)
    if ae > max_err:
        max_err = ae
        if left_s < 0.0 and ae > rn.line_half_width:
            left_s, left_t = s_a, t
    place = Place(
        ka, s_a, e_a, place.k_sensors, place.sensor_error_m, place.next_mark, place.junction, place.next_obstacle
    )
    return place, Run(
        run.step + 1,
        t,
        max_err,
        run.sum_sq_m2 + e_a * e_a,
        run.n_samples + 1,
        left_s,
        left_t,
        run.n_records,
        run.outcome,
        run.stop_s_m,
        run.ended,
    )


@njit(cache=True, forceinline=True, _nrt=False)
def _ended(run, n_records, outcome, stop_s):
    """``run`` with ``n_records`` rows recorded and ``outcome``: ended unless it is the timeout (the
    outcome a run has until it stops), stopped at progress ``stop_s`` [m]."""
    return Run(
        run.step,
        run.t_s,
        run.max_error_m,
        run.sum_sq_m2,
        run.n_samples,
        run.left_s_m,
        run.left_t_s,
        n_records,
        outcome,
        stop_s,
        outcome != _TIMEOUT,
    )


@njit(cache=True, forceinline=True, _nrt=False)
def _step(pr, sc, lg, rb):
    """One step of the robot ``rb``: perceive, control, record, stop or act and score."""
    pose, est, place, senses, wheels, drive, ctl, run = rb
    rn = pr.run
    if (run.step & _REFRESH_MASK) == 0:
        lg.out["t_end_s"] = run.t_s  # progress, for a caller watching from another thread (final value below)
        pose = Pose(pose.x_m, pose.y_m, pose.theta_rad, math.cos(pose.theta_rad), math.sin(pose.theta_rad))
    place, senses = perceive(pr, sc, pose, place, senses)
    rb, u, weights, done = control(pr, sc, lg, Robot(pose, est, place, senses, wheels, drive, ctl, run))
    state_now = rb.senses.state
    stopping = state_now != perception.FREE and rn.stop_on_alert
    finishing = done and (rn.mode == _KINEMATIC or (abs(drive.motor_left[1]) + abs(drive.motor_right[1]) == 0.0))
    n_rec = run.n_records
    if lg.rec.shape[0] > 0 and (run.step % rn.rec_every == 0 or stopping or finishing) and n_rec < lg.rec.shape[0]:
        record(lg.rec[n_rec], rb)
        n_rec += 1
    if stopping:
        outcome = _STALLED if state_now == perception.STALLED else state_now
        return Robot(
            rb.pose,
            rb.est,
            rb.place,
            rb.senses,
            rb.wheels,
            rb.drive,
            rb.ctl,
            _ended(run, n_rec, outcome, place.progress_m),
        )
    if finishing:
        return Robot(
            rb.pose, rb.est, rb.place, rb.senses, rb.wheels, rb.drive, rb.ctl, _ended(run, n_rec, _DONE, run.stop_s_m)
        )
    rb = act(
        pr,
        sc,
        lg,
        Robot(
            rb.pose,
            rb.est,
            rb.place,
            rb.senses,
            rb.wheels,
            rb.drive,
            rb.ctl,
            _ended(run, n_rec, _TIMEOUT, run.stop_s_m),
        ),
        (u, weights),
    )
    place, run = score(pr, sc, rb.pose, rb.place, rb.run)
    return Robot(rb.pose, rb.est, place, rb.senses, rb.wheels, rb.drive, rb.ctl, run)


@njit(cache=True, _nrt=False)
def finish(o, geo, rb):
    """Write a robot's ``layout.RESULT`` record ``o`` from its state ``rb`` (a ``state.Robot``)."""
    pose, est, run = rb.pose, rb.est, rb.run
    o["turns_done"] = rb.ctl.rotation[5]
    o["max_error_m"], o["sum_sq_error_m2"], o["n_samples"], o["t_end_s"] = (
        run.max_error_m,
        run.sum_sq_m2,
        run.n_samples,
        run.t_s,
    )
    o["distance_m"], o["outcome"], o["final_progress_m"] = rb.wheels.distance_m, run.outcome, rb.place.progress_m
    o["goal_distance_m"] = math.hypot(pose.x_m - geo[geo.shape[0] - 1, G_X], pose.y_m - geo[geo.shape[0] - 1, G_Y])
    o["x_end_m"], o["y_end_m"], o["theta_end_rad"] = pose.x_m, pose.y_m, pose.theta_rad
    o["x_est_end_m"], o["y_est_end_m"], o["theta_est_end_rad"] = est.x_m, est.y_m, est.theta_rad
    o["stop_progress_m"] = run.stop_s_m if run.stop_s_m >= 0.0 else rb.place.progress_m
    o["left_progress_m"], o["left_time_s"] = run.left_s_m, run.left_t_s


# The time loop and everything it calls per step are compiled without numba's reference counting
# (``_nrt=False``; they allocate nothing): otherwise every call that passes an array increments and
# decrements its shared counter atomically, and the counters bounce between the cores with two.
@njit(cache=True, _nrt=False)
def _advance(pr, sc, lg, s, until):
    """Robot ``s`` (its ``state.STATE`` record) stepped up to step ``until`` or its end; at its end its
    result is written and, when it ran out of time, a last row recorded where it stopped."""
    rb = state.load(s)
    if rb.run.ended:
        return
    for _ in range(rb.run.step, min(until, pr.run.n_steps)):
        rb = _step(pr, sc, lg, rb)
        if rb.run.ended:
            break
    if not rb.run.ended and rb.run.step >= pr.run.n_steps:  # out of time
        run = rb.run
        if run.n_records < lg.rec.shape[0]:
            record(lg.rec[run.n_records], rb)  # so that a recording always ends where the run did
        rb = Robot(
            rb.pose,
            rb.est,
            rb.place,
            rb.senses,
            rb.wheels,
            rb.drive,
            rb.ctl,
            Run(
                run.step,
                run.t_s,
                run.max_error_m,
                run.sum_sq_m2,
                run.n_samples,
                run.left_s_m,
                run.left_t_s,
                min(run.n_records + 1, lg.rec.shape[0]),
                _TIMEOUT,
                run.stop_s_m,
                True,
            ),
        )
    if rb.run.ended:
        finish(lg.out, sc.geo, rb)
    state.store(s, rb)


@njit(cache=True, nogil=True)
def run_batch(sp, rp, path, plan, tables, st, logs, window):
    """Advance robots ``lo`` … ``hi − 1`` of the batch (records of ``rp``) up to step ``until`` (or their
    end), ``window`` = (lo, hi, until). It releases the GIL: threads advance parts of a batch side
    by side (``simulation.engine``).

    ``sp`` is one ``layout.SHARED`` record, ``rp`` one ``layout.ROBOT`` record per robot and ``st``
    their ``state.STATE`` records (:func:`at_rest`); ``path`` = (geometry rows, segment flags,
    node marks' arc lengths, x, y, track heading, planned odometry at each, the junctions' other lines
    as chord rows, where each node's start, and the stretches of the path near them (from, to [m],
    node)); ``plan`` = (segment end times, wheel travel at segment ends, left and right wheel speeds,
    rotations that may close on the line); ``tables`` = (obstacles (N, M): each robot's obstacles'
    sorted arc lengths, +inf past the last; ΔS [m] for every ΔM (``perception.delta_s_table``); the
    sensors' coverage tables; the run's parts, :func:`variant`); ``logs`` = (``hists`` (N, 2,
    control window + 1), the speed loops' encoder counts, zeros at the start; ``out`` one
    ``layout.RESULT`` record per robot, written at its end; ``rec`` (N, K) ``layout.RECORD`` rows
    (``STATE.n_records`` of them written); ``turns`` (N, R): each rotation in place's end-heading
    error [rad], NaN-filled by the caller, R ≥ the plan's rotations).
    """
    obstacles, ds_values, cov_table, parts = tables
    hists, out, rec, turns = logs
    # a copy made here: the compiler then knows that no store to out or rec can change it (an array
    # passed in could alias them), and keeps its loads out of the way
    ds_table = ds_values.copy()
    lo, hi, until = window
    for i in range(lo, hi):
        _advance(
            params(sp[0], rp[i], parts),
            scene(path, plan, obstacles[i], ds_table, cov_table),
            Logs(out[i], rec[i], turns[i], hists[i]),
            st[i],
            until,
        )
