"""Actuation: the wheels, kinematic or dynamic, the faults, the exact arc, the encoders and the dead reckoning.

The time loop's third phase (``step``), and the plant's (``plant``): the faults' wheel noise and a
stuck wheel (``faults``); kinematic, the wheels do as commanded (on the time schedule a step is
split where planned segments end); dynamic, the PI wheel-speed loops (``speed_control``) set the
duties of the PMDC motors (``motor``); then bias and slip, the exact arc of the true pose
(``motion``), the wheel travel the encoders count and the dead-reckoned pose (``odometry``).
Speeds [m/s], lengths [m].
"""

from __future__ import annotations

import math

from numba import njit

from . import faults, motor, schemas, speed_control
from .faults import ground_speed
from .motion import arc_pose
from .odometry import count_ticks, wheels_still
from .state import Control, Drive, Pose, Robot, Senses, Wheels

__all__ = ["act", "roll", "motors", "motor_wheels", "faulted", "encoders", "commanded", "rolled"]


@njit(cache=True, forceinline=True, _nrt=False)
def commanded(w, vc_l, vc_r):
    """``w`` (a ``state.Wheels``) with the commands (V_L, V_R) [m/s]."""
    return Wheels(
        w.enc_left_m,
        w.enc_right_m,
        w.tick_left,
        w.tick_right,
        w.still_left,
        w.still_right,
        w.noise_hold,
        w.noise_left_m_s,
        w.noise_right_m_s,
        vc_l,
        vc_r,
        w.ground_left_m_s,
        w.ground_right_m_s,
        w.distance_m,
    )


@njit(cache=True, forceinline=True, _nrt=False)
def rolled(w, enc_l, enc_r, ground, cmd, dist):
    """``w`` with the encoder travels [m], the ground speeds and the commands (left, right) [m/s], the distance [m]."""
    return Wheels(
        enc_l,
        enc_r,
        w.tick_left,
        w.tick_right,
        w.still_left,
        w.still_right,
        w.noise_hold,
        w.noise_left_m_s,
        w.noise_right_m_s,
        cmd[0],
        cmd[1],
        ground[0],
        ground[1],
        dist,
    )


@njit(cache=True, forceinline=True, _nrt=False)
def _kinematic_timed(pr, plan, pose, w, seg, t, stuck, law):
    """A kinematic step on the time schedule, split where planned segments end so that each segment
    runs exactly its duration; ``law`` = (the law's offset u [m], (P_goal, P_line)) recomputes the
    commands of the next segment. Returns (pose, wheels, segment)."""
    rn, fp = pr.run, pr.faults
    seg_t_end, _, seg_vl, seg_vr, _ = plan
    stuck_l, stuck_r = stuck
    n_seg = seg_t_end.shape[0]
    vc_l, vc_r = w.cmd_left_m_s, w.cmd_right_m_s
    wheel_l = vc_l + w.noise_left_m_s
    wheel_r = vc_r + w.noise_right_m_s
    x, y, th = pose.x_m, pose.y_m, pose.theta_rad
    rem, tc, dist = rn.dt, t, w.distance_m
    dl_sum = dr_sum = ul = ur = 0.0
    while True:
        piece = rem
        if seg < n_seg and seg_t_end[seg] - tc < rem:
            piece = max(seg_t_end[seg] - tc, 0.0)
        ul = 0.0 if stuck_l else ground_speed(wheel_l, fp.bias_left_m_s, fp.grip_left)
        ur = 0.0 if stuck_r else ground_speed(wheel_r, fp.bias_right_m_s, fp.grip_right)
        if piece > 0.0:
            end = arc_pose(Pose(x, y, th, math.cos(th), math.sin(th)), ul, ur, piece, rn.l)
            x, y, th = end.x_m, end.y_m, end.theta_rad
            dist += abs(0.5 * (ul + ur)) * piece
            dl_sum += (0.0 if stuck_l else wheel_l) * piece
            dr_sum += (0.0 if stuck_r else wheel_r) * piece
        rem -= piece
        tc += piece
        if rem <= 1e-15 * rn.dt:
            break
        seg += 1
        vc_l, vc_r = schemas.command(rn, seg_vl, seg_vr, seg, law[0], law[1])
        wheel_l = vc_l + w.noise_left_m_s
        wheel_r = vc_r + w.noise_right_m_s
    w = rolled(w, w.enc_left_m + dl_sum, w.enc_right_m + dr_sum, (ul, ur), (vc_l, vc_r), dist)
    return Pose(x, y, th, math.cos(th), math.sin(th)), w, seg


