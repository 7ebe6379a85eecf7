"""The controller of the execution layer (thesis ch. 3) as a robot runs it: one declaration of its settings.

:class:`ControllerConfig` is what the robot's firmware does with its sensors — when it declares the
line lost or a wheel stalled, whether it stops and alerts, the follow-line law and its gain width,
how it reads the floor, and the behaviours beyond the thesis (localising at node marks, rotations
closed on the line, the slow approach to the goal, the lost-line search). The simulator runs it
(``SimConfig.controller``, packed for the kernel by :mod:`topotrack.simulation.packing`), the
firmware generator compiles it (:mod:`topotrack.firmware`: ``FIRMWARE_SIM.controller``) and the
missions choose it (``MissionOptions.sim.controller``). Its defaults are the thesis' controller; the
missions' are in ``topotrack.missions.options.MISSION_SIM``. Times [s], lengths [m], speeds [m/s],
angles [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ControllerConfig", "LINE_LAWS", "check_choice", "check_nonneg"]

#: follow-line laws (``simulation.kernel.line_laws``): the thesis' P law and three of its future work
LINE_LAWS = ("p", "pd", "pid", "kalman")


def check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    """``ValueError`` naming ``name`` unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)} [got {value!r}]")


def check_nonneg(obj: object, *names: str) -> None:
    """``ValueError`` naming the field unless each of ``names`` of ``obj`` is None or a finite number ≥ 0."""
    for name in names:
        v = getattr(obj, name)
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be a non-negative number [got {v!r}]")


@dataclass(frozen=True)
class ControllerConfig:
    """The robot's controller (the defaults: the thesis' own).

    Attributes:
        lost_after_s: line out of sight of both sensors this long [s] → robot lost. 2 s: an
            aid-point arc cuts a 90° corner by ~3 cm and slowly, and must not count as lost.
        stall_after_s: commanded to move but not moving this long [s] → stalled (``None``: never).
        stop_on_alert: end the run when the robot is obstructed or lost.
        gain_width_m: w in eq. 3.15–3.16 [m]; ``None``: the profile's line width.
        floor_fraction: a reading above floor − this × contrast counts as "floor".
        reanchor_at_marks: localise at node marks, the thesis' section 3.2 (off here, on in
            missions). When the sensors meet a node's mark (both readings in its grey band), the
            estimated pose is set to the node less the sensors' lead plus half a mark, and the
            odometry to the planned travel at that point — forwards or backwards, but never across a
            rotation in place and never by more than 10 cm of wheel travel. It removes the
            along-track dead-reckoning error before each corner, which a 90° rotation would
            otherwise turn into lateral error (1 cm short over 2 m puts the robot 1 cm beside
            the outgoing line).
        close_rotations: end each rotation in place on the line (off here, as in the thesis; on in
            missions): with the odometry schedule, the rotation ends when the sensors find the line
            centred within ``rotation_window_rad`` of the planned angle (as the encoders measure it
            from the rotation's start), or gives up past that window — where the map shows the
            sensors can tell the outgoing line from the others (``simulation.turns``; not at the
            factory's M, whose lines are 27° apart); elsewhere it stays on the encoders. An unseen
            wheel bias turns an open-loop 90° rotation by several degrees too much or too little;
            the window keeps the robot off the other lines of a junction.
        rotation_window_rad: see ``close_rotations`` [rad].
        approach_speed_m_s: once the goal's mark is matched (``reanchor_at_marks``), drive the last
            centimetres at most this fast [m/s] (``None``: as planned, the thesis; missions: 0.1), so
            that the motors' run-down (~7 mm from 0.3 m/s) ends on the mark.
        recovery: search for a lost line before the lost alert (off here, as in the thesis; on in
            missions): sweep ``search_angle_rad`` either side at ``search_speed_m_s`` (default twice
            the profile's dead band: at its edge a dynamic robot barely backs), then back the distance
            driven since the line was last seen plus ``search_back_margin_m`` (the sensors' lead and
            some; see ``simulation.kernel.recovery``).
        line_law: what follow-line makes of ΔS: ``"p"`` (eq. 3.15–3.16, the thesis), ``"pd"``,
            ``"pid"`` or ``"kalman"`` (``simulation.kernel.line_laws``), with the derivative time
            ``line_td_s`` [s], the integral time ``line_ti_s`` [s], and the Kalman filter's ΔS noise
            ``kalman_meas_std_m`` [m] and offset acceleration ``kalman_accel_std_m_s2`` [m/s²].
    """

    lost_after_s: float = 2.0
    stall_after_s: float | None = 2.0
    stop_on_alert: bool = True
    gain_width_m: float | None = None
    floor_fraction: float = 0.15
    reanchor_at_marks: bool = False
    close_rotations: bool = False
    rotation_window_rad: float = math.radians(20.0)
    approach_speed_m_s: float | None = None
    recovery: bool = False
    search_angle_rad: float = math.radians(30.0)
    search_speed_m_s: float | None = None
    search_back_margin_m: float = 0.08
    line_law: str = "p"
    line_td_s: float = 0.05
    line_ti_s: float = 1.0
    kalman_meas_std_m: float = 0.0005
    kalman_accel_std_m_s2: float = 0.5

    def __post_init__(self) -> None:
        check_choice("line_law", self.line_law, LINE_LAWS)
        check_nonneg(
            self,
            "lost_after_s",
            "stall_after_s",
            "gain_width_m",
            "floor_fraction",
            "rotation_window_rad",
            "search_angle_rad",
            "search_speed_m_s",
            "search_back_margin_m",
            "approach_speed_m_s",
            "line_td_s",
            "line_ti_s",
            "kalman_meas_std_m",
            "kalman_accel_std_m_s2",
        )
