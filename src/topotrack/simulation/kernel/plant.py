"""The robot without its controller: the plant a controller outside the kernel closes the loop on.

The hardware-in-the-loop run (``topotrack.firmware.hil``) steps a simulated ATmega8 running the
firmware and this plant in turn, every millisecond: :func:`sense` gives what the chip's inputs
read at the robot's pose (the two line readings, the bump switches, the encoder counts), the
chip answers with two PWM duties, and :func:`move` drives the motors with them (faults, PMDC
motors, the exact arc, encoders, the lateral error). Both are the same kernel functions the
time loop (``step``) calls, so the plant is the simulator's robot.

The plant's state lives in two arrays, ``f`` (floats, indices ``F_*``) and ``n`` (integers,
``N_*``), and the random stream in ``rs`` (one uint64), so that a caller can keep it between calls.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import bumpers, faults, line_sensors, motor, perception
from .faults import ground_speed
from .geometry import LOCATE_WINDOW, locate
from .motion import arc_cs
from .step import finish, perceive, worst_error

__all__ = ["F_NAMES", "N_NAMES", "new_state", "sense", "move", "end"]

F_NAMES = ("x", "y", "th", "cth", "sth", "t", "dist", "enc_l", "enc_r", "noise_l", "noise_r", "cur_l", "w_l", "cur_r",
           "w_r", "e_a", "s_a", "e_s", "max_err", "sum_sq", "left_s", "left_t", "read_l", "read_r", "vl_act", "vr_act")
N_NAMES = ("ks", "ka", "jm", "jw", "jo", "n_lost", "hold", "tick_l", "tick_r", "switches", "on_mark", "n_err", "step")
(X, Y, TH, CTH, STH, T, DIST, ENC_L, ENC_R, NOISE_L, NOISE_R, CUR_L, W_L, CUR_R, W_R, E_A, S_A, E_S, MAX_ERR, SUM_SQ,
 LEFT_S, LEFT_T, READ_L, READ_R, VL_ACT, VR_ACT) = range(len(F_NAMES))
KS, KA, JM, JW, JO, N_LOST, HOLD, TICK_L, TICK_R, SWITCHES, ON_MARK, N_ERR, STEP = range(len(N_NAMES))
_REFRESH_MASK = 1023


def new_state(pose: tuple[float, float, float], k_init: tuple[int, int], geo: np.ndarray, seg_flags: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """The plant at rest at ``pose`` (x, y [m], θ [rad]); ``k_init`` the path segments nearest the axle
    and the sensors (``packing.start_segments``)."""
    f = np.zeros(len(F_NAMES))
    n = np.zeros(len(N_NAMES), dtype=np.int64)
    f[X], f[Y], f[TH] = pose
    f[CTH], f[STH] = math.cos(pose[2]), math.sin(pose[2])
    f[LEFT_S] = f[LEFT_T] = -1.0
    n[KS] = k_init[1]
    n[KA], f[S_A], f[E_A] = locate(geo, seg_flags, k_init[0], pose[0], pose[1], LOCATE_WINDOW)
    return f, n


@njit(cache=True, _nrt=False)
def sense(sp, rp, path, obstacles, cov_table, f, n, rs):
    """What the robot's sensors read now (``step.perceive``): into ``f[READ_L]``, ``f[READ_R]`` (0…255),
    ``n[SWITCHES]`` (closed bump switches, bit 0 the leftmost), ``n[ON_MARK]``, ``f[E_S]``; the encoder
    counts are ``n[TICK_L]``, ``n[TICK_R]``."""
    geo, seg_flags, node_s, _, _, _, _, chords, first, windows = path
    p, r = sp[0], rp[0]
    ls, mk, bp = line_sensors.params(p), perception.params(p), bumpers.params(p)
    ks, e_s, jm, jw, on_mark, rs0, read_l, read_r, _, n_lost, jo, switches, _ = perceive(
        ls, mk, bp, rs[0], f[X], f[Y], f[CTH], f[STH], n[KS], n[JM], n[JW], n[JO], n[N_LOST], r["lost_steps"], f[S_A],
        f[E_A], geo, seg_flags, node_s, (chords, first, windows), obstacles, cov_table)
    rs[0] = rs0
    n[KS], n[JM], n[JW], n[JO], n[N_LOST], n[SWITCHES], n[ON_MARK] = ks, jm, jw, jo, n_lost, switches, on_mark
    f[E_S], f[READ_L], f[READ_R] = e_s, read_l, read_r


@njit(cache=True, _nrt=False)
def move(sp, rp, path, f, n, rs, duty_l, duty_r):
    """One step at the PWM duties ``duty_l``, ``duty_r`` (signed, −duty_max … duty_max): the faults'
    wheel noise and stuck wheels, the motors at duty × supply / duty_max volts, bias and slip, the
    exact arc, the encoders, the lateral error against the track."""
    geo, seg_flags = path[0], path[1]
    p, r = sp[0], rp[0]
    fp, mp, dt, l = faults.params(r), motor.params(p), p["dt_s"], p["wheel_base_m"]
    step = n[STEP]
    if (step & _REFRESH_MASK) == 0:
        f[CTH], f[STH] = math.cos(f[TH]), math.sin(f[TH])
    rs0, n[HOLD], f[NOISE_L], f[NOISE_R] = faults.wheel_noise(fp, rs[0], n[HOLD], f[NOISE_L], f[NOISE_R])
    rs[0] = rs0
    stuck_l, stuck_r = faults.stuck_wheels(fp, step)
    f[CUR_L], f[W_L] = motor.motor_step(mp, f[CUR_L], f[W_L], duty_l * mp.volt_per_duty, stuck_l)
    f[CUR_R], f[W_R] = motor.motor_step(mp, f[CUR_R], f[W_R], duty_r * mp.volt_per_duty, stuck_r)
    wheel_l = 0.0 if stuck_l else f[W_L] * mp.wheel_per_motor_m_per_rad + f[NOISE_L]
    wheel_r = 0.0 if stuck_r else f[W_R] * mp.wheel_per_motor_m_per_rad + f[NOISE_R]
    vl = ground_speed(wheel_l, fp.bias_left_m_s, fp.grip_left)
    vr = ground_speed(wheel_r, fp.bias_right_m_s, fp.grip_right)
    f[X], f[Y], f[TH], f[CTH], f[STH] = arc_cs(f[X], f[Y], f[TH], f[CTH], f[STH], vl, vr, dt, l)
    f[DIST] += abs(0.5 * (vl + vr)) * dt
    f[VL_ACT], f[VR_ACT] = vl, vr
    f[ENC_L] += wheel_l * dt
    f[ENC_R] += wheel_r * dt
    n[TICK_L] = int(math.floor(f[ENC_L] / p["tick_length_m"]))
    n[TICK_R] = int(math.floor(f[ENC_R] / p["tick_length_m"]))
    f[T] += dt
    n[KA], f[S_A], f[E_A] = locate(geo, seg_flags, n[KA], f[X], f[Y], LOCATE_WINDOW)
    f[MAX_ERR], f[LEFT_S], f[LEFT_T] = worst_error(f[E_A], f[S_A], f[T], f[MAX_ERR], f[LEFT_S], f[LEFT_T],
                                                   p["line_half_width_m"])
    f[SUM_SQ] += f[E_A] * f[E_A]
    n[N_ERR] += 1
    n[STEP] = step + 1


@njit(cache=True, _nrt=False)
def end(out, path, f, n, outcome, stop_s, turns_done):
    """Write the run's ``layout.RESULT`` record ``out[0]`` (``step.finish``; no dead-reckoned pose: NaN)."""
    nan = math.nan
    finish(out[0], path[0], f[MAX_ERR], f[SUM_SQ], n[N_ERR], f[T], f[DIST], outcome, f[S_A], f[X], f[Y], f[TH], nan,
           nan, nan, stop_s, f[LEFT_S], f[LEFT_T], turns_done)