@njit(cache=True, forceinline=True, _nrt=False)
def _speed_loops(pr, hist, w, drive):
    """Every control period the PI loops set each wheel's duty from its encoder speed (``hist``: the
    ring of encoder counts). Returns the ``state.Drive``."""
    sc = pr.speed
    period, pos, pi_l, pi_r = drive.period_left, drive.window_pos, drive.pi_left, drive.pi_right
    if period == 0:
        period = sc.period_steps
        pos, meas_l, meas_r = speed_control.window_speeds(sc, hist, pos, w.tick_left, w.tick_right, pr.run.tick_m)
        pi_l = speed_control.pi_duty(sc, w.cmd_left_m_s, meas_l, pi_l[1], pi_l[2])
        pi_r = speed_control.pi_duty(sc, w.cmd_right_m_s, meas_r, pi_r[1], pi_r[2])
    return Drive(period - 1, pos, pi_l, pi_r, drive.motor_left, drive.motor_right)


@njit(cache=True, forceinline=True, _nrt=False)
def motors(pr, drive, stuck):
    """Each motor one step at its duty × volts per duty (a ``stuck`` (left, right) rotor does not
    turn). Returns the ``state.Drive``."""
    mp = pr.motor
    mot_l, mot_r = drive.motor_left, drive.motor_right
    mot_l = motor.motor_step(mp, mot_l[0], mot_l[1], drive.pi_left[0] * mp.volt_per_duty, stuck[0])
    mot_r = motor.motor_step(mp, mot_r[0], mot_r[1], drive.pi_right[0] * mp.volt_per_duty, stuck[1])
    return Drive(drive.period_left, drive.window_pos, drive.pi_left, drive.pi_right, mot_l, mot_r)


@njit(cache=True, forceinline=True, _nrt=False)
def roll(pr, pose, w, wheel, stuck):
    """A step at the wheels' rim speeds ``wheel`` (left, right) [m/s] (0 for a ``stuck`` wheel), with
    the faults' bias and slip: the exact arc of the true pose, the distance, the wheel travel the
    encoders see. Returns (pose, wheels)."""
    rn, fp = pr.run, pr.faults
    wheel_l = 0.0 if stuck[0] else wheel[0]
    wheel_r = 0.0 if stuck[1] else wheel[1]
    vl_act = ground_speed(wheel_l, fp.bias_left_m_s, fp.grip_left)
    vr_act = ground_speed(wheel_r, fp.bias_right_m_s, fp.grip_right)
    pose = arc_pose(pose, vl_act, vr_act, rn.dt, rn.l)
    dist = w.distance_m + abs(0.5 * (vl_act + vr_act)) * rn.dt
    w = rolled(
        w,
        w.enc_left_m + wheel_l * rn.dt,
        w.enc_right_m + wheel_r * rn.dt,
        (vl_act, vr_act),
        (w.cmd_left_m_s, w.cmd_right_m_s),
        dist,
    )
    return pose, w


@njit(cache=True, forceinline=True, _nrt=False)
def _wheels(mp, timed, pr, sc, hist, parts, stuck, law):
    """The wheels' step: dynamic (motor parameters ``mp``), the speed loops and the motors; kinematic, as
    commanded, on the time schedule (``timed``) split where planned segments end. ``mp`` and ``timed``
    are None where the run does not use them (``start.variant``), and that code is not compiled.
    ``parts`` = (pose, wheels, drive, segment, time [s]); returns (pose, wheels, drive, segment)."""
    pose, w, drive, seg, t = parts
    if mp is not None:
        drive = motors(pr, _speed_loops(pr, hist, w, drive), stuck)
        pose, w = roll(pr, pose, w, motor_wheels(mp, drive, w), stuck)
        return pose, w, drive, seg
    if timed is None:
        pose, w = roll(pr, pose, w, (w.cmd_left_m_s + w.noise_left_m_s, w.cmd_right_m_s + w.noise_right_m_s), stuck)
        return pose, w, drive, seg
    pose, w, seg = _kinematic_timed(pr, sc.plan, pose, w, seg, t, stuck, law)
    return pose, w, drive, seg


