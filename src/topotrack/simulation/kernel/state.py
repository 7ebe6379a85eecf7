"""A robot's state between two steps, by name: the groups the phases read and return, and its record.

Inside the time loop the state is eight named tuples (numba keeps them in registers), one per
part of the robot the phases share:

=============  ===================================================================================
``Pose``       the true pose and its cosine and sine (``motion``)
``Estimate``   the dead-reckoned pose, the odometry and the localisation at node marks (``odometry``)
``Place``      where the axle and the sensors are along the track, the next mark, junction, obstacle
``Senses``     the random stream, the line readings, the bump switches, the state free/obstructed/lost
``Wheels``     the encoders, the commanded and the ground speeds, the wheel noise, the distance driven
``Drive``      the dynamic robot's PI wheel-speed loops and motors (``speed_control``, ``motor``)
``Control``    the planned segment, ΔS, the rotation held, the lost-line search, the line law
``Run``        the step, the time, the error sums of eq. 4.1, the outcome
=============  ===================================================================================

Between calls (``World.advance``) the state lives in ``STATE`` records, one per robot: :func:`load`
reads one into the tuples and :func:`store` writes them back, field by field, so that a run cut
into windows continues bit for bit where it stopped. Lengths [m], angles [rad], speeds [m/s].
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

__all__ = [
    "Pose",
    "Estimate",
    "Place",
    "Senses",
    "Wheels",
    "Drive",
    "Control",
    "Run",
    "Robot",
    "STATE",
    "load",
    "store",
]

Pose = namedtuple("Pose", ["x_m", "y_m", "theta_rad", "cos_theta", "sin_theta"])
Estimate = namedtuple("Estimate", ["x_m", "y_m", "theta_rad", "odometry_m", "anchor_m", "next_node"])
#: ``k_*`` the path segments nearest the axle and the sensors; ``error_m`` the axle's lateral error
Place = namedtuple(
    "Place",
    ["k_axle", "progress_m", "error_m", "k_sensors", "sensor_error_m", "next_mark", "junction", "next_obstacle"],
)
Senses = namedtuple(
    "Senses",
    ["stream", "read_left", "read_right", "floor", "off_line_steps", "on_mark", "was_mark", "switches", "state"],
)
Wheels = namedtuple(
    "Wheels",
    [
        "enc_left_m",
        "enc_right_m",
        "tick_left",
        "tick_right",
        "still_left",
        "still_right",
        "noise_hold",
        "noise_left_m_s",
        "noise_right_m_s",
        "cmd_left_m_s",
        "cmd_right_m_s",
        "ground_left_m_s",
        "ground_right_m_s",
        "distance_m",
    ],
)
#: ``pi_*`` = (duty, integrator, error) of a PI loop; ``motor_*`` = (current [A], speed [rad/s])
Drive = namedtuple("Drive", ["period_left", "window_pos", "pi_left", "pi_right", "motor_left", "motor_right"])
#: ``rotation``, ``search`` and ``law``: ``schemas.next_segment``'s, ``recovery.recover``'s and
#: ``line_laws.line_law``'s own state
Control = namedtuple("Control", ["segment", "delta_s_m", "rotation", "search", "law"])
Run = namedtuple(
    "Run",
    [
        "step",
        "t_s",
        "max_error_m",
        "sum_sq_m2",
        "n_samples",
        "left_s_m",
        "left_t_s",
        "n_records",
        "outcome",
        "stop_s_m",
        "ended",
    ],
)
Robot = namedtuple("Robot", ["pose", "est", "place", "senses", "wheels", "drive", "ctl", "run"])

_F, _I, _B = "f8", "i8", "?"
STATE = np.dtype(
    [
        # Pose
        ("x_m", _F),
        ("y_m", _F),
        ("theta_rad", _F),
        ("cos_theta", _F),
        ("sin_theta", _F),
        # Estimate
        ("x_est_m", _F),
        ("y_est_m", _F),
        ("theta_est_rad", _F),
        ("odometry_m", _F),
        ("anchor_odometry_m", _F),
        ("next_node", _I),
        # Place
        ("k_axle", _I),
        ("progress_m", _F),
        ("lateral_error_m", _F),
        ("k_sensors", _I),
        ("sensor_lateral_error_m", _F),
        ("next_mark", _I),
        ("junction_window", _I),
        ("next_obstacle", _I),
        # Senses
        ("stream", "u8"),
        ("reading_left", _F),
        ("reading_right", _F),
        ("floor_seen", _B),
        ("off_line_steps", _I),
        ("on_mark", _B),
        ("mark_seen", _B),
        ("bump_switches", _I),
        ("state", _I),
        # Wheels
        ("enc_left_m", _F),
        ("enc_right_m", _F),
        ("tick_left", _I),
        ("tick_right", _I),
        ("still_left_steps", _I),
        ("still_right_steps", _I),
        ("noise_hold_steps", _I),
        ("noise_left_m_s", _F),
        ("noise_right_m_s", _F),
        ("cmd_left_m_s", _F),
        ("cmd_right_m_s", _F),
        ("ground_left_m_s", _F),
        ("ground_right_m_s", _F),
        ("distance_m", _F),
        # Drive
        ("control_period_left", _I),
        ("window_pos", _I),
        ("duty_left", _F),
        ("integral_left", _F),
        ("speed_error_left_m_s", _F),
        ("duty_right", _F),
        ("integral_right", _F),
        ("speed_error_right_m_s", _F),
        ("current_left_a", _F),
        ("motor_left_rad_s", _F),
        ("current_right_a", _F),
        ("motor_right_rad_s", _F),
        # Control
        ("segment", _I),
        ("delta_s_m", _F),
        ("rot_segment", _I),
        ("rot_state", _I),
        ("rot_tick_left", _I),
        ("rot_tick_right", _I),
        ("rot_driven", _I),
        ("rot_done", _I),
        ("rot_last_segment", _I),
        ("search_phase", _I),
        ("search_tick_left", _I),
        ("search_tick_right", _I),
        ("search_odometry_m", _F),
        ("search_back_m", _F),
        ("searches", _I),
        ("search_seen_odometry_m", _F),
        ("search_turned_rad", _F),
        ("law_ds_m", _F),
        ("law_deriv_m_s", _F),
        ("law_integral_m_s", _F),
        ("law_e_m", _F),
        ("law_v_m_s", _F),
        ("law_p00", _F),
        ("law_p01", _F),
        ("law_p11", _F),
        # Run
        ("step", _I),
        ("t_s", _F),
        ("max_error_m", _F),
        ("sum_sq_error_m2", _F),
        ("n_samples", _I),
        ("left_progress_m", _F),
        ("left_time_s", _F),
        ("n_records", _I),
        ("outcome", _I),
        ("stop_progress_m", _F),
        ("ended", _B),
    ],
    align=True,
)


@njit(cache=True, _nrt=False)
def load(s):
    """The :class:`Robot` in ``STATE`` record ``s``."""
    pose = Pose(s["x_m"], s["y_m"], s["theta_rad"], s["cos_theta"], s["sin_theta"])
    est = Estimate(
        s["x_est_m"], s["y_est_m"], s["theta_est_rad"], s["odometry_m"], s["anchor_odometry_m"], s["next_node"]
    )
    place = Place(
        s["k_axle"],
        s["progress_m"],
        s["lateral_error_m"],
        s["k_sensors"],
        s["sensor_lateral_error_m"],
        s["next_mark"],
        s["junction_window"],
        s["next_obstacle"],
    )
    senses = Senses(
        s["stream"],
        s["reading_left"],
        s["reading_right"],
        s["floor_seen"],
        s["off_line_steps"],
        s["on_mark"],
        s["mark_seen"],
        s["bump_switches"],
        s["state"],
    )
    wheels = Wheels(
        s["enc_left_m"],
        s["enc_right_m"],
        s["tick_left"],
        s["tick_right"],
        s["still_left_steps"],
        s["still_right_steps"],
        s["noise_hold_steps"],
        s["noise_left_m_s"],
        s["noise_right_m_s"],
        s["cmd_left_m_s"],
        s["cmd_right_m_s"],
        s["ground_left_m_s"],
        s["ground_right_m_s"],
        s["distance_m"],
    )
    drive = Drive(
        s["control_period_left"],
        s["window_pos"],
        (s["duty_left"], s["integral_left"], s["speed_error_left_m_s"]),
        (s["duty_right"], s["integral_right"], s["speed_error_right_m_s"]),
        (s["current_left_a"], s["motor_left_rad_s"]),
        (s["current_right_a"], s["motor_right_rad_s"]),
    )
    rot = (
        s["rot_segment"],
        s["rot_state"],
        s["rot_tick_left"],
        s["rot_tick_right"],
        s["rot_driven"],
        s["rot_done"],
        s["rot_last_segment"],
    )
    srch = (
        s["search_phase"],
        s["search_tick_left"],
        s["search_tick_right"],
        s["search_odometry_m"],
        s["search_back_m"],
        s["searches"],
        s["search_seen_odometry_m"],
        s["search_turned_rad"],
    )
    law = (
        s["law_ds_m"],
        s["law_deriv_m_s"],
        s["law_integral_m_s"],
        s["law_e_m"],
        s["law_v_m_s"],
        s["law_p00"],
        s["law_p01"],
        s["law_p11"],
    )
    ctl = Control(s["segment"], s["delta_s_m"], rot, srch, law)
    run = Run(
        s["step"],
        s["t_s"],
        s["max_error_m"],
        s["sum_sq_error_m2"],
        s["n_samples"],
        s["left_progress_m"],
        s["left_time_s"],
        s["n_records"],
        s["outcome"],
        s["stop_progress_m"],
        s["ended"],
    )
    return Robot(pose, est, place, senses, wheels, drive, ctl, run)


@njit(cache=True, _nrt=False)
def store(s, rb):
    """Write the :class:`Robot` ``rb`` into ``STATE`` record ``s``."""
    _store_body(s, rb.pose, rb.est, rb.place, rb.senses)
    _store_drive(s, rb.wheels, rb.drive, rb.ctl, rb.run)


@njit(cache=True, forceinline=True, _nrt=False)
def _store_body(s, pose, est, place, senses):
    s["x_m"], s["y_m"], s["theta_rad"], s["cos_theta"], s["sin_theta"] = pose
    s["x_est_m"], s["y_est_m"], s["theta_est_rad"], s["odometry_m"], s["anchor_odometry_m"], s["next_node"] = est
    (
        s["k_axle"],
        s["progress_m"],
        s["lateral_error_m"],
        s["k_sensors"],
        s["sensor_lateral_error_m"],
        s["next_mark"],
        s["junction_window"],
        s["next_obstacle"],
    ) = place
    (
        s["stream"],
        s["reading_left"],
        s["reading_right"],
        s["floor_seen"],
        s["off_line_steps"],
        s["on_mark"],
        s["mark_seen"],
        s["bump_switches"],
        s["state"],
    ) = senses


@njit(cache=True, forceinline=True, _nrt=False)
def _store_drive(s, wheels, drive, ctl, run):
    (
        s["enc_left_m"],
        s["enc_right_m"],
        s["tick_left"],
        s["tick_right"],
        s["still_left_steps"],
        s["still_right_steps"],
        s["noise_hold_steps"],
        s["noise_left_m_s"],
        s["noise_right_m_s"],
        s["cmd_left_m_s"],
        s["cmd_right_m_s"],
        s["ground_left_m_s"],
        s["ground_right_m_s"],
        s["distance_m"],
    ) = wheels
    s["control_period_left"], s["window_pos"] = drive.period_left, drive.window_pos
    s["duty_left"], s["integral_left"], s["speed_error_left_m_s"] = drive.pi_left
    s["duty_right"], s["integral_right"], s["speed_error_right_m_s"] = drive.pi_right
    s["current_left_a"], s["motor_left_rad_s"] = drive.motor_left
    s["current_right_a"], s["motor_right_rad_s"] = drive.motor_right
    s["segment"], s["delta_s_m"] = ctl.segment, ctl.delta_s_m
    (
        s["rot_segment"],
        s["rot_state"],
        s["rot_tick_left"],
        s["rot_tick_right"],
        s["rot_driven"],
        s["rot_done"],
        s["rot_last_segment"],
    ) = ctl.rotation
    (
        s["search_phase"],
        s["search_tick_left"],
        s["search_tick_right"],
        s["search_odometry_m"],
        s["search_back_m"],
        s["searches"],
        s["search_seen_odometry_m"],
        s["search_turned_rad"],
    ) = ctl.search
    (
        s["law_ds_m"],
        s["law_deriv_m_s"],
        s["law_integral_m_s"],
        s["law_e_m"],
        s["law_v_m_s"],
        s["law_p00"],
        s["law_p01"],
        s["law_p11"],
    ) = ctl.law
    (
        s["step"],
        s["t_s"],
        s["max_error_m"],
        s["sum_sq_error_m2"],
        s["n_samples"],
        s["left_progress_m"],
        s["left_time_s"],
        s["n_records"],
        s["outcome"],
        s["stop_progress_m"],
        s["ended"],
    ) = run
