"""The robot without its controller: the plant a controller outside the kernel closes the loop on.

The hardware-in-the-loop run (``topotrack.firmware.hil``) steps a simulated ATmega8 running the
firmware and this plant in turn, every millisecond: :func:`sense` gives what the chip's inputs
read at the robot's pose (the two line readings, the bump switches, the encoder counts), the
chip answers with two PWM duties, and :func:`move` drives the motors with them (faults, PMDC
motors, the exact arc, encoders, the lateral error). Both call the time loop's own phases
(``step.perceive``, ``actuation.faulted``, ``motors``, ``roll``, ``encoders``, ``step.score``), so the
plant is the simulator's robot.

The plant's state is the simulator's: one ``state.STATE`` record (:func:`new_state`), which a
caller keeps between calls and reads by field name (``reading_left``, ``tick_right``, ``x_m`` …).
The arguments ``sp``, ``rp``, ``path``, ``plan`` and ``tables`` are ``step.run_batch``'s, for a
batch of one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import state
from .actuation import encoders, faulted, motor_wheels, motors, roll
from .recording import record
from .start import at_rest, params, scene
from .state import Control, Drive, Estimate, Pose, Robot, Run, Senses, Wheels
from .step import finish, perceive, score

__all__ = ["new_state", "sense", "move", "log", "end"]

_REFRESH_MASK = 1023
#: the kernel's parts the plant uses (``start.variant``): its motors; the controller is outside
_PLANT = (True, None, None, None)


def new_state(rp: np.ndarray, seed: np.ndarray, k_init: tuple[int, int], path: tuple) -> np.ndarray:
    """The plant at rest at robot record ``rp[0]``'s start pose, with random stream state ``seed[0]``;
    ``k_init`` the path segments nearest the axle and the sensors (``packing.start_segments``)."""
    return at_rest(rp[:1], np.asarray(seed, dtype=np.uint64)[:1], np.array([k_init], dtype=np.int64), path[0], path[1])


@njit(cache=True, _nrt=False)
def sense(sp, rp, path, plan, tables, st):
    """What the robot's sensors read now (``step.perceive``): into ``st[0]``'s ``reading_left``,
    ``reading_right`` (0…255), ``bump_switches`` (bit 0 the leftmost), ``on_mark``,
    ``sensor_lateral_error_m``; the encoder counts are its ``tick_left``, ``tick_right``."""
    pr = params(sp[0], rp[0], _PLANT)
    sc = scene(path, plan, tables[0][0], tables[1], tables[2])
    rb = state.load(st[0])
    pose = rb.pose
    if (rb.run.step & _REFRESH_MASK) == 0:  # as the time loop does, before it perceives
        pose = Pose(pose.x_m, pose.y_m, pose.theta_rad, math.cos(pose.theta_rad), math.sin(pose.theta_rad))
    place, senses = perceive(pr, sc, pose, rb.place, rb.senses)
    state.store(st[0], Robot(pose, rb.est, place, senses, rb.wheels, rb.drive, rb.ctl, rb.run))


@njit(cache=True, _nrt=False)
def move(sp, rp, path, plan, tables, st, duty_l, duty_r):
    """One step at the PWM duties ``duty_l``, ``duty_r`` (signed, −duty_max … duty_max): the faults'
    wheel noise and stuck wheels, the motors at duty × supply / duty_max volts, bias and slip, the
    exact arc, the encoders, the lateral error against the track."""
    pr = params(sp[0], rp[0], _PLANT)
    sc = scene(path, plan, tables[0][0], tables[1], tables[2])
    pose, est, place, senses, w, drive, ctl, run = state.load(st[0])
    senses, w, stuck = faulted(pr, senses, w, run.step)
    drive = motors(
        pr,
        Drive(
            drive.period_left,
            drive.window_pos,
            (duty_l, 0.0, 0.0),
            (duty_r, 0.0, 0.0),
            drive.motor_left,
            drive.motor_right,
        ),
        stuck,
    )
    pose, w = roll(pr, pose, w, motor_wheels(pr.motor, drive, w), stuck)
    w, est = encoders(pr, w, est)
    place, run = score(pr, sc, pose, place, run)
    state.store(st[0], Robot(pose, est, place, senses, w, drive, ctl, run))


@njit(cache=True, forceinline=True, _nrt=False)
def _as_controlled(rb, cmd, ds, st_code, duties, outcome_stop):
    """``rb`` with the outside controller's commands (V_L, V_R) [m/s], ΔS [m], state and duties, no
    dead-reckoned pose (the plant does not know the controller's: NaN), and ``outcome_stop`` =
    (outcome, stop progress [m], rotations ended)."""
    nan = math.nan
    w, c, s, run = rb.wheels, rb.ctl, rb.senses, rb.run
    outcome, stop_s, turns_done = outcome_stop
    rot = c.rotation
    return Robot(
        rb.pose,
        Estimate(nan, nan, nan, rb.est.odometry_m, rb.est.anchor_m, rb.est.next_node),
        rb.place,
        Senses(
            s.stream, s.read_left, s.read_right, s.floor, s.off_line_steps, s.on_mark, s.was_mark, s.switches, st_code
        ),
        Wheels(
            w.enc_left_m,
            w.enc_right_m,
            w.tick_left,
            w.tick_right,
            w.still_left,
            w.still_right,
            w.noise_hold,
            w.noise_left_m_s,
            w.noise_right_m_s,
            cmd[0],
            cmd[1],
            w.ground_left_m_s,
            w.ground_right_m_s,
            w.distance_m,
        ),
        Drive(
            rb.drive.period_left,
            rb.drive.window_pos,
            (duties[0], 0.0, 0.0),
            (duties[1], 0.0, 0.0),
            rb.drive.motor_left,
            rb.drive.motor_right,
        ),
        Control(c.segment, ds, (rot[0], rot[1], rot[2], rot[3], rot[4], turns_done, rot[6]), c.search, c.law),
        Run(
            run.step,
            run.t_s,
            run.max_error_m,
            run.sum_sq_m2,
            run.n_samples,
            run.left_s_m,
            run.left_t_s,
            run.n_records,
            outcome,
            stop_s,
            True,
        ),
    )


@njit(cache=True, _nrt=False)
def log(rec, k, st, cmd, ds, st_code, duties):
    """Write ``layout.RECORD`` row ``rec[k]`` of the plant ``st[0]`` driven by an outside controller whose
    commands are ``cmd`` (V_L, V_R) [m/s], ΔS ``ds`` [m], state ``st_code`` and PWM ``duties``."""
    record(rec[k], _as_controlled(state.load(st[0]), cmd, ds, st_code, duties, (0, -1.0, 0)))


@njit(cache=True, _nrt=False)
def end(out, path, st, outcome, stop_s, turns_done):
    """Write the run's ``layout.RESULT`` record ``out[0]`` (``step.finish``; no dead-reckoned pose: NaN)."""
    rb = state.load(st[0])
    finish(
        out[0],
        path[0],
        _as_controlled(
            rb,
            (rb.wheels.cmd_left_m_s, rb.wheels.cmd_right_m_s),
            rb.ctl.delta_s_m,
            rb.senses.state,
            (rb.drive.pi_left[0], rb.drive.pi_right[0]),
            (outcome, stop_s, turns_done),
        ),
    )