@njit(cache=True, forceinline=True, _nrt=False)
def motor_wheels(mp, drive, w):
    """The wheels' rim speeds (left, right) [m/s] the motors turn them at, with the faults' noise."""
    k = mp.wheel_per_motor_m_per_rad
    return drive.motor_left[1] * k + w.noise_left_m_s, drive.motor_right[1] * k + w.noise_right_m_s


@njit(cache=True, forceinline=True, _nrt=False)
def faulted(pr, senses, w, step):
    """The faults at time step ``step``: the wheel noise, drawn anew from the robot's stream when its hold
    is over, and the stuck wheels. Returns (senses with the stream moved on, wheels, stuck (left, right))."""
    rs, hold, noise_l, noise_r = faults.wheel_noise(
        pr.faults, senses.stream, w.noise_hold, w.noise_left_m_s, w.noise_right_m_s
    )
    w = Wheels(
        w.enc_left_m,
        w.enc_right_m,
        w.tick_left,
        w.tick_right,
        w.still_left,
        w.still_right,
        hold,
        noise_l,
        noise_r,
        w.cmd_left_m_s,
        w.cmd_right_m_s,
        w.ground_left_m_s,
        w.ground_right_m_s,
        w.distance_m,
    )
    senses = Senses(
        rs,
        senses.read_left,
        senses.read_right,
        senses.floor,
        senses.off_line_steps,
        senses.on_mark,
        senses.was_mark,
        senses.switches,
        senses.state,
    )
    return senses, w, faults.stuck_wheels(pr.faults, step)


@njit(cache=True, forceinline=True, _nrt=False)
def encoders(pr, w, est):
    """The encoders' whole ticks of the wheel travels, the dead reckoning they move, and the steps each
    commanded wheel has gone without a tick. Returns (wheels, est)."""
    rn = pr.run
    tick_l, tick_r, est = count_ticks(w, est, rn.tick_m, rn.l)
    still_l, still_r = wheels_still(
        (w.still_left, w.still_right), w.cmd_left_m_s, w.cmd_right_m_s, tick_l == w.tick_left, tick_r == w.tick_right
    )
    w = Wheels(
        w.enc_left_m,
        w.enc_right_m,
        tick_l,
        tick_r,
        still_l,
        still_r,
        w.noise_hold,
        w.noise_left_m_s,
        w.noise_right_m_s,
        w.cmd_left_m_s,
        w.cmd_right_m_s,
        w.ground_left_m_s,
        w.ground_right_m_s,
        w.distance_m,
    )
    return w, est


@njit(cache=True, forceinline=True, _nrt=False)
def act(pr, sc, lg, rb, law):
    """Actuation: the faults' wheel noise and stuck wheels, then the wheels (kinematic: as commanded;
    dynamic: the speed loops and the motors), the arc, the encoders and the dead reckoning.
    ``law`` = (u [m], (P_goal, P_line)) for a kinematic step that crosses into the next segment."""
    pose, est, place, senses, w, drive, ctl, run = rb
    senses, w, stuck = faulted(pr, senses, w, run.step)
    pose, w, drive, seg = _wheels(
        pr.motor, pr.timed, pr, sc, lg.hist, (pose, w, drive, ctl.segment, run.t_s), stuck, law
    )
    w, est = encoders(pr, w, est)
    ctl = Control(seg, ctl.delta_s_m, ctl.rotation, ctl.search, ctl.law)
    return Robot(pose, est, place, senses, w, drive, ctl, run)
