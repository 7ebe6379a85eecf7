"""Wheel-speed control: the DD&GP blockset's "dual PID", one loop per wheel on encoder speed.

Every ``period`` steps each wheel's speed is measured from the encoder ticks counted over the
last ``window`` periods (v = Δticks · tick length / window time [m/s]) and the PWM duty is

    duty = K_ff · v_ref + K_p e + K_i ∫e dt + K_d de/dt,    e = v_ref − v  [m/s],

rounded to a whole duty and saturated at ± duty_max; while saturated the integrator holds
(anti-windup). A reference inside the dead band (the firmware's: the motors do not turn below
0.05 m/s, thesis section 2.6) gives duty 0 and resets the integrator.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

__all__ = ["SpeedControlParams", "params", "window_speeds", "pi_duty"]

SpeedControlParams = namedtuple(
    "SpeedControlParams",
    [
        "period_steps",
        "window_periods",
        "window_s",
        "control_dt_s",
        "kp",
        "ki",
        "kd",
        "feedforward",
        "duty_max",
        "dead_band_m_s",
    ],
)


@njit(cache=True)
def params(p):
    """The speed loops' fields of the shared record ``p``."""
    period = p["control_period_steps"]
    n_win = p["control_window_periods"]
    return SpeedControlParams(
        period,
        n_win,
        n_win * period * p["dt_s"],
        period * p["dt_s"],
        p["kp_duty_s_per_m"],
        p["ki_duty_per_m"],
        p["kd_duty_s2_per_m"],
        p["feedforward_duty_s_per_m"],
        p["duty_max"],
        p["dead_band_m_s"],
    )


@njit(cache=True, _nrt=False)
def window_speeds(sc, hist, pos, tick_l, tick_r, tick_m):
    """Both wheels' speeds [m/s] over the encoder window: stores this period's tick counts in the ring
    ``hist`` (2 × (window + 1)) at the next position. Returns (position, v_left, v_right)."""
    n = sc.window_periods + 1
    pos = (pos + 1) % n
    hist[0, pos] = tick_l
    hist[1, pos] = tick_r
    old = (pos + 1) % n
    return pos, (tick_l - hist[0, old]) * tick_m / sc.window_s, (tick_r - hist[1, old]) * tick_m / sc.window_s


@njit(cache=True, _nrt=False)
def pi_duty(sc, ref, meas, integ, prev_err):
    """One wheel's duty for reference ``ref`` and measured speed ``meas`` [m/s], from the integrator
    ``integ`` [m] and the previous error ``prev_err`` [m/s]. Returns (duty, integrator, error)."""
    if abs(ref) < sc.dead_band_m_s:
        return 0.0, 0.0, 0.0
    err = ref - meas
    integ_new = integ + err * sc.control_dt_s
    duty = sc.feedforward * ref + sc.kp * err + sc.ki * integ_new + sc.kd * (err - prev_err) / sc.control_dt_s
    if abs(duty) > sc.duty_max:
        return math.copysign(sc.duty_max, duty), integ, err  # saturated: hold the integrator
    return float(round(duty)), integ_new, err
