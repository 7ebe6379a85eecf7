"""The records the engine hands the compiled kernel, by field name and unit.

Parameters travel as numpy structured arrays, so a parameter keeps its name from the robot
profile or :class:`~topotrack.simulation.params.SimConfig` down to the line of the kernel that
uses it. Each kernel module reads its own fields once per robot into a small named tuple
(``params(p)`` there) before the time loop; inside the loop only those tuples are read.

- ``SHARED``: one record per batch (``sp[0]``): time step, robot hardware, controller.
- ``ROBOT``: one record per robot (``rp[i]``): start pose, gain, weights, faults.
- ``RESULT``: one record per robot, written by the kernel (``out[i]``).
- ``RECORD``: one row of a robot's recorded time series; every field is a float64, so the
  recording is also a plain (N, K, len(REC_NAMES)) float array (``SimResult.series``).
"""

from __future__ import annotations

import numpy as np

from ..params import LINE_LAWS, MODES, OFFSET_SOURCES, SCHEDULES, STATES

__all__ = [
    "SHARED",
    "ROBOT",
    "RESULT",
    "RECORD",
    "REC_NAMES",
    "OUTCOMES",
    "MODES",
    "SCHEDULES",
    "OFFSET_SOURCES",
    "LINE_LAWS",
    "STATES",
]

#: ``RESULT.outcome`` codes (MODES, SCHEDULES and OFFSET_SOURCES, from ``params``, give the other codes)
OUTCOMES = ("done", "obstructed", "lost", "timeout", "stalled")

SHARED = np.dtype(
    [
        # the run
        ("dt_s", "f8"),  # time step
        ("n_steps", "i8"),  # time limit in steps
        ("record_every_steps", "i8"),  # recording period in steps
        ("mode", "i8"),  # index in MODES
        ("schedule", "i8"),  # index in SCHEDULES: which planned segment follow-goal runs
        ("offset_source", "i8"),  # index in OFFSET_SOURCES: what follow-line is fed
        ("stall_steps", "i8"),  # commanded but not moving this many steps: stalled (0: never)
        ("reanchor_at_marks", "?"),  # localise at node marks (thesis 3.2)
        ("close_rotations", "?"),  # end rotations in place on the line (schemas.close_rotation)
        ("rotation_window_rad", "f8"),  # ... found within this of the planned angle
        ("approach_speed_m_s", "f8"),  # the goal's mark seen: at most this fast to the goal (0: as planned)
        ("recovery", "?"),  # search for a lost line before the alert (kernel.recovery)
        ("search_angle_rad", "f8"),  # ... sweeping this far either side
        ("search_speed_m_s", "f8"),  # ... with the wheels at this speed
        ("search_back_margin_m", "f8"),  # ... then backing the distance driven off the line and this
        # geometry and motion (robot profile)
        ("wheel_base_m", "f8"),  # l
        ("max_speed_m_s", "f8"),
        ("dead_band_m_s", "f8"),  # the motors do not turn below this speed (section 2.6)
        ("line_half_width_m", "f8"),  # beyond this |lateral error| the robot has left the track
        ("gain_width_m", "f8"),  # w in eq. 3.15–3.16
        ("line_law", "i8"),  # index in LINE_LAWS: what follow-line makes of ΔS (kernel.line_laws)
        ("line_td_s", "f8"),
        ("line_ti_s", "f8"),  # PD/PID/Kalman derivative, PID integral times
        ("kalman_meas_std_m", "f8"),
        ("kalman_accel_std_m_s2", "f8"),  # the Kalman law's ΔS noise and offset acceleration
        # line sensors (robot profile [line_sensors]) and their coverage tables
        ("sensor_lead_m", "f8"),  # sensors ahead of the wheel axle
        ("sensor_half_spacing_m", "f8"),  # sensors either side of the centre line
        ("floor_left", "f8"),
        ("floor_right", "f8"),  # readings on the bare floor [0…255]
        ("contrast_left", "f8"),
        ("contrast_right", "f8"),  # reading drop fully over the line
        ("mark_contrast_ratio", "f8"),  # a node mark's contrast over the line's
        ("mark_half_length_m", "f8"),  # half a node mark's length along the track
        ("reading_noise_std", "f8"),  # reading noise, standard deviation [units]
        ("floor_fraction", "f8"),  # within this fraction of the contrast from the floor: "floor"
        ("coverage_p0_m", "f8"),  # first lateral position of the coverage tables
        ("coverage_points_per_m", "f8"),
        # the line calibration ΔM → ΔS (Table 4.1)
        ("calibration_degree", "i8"),
        ("calibration_dm_min", "f8"),
        ("calibration_dm_max", "f8"),
        # bump switches (robot profile [bumpers]) and obstacles
        ("bumper_lead_m", "f8"),  # switches ahead of the wheel axle
        ("bumper_width_m", "f8"),  # across the robot's front
        ("bumper_switches", "i8"),  # switches side by side over that width
        ("obstacle_radius_m", "f8"),  # half an obstacle's length along the track
        # encoders (robot profile [encoders])
        ("tick_length_m", "f8"),  # wheel travel per encoder tick
        # PMDC motor (robot profile [motors]), discretised exactly for dt_s (motor.discretise)
        ("supply_v", "f8"),
        ("duty_max", "f8"),  # PWM duty at full supply voltage
        ("wheel_per_motor_m_per_rad", "f8"),  # wheel ground speed per motor speed = r / G
        ("coulomb_n_m", "f8"),  # dry friction torque at the motor
        ("torque_n_m_per_a", "f8"),
        ("motor_a00", "f8"),
        ("motor_a01", "f8"),
        ("motor_a10", "f8"),
        ("motor_a11", "f8"),
        ("motor_b00", "f8"),
        ("motor_b01", "f8"),
        ("motor_b10", "f8"),
        ("motor_b11", "f8"),
        # wheel-speed control (robot profile [speed_control])
        ("control_period_steps", "i8"),
        ("control_window_periods", "i8"),  # controller periods in the encoder speed window
        ("kp_duty_s_per_m", "f8"),
        ("ki_duty_per_m", "f8"),
        ("kd_duty_s2_per_m", "f8"),
        ("feedforward_duty_s_per_m", "f8"),  # duty per m/s of feed-forward (0: none)
    ],
    align=True,
)

