"""The recorded time series: one ``layout.RECORD`` row per recording period, per robot."""

from __future__ import annotations

from numba import njit

__all__ = ["record"]


@njit(cache=True, _nrt=False)
def record(row, rb):
    """Write the ``layout.RECORD`` row ``row`` from the robot ``rb`` (a ``state.Robot``; SI units, see
    ``layout.REC_NAMES``)."""
    pose, est, place, senses, wheels, drive = rb.pose, rb.est, rb.place, rb.senses, rb.wheels, rb.drive
    row["t_s"] = rb.run.t_s
    row["x_m"] = pose.x_m
    row["y_m"] = pose.y_m
    row["theta_rad"] = pose.theta_rad
    row["x_est_m"] = est.x_m
    row["y_est_m"] = est.y_m
    row["theta_est_rad"] = est.theta_rad
    row["v_cmd_left_m_s"] = wheels.cmd_left_m_s
    row["v_cmd_right_m_s"] = wheels.cmd_right_m_s
    row["v_left_m_s"] = wheels.ground_left_m_s
    row["v_right_m_s"] = wheels.ground_right_m_s
    row["lateral_error_m"] = place.error_m
    row["progress_m"] = place.progress_m
    row["sensor_lateral_error_m"] = place.sensor_error_m
    row["reading_left"] = senses.read_left
    row["reading_right"] = senses.read_right
    row["delta_s_m"] = rb.ctl.delta_s_m
    row["state"] = senses.state
    row["bump_switches"] = float(senses.switches)
    row["on_mark"] = 1.0 if senses.on_mark else 0.0
    row["duty_left"] = drive.pi_left[0]
    row["duty_right"] = drive.pi_right[0]
    row["ticks_left"] = wheels.tick_left
    row["ticks_right"] = wheels.tick_right
