"""Simulation parameters: the run configuration and the fault models (frozen, SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = [
    "SimConfig",
    "FaultModel",
    "FAULTS",
    "fault_model",
    "MODES",
    "SCHEDULES",
    "OFFSET_SOURCES",
    "LINE_LAWS",
    "STATES",
]

MODES = ("kinematic", "dynamic")
SCHEDULES = ("time", "odometry")
OFFSET_SOURCES = ("sensors", "cdrt-axle", "cdrt-sensor")
#: follow-line laws (``simulation.kernel.line_laws``): the thesis' P law and three of its future work
LINE_LAWS = ("p", "pd", "pid", "kalman")
#: the robot's states by code (``kernel.perception``'s FREE … STALLED, the recorded ``state`` column)
STATES = ("free", "obstructed", "lost", "stalled")


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)} [got {value!r}]")


def _check_nonneg(obj: object, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be a non-negative number [got {v!r}]")


@dataclass(frozen=True)
class SimConfig:
    """How a run is simulated.

    Attributes:
        dt_s: fixed time step [s]. 1 ms: the motors' mechanical time constant is ~25 ms and
            the speed loop runs at 100 Hz; at 0.3 m/s the robot moves 0.3 mm a step, 1/60 of
            the line's half width; the pose update is exact for the step's wheel speeds and the
            motor's linear dynamics are integrated exactly, so the step limits only how often
            the sensors are read and the controller acts.
        mode: ``"kinematic"`` (wheels do what is commanded) or ``"dynamic"`` (dead band,
            PID on encoder speed, PWM, PMDC motor, gearbox).
        schedule: which planned segment follow-goal runs: by elapsed ``"time"`` (open loop) or
            by ``"odometry"`` (wheel travel counted by the encoders, as the thesis' robot does).
        offset_source: what the follow-line behaviour is fed: ``"sensors"`` (the two
            phototransistors through the ΔM→ΔS calibration), ``"cdrt-axle"`` (the true
            offset at the wheel axle, the thesis' CDRT block) or ``"cdrt-sensor"`` (the true
            offset at the sensors' position).
        record_every_s: period of the recorded time series [s]; ``None`` records metrics only.
        max_time_s: time limit [s]; default 1.5 × the plan's duration + 10 s.
        lost_after_s: line out of sight of both sensors this long [s] → robot lost. 2 s: an
            aid-point arc cuts a 90° corner by ~3 cm and slowly, and must not count as lost.
        stall_after_s: commanded to move but not moving this long [s] → stalled (``None``: never).
        stop_on_alert: end the run when the robot is obstructed or lost.
        obstacle_radius_m: half the length of an obstacle along the track [m].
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

    dt_s: float = 0.001
    mode: str = "kinematic"
    schedule: str = "time"
    offset_source: str = "sensors"
    record_every_s: float | None = 0.01
    max_time_s: float | None = None
    lost_after_s: float = 2.0
    stall_after_s: float | None = 2.0
    stop_on_alert: bool = True
    obstacle_radius_m: float = 0.02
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
        _check_choice("mode", self.mode, MODES)
        _check_choice("schedule", self.schedule, SCHEDULES)
        _check_choice("offset_source", self.offset_source, OFFSET_SOURCES)
        _check_choice("line_law", self.line_law, LINE_LAWS)
        _check_nonneg(
            self,
            "dt_s",
            "record_every_s",
            "max_time_s",
            "lost_after_s",
            "stall_after_s",
            "obstacle_radius_m",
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
        if self.dt_s <= 0 or self.dt_s > 0.01:
            raise ValueError(f"dt_s must be in (0, 0.01] s [got {self.dt_s!r}]")


#: the longest noise hold or time to a stuck wheel [s]: a day, longer than any run (and countable in steps)
MAX_FAULT_TIME_S = 86_400.0


@dataclass(frozen=True)
class FaultModel:
    """Motor faults (thesis section 4.6) and user-defined ones.

    Attributes:
        noise_amp_m_s: uniform noise in ±amp added to each motor's output [m/s], a new value
            every ``noise_hold_s``; it is seen by the encoders.
        noise_hold_s: how long a noise value is held [s] (the thesis does not say: chosen).
        bias_left_m_s, bias_right_m_s: constant speed added to a wheel's ground speed [m/s]
            (unequal wheels: not seen by the encoders).
        slip_left, slip_right: fraction of the wheel's speed lost to slip (0…1).
        stuck: ``"none"``, ``"left"`` or ``"right"``: that wheel blocks at ``stuck_after_s``.
    """

    noise_amp_m_s: float = 0.0
    noise_hold_s: float = 0.05
    bias_left_m_s: float = 0.0
    bias_right_m_s: float = 0.0
    slip_left: float = 0.0
    slip_right: float = 0.0
    stuck: str = "none"
    stuck_after_s: float = 0.0

    def __post_init__(self) -> None:
        _check_nonneg(self, "noise_amp_m_s", "noise_hold_s", "slip_left", "slip_right", "stuck_after_s")
        for name in ("noise_hold_s", "stuck_after_s"):
            if getattr(self, name) > MAX_FAULT_TIME_S:
                raise ValueError(
                    f"FaultModel.{name} must be at most {MAX_FAULT_TIME_S:g} s (longer than any run) "
                    f"[got {getattr(self, name)!r}]"
                )
        _check_choice("stuck", self.stuck, ("none", "left", "right"))
        for name in ("bias_left_m_s", "bias_right_m_s"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"FaultModel.{name} must be finite")
        if self.slip_left >= 1 or self.slip_right >= 1:
            raise ValueError("slip must be below 1")

    def scaled(self, factor: float) -> FaultModel:
        """The same faults ``factor`` times as large (noise amplitude, biases and slips; the noise hold
        and a stuck wheel unchanged): the axis of a fault campaign.

        >>> FAULTS["severe"].scaled(2.0).bias_right_m_s
        0.01
        """
        if not (math.isfinite(factor) and factor >= 0):
            raise ValueError(f"a fault scale must be a non-negative number [got {factor!r}]")
        return replace(
            self,
            noise_amp_m_s=self.noise_amp_m_s * factor,
            bias_left_m_s=self.bias_left_m_s * factor,
            bias_right_m_s=self.bias_right_m_s * factor,
            slip_left=self.slip_left * factor,
            slip_right=self.slip_right * factor,
        )


#: The thesis' faults: light = ±0.001 m/s noise; severe = ±0.01 m/s noise and +0.005 m/s on one wheel (the right).
FAULTS = {
    "none": FaultModel(),
    "light": FaultModel(noise_amp_m_s=0.001),
    "severe": FaultModel(noise_amp_m_s=0.01, bias_right_m_s=0.005),
}


def fault_model(name_or_model: str | FaultModel) -> FaultModel:
    """A preset by name (``none``, ``light``, ``severe``) or the model itself."""
    if isinstance(name_or_model, FaultModel):
        return name_or_model
    try:
        return FAULTS[name_or_model]
    except KeyError:
        raise ValueError(f"unknown fault preset {name_or_model!r}; choose one of {', '.join(FAULTS)}") from None