ROBOT = np.dtype(
    [
        ("x0_m", "f8"),
        ("y0_m", "f8"),
        ("theta0_rad", "f8"),
        ("k_r", "f8"),  # follow-line gain K_R (eq. 3.15–3.16)
        # weights of follow-goal and follow-line per state (Table 4.6)
        ("free_goal", "f8"),
        ("free_line", "f8"),
        ("obstructed_goal", "f8"),
        ("obstructed_line", "f8"),
        ("lost_goal", "f8"),
        ("lost_line", "f8"),
        # faults (section 4.6 and FaultModel)
        ("noise_amp_m_s", "f8"),
        ("noise_hold_steps", "i8"),
        ("bias_left_m_s", "f8"),
        ("bias_right_m_s", "f8"),
        ("slip_left", "f8"),
        ("slip_right", "f8"),
        ("stuck_side", "i8"),  # 0 none, 1 left, 2 right
        ("stuck_step", "i8"),
        # alerts
        ("lost_steps", "i8"),  # steps without the line before the robot is lost (0: never)
        ("stop_on_alert", "?"),  # obstructed or lost ends the run
    ],
    align=True,
)

RESULT = np.dtype(
    [
        ("max_error_m", "f8"),
        ("sum_sq_error_m2", "f8"),
        ("n_samples", "i8"),
        ("t_end_s", "f8"),  # also the progress a watching thread reads
        ("distance_m", "f8"),
        ("outcome", "i8"),  # index in OUTCOMES
        ("final_progress_m", "f8"),
        ("goal_distance_m", "f8"),
        ("x_end_m", "f8"),
        ("y_end_m", "f8"),
        ("theta_end_rad", "f8"),
        ("x_est_end_m", "f8"),
        ("y_est_end_m", "f8"),
        ("theta_est_end_rad", "f8"),
        ("stop_progress_m", "f8"),  # progress where the run stopped
        ("left_progress_m", "f8"),  # where |lateral error| first exceeded half the line width (-1: never)
        ("left_time_s", "f8"),  # when (-1: never)
        ("turns_done", "i8"),  # rotations in place ended (their errors: run_batch's ``turns``)
    ],
    align=True,
)

#: the recorded time series' columns
REC_NAMES = (
    "t_s",
    "x_m",
    "y_m",
    "theta_rad",
    "x_est_m",
    "y_est_m",
    "theta_est_rad",
    "v_cmd_left_m_s",
    "v_cmd_right_m_s",
    "v_left_m_s",
    "v_right_m_s",
    "lateral_error_m",
    "progress_m",
    "sensor_lateral_error_m",
    "reading_left",
    "reading_right",
    "delta_s_m",
    "state",
    "bump_switches",
    "on_mark",
    "duty_left",
    "duty_right",
    "ticks_left",
    "ticks_right",
)
#: ``lateral_error_m`` is the true offset at the axle (left positive); ``delta_s_m`` the offset the line
#: behaviour used; ``state`` 0 free, 1 obstructed, 2 lost, 3 stalled; ``bump_switches`` the closed
#: switches as a bit mask (bit 0 the leftmost); ``ticks_*`` the encoder counts the controller had (the
#: firmware's host build is fed them, ``firmware.crosscheck``)
RECORD = np.dtype([(name, "f8") for name in REC_NAMES])
