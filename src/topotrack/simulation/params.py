"""Simulation parameters: the run configuration and the fault models (frozen, SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from ..execution.controller import LINE_LAWS, ControllerConfig, check_choice, check_nonneg

__all__ = [
    "SimConfig",
    "ControllerConfig",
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
#: the robot's states by code (``kernel.perception``'s FREE … STALLED, the recorded ``state`` column)
STATES = ("free", "obstructed", "lost", "stalled")


@dataclass(frozen=True)
class SimConfig:
    """How a run is simulated: the simulation's own settings, and the robot's ``controller``.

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
        obstacle_radius_m: half the length of an obstacle along the track [m].
        controller: the robot's controller, the execution layer's settings
            (:class:`~topotrack.execution.controller.ControllerConfig`: alerts, the follow-line law,
            localisation, closed rotations, the approach, the lost-line search); the thesis' by default.
    """

    dt_s: float = 0.001
    mode: str = "kinematic"
    schedule: str = "time"
    offset_source: str = "sensors"
    record_every_s: float | None = 0.01
    max_time_s: float | None = None
    obstacle_radius_m: float = 0.02
    controller: ControllerConfig = ControllerConfig()

    def __post_init__(self) -> None:
        check_choice("mode", self.mode, MODES)
        check_choice("schedule", self.schedule, SCHEDULES)
        check_choice("offset_source", self.offset_source, OFFSET_SOURCES)
        check_nonneg(self, "dt_s", "record_every_s", "max_time_s", "obstacle_radius_m")
        if self.dt_s <= 0 or self.dt_s > 0.01:
            raise ValueError(f"dt_s must be in (0, 0.01] s [got {self.dt_s!r}]")
        if not isinstance(self.controller, ControllerConfig):
            raise TypeError(f"SimConfig.controller must be a ControllerConfig [got {type(self.controller).__name__}]")

    def with_controller(self, **changes: Any) -> SimConfig:
        """The same configuration with these controller settings changed.

        >>> SimConfig().with_controller(line_law="pid").controller.line_law
        'pid'
        """
        return replace(self, controller=replace(self.controller, **changes))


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
        check_nonneg(self, "noise_amp_m_s", "noise_hold_s", "slip_left", "slip_right", "stuck_after_s")
        for name in ("noise_hold_s", "stuck_after_s"):
            if getattr(self, name) > MAX_FAULT_TIME_S:
                raise ValueError(
                    f"FaultModel.{name} must be at most {MAX_FAULT_TIME_S:g} s (longer than any run) "
                    f"[got {getattr(self, name)!r}]"
                )
        check_choice("stuck", self.stuck, ("none", "left", "right"))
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
