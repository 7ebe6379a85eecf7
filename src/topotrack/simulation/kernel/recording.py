"""The recorded time series: one ``layout.RECORD`` row per recording period, per robot."""

from __future__ import annotations

from numba import njit

__all__ = ["record"]


@njit(cache=True, _nrt=False)
def record(rec, i, k, t, x, y, th, xe, ye, the, vc_l, vc_r, vl, vr, e_a, s_a, e_s, read_l, read_r, ds, state,
           switches, on_mark, duty_l, duty_r, tick_l, tick_r):
    """Write row ``k`` of robot ``i``'s series (SI units; see ``layout.REC_NAMES``)."""
    row = rec[i, k]
    row["t_s"] = t
    row["x_m"] = x
    row["y_m"] = y
    row["theta_rad"] = th
    row["x_est_m"] = xe
    row["y_est_m"] = ye
    row["theta_est_rad"] = the
    row["v_cmd_left_m_s"] = vc_l
    row["v_cmd_right_m_s"] = vc_r
    row["v_left_m_s"] = vl
    row["v_right_m_s"] = vr
    row["lateral_error_m"] = e_a
    row["progress_m"] = s_a
    row["sensor_lateral_error_m"] = e_s
    row["reading_left"] = read_l
    row["reading_right"] = read_r
    row["delta_s_m"] = ds
    row["state"] = state
    row["bump_switches"] = float(switches)
    row["on_mark"] = 1.0 if on_mark else 0.0
    row["duty_left"] = duty_l
    row["duty_right"] = duty_r
    row["ticks_left"] = tick_l
    row["ticks_right"] = tick_r
