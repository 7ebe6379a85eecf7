"""The plan and the controller's parameters as the firmware holds them.

The ATmega8 has 7 KB of flash for the program and tables and no floating-point unit, so the plan
is stored in integers (``tt_plan.c``):

- each segment's wheel speeds as whole multiples of :data:`SPEED_LSB_M_S` (int16);
- each segment's planned wheel travel (|left| + |right|, the odometry schedule's count) in
  sixteenths of an encoder tick (uint16; a segment longer than 4095 ticks is split in two of the
  same speeds); every segment end lies half a sixteenth past that grid, so no whole number of
  ticks ever equals it and "has the odometry reached the end?" has the same answer on the chip as
  in double precision;
- the node marks' odometry targets in Q12 ticks (int32), the ΔM → ΔS calibration as a float table
  over the ΔM the calibration covers.

:func:`firmware_plan` returns the plan *as quantised* (:class:`~topotrack.planning.trajectory.TrajectoryPlan`
with the rounded speeds and durations that put the segment ends on that grid): simulating it
with topotrack's controller is the reference the firmware is checked against, and what
``topotrack firmware --simulate`` drives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import FirmwareError
from ..missions.legs import leg_plan
from ..planning.routes import start_heading
from ..simulation import packing
from ..simulation.kernel import recovery
from ..simulation.kernel.perception import MARK_WINDOW_M, MARK_WINDOW_PER_M, delta_s_table
from ..simulation.kernel.schemas import ROTATION_ARM_M
from ..simulation.prepare import prepare

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..maps.track import TrackPath
    from ..missions.options import MissionOptions
    from ..planning.routes import Route
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = [
    "SPEED_LSB_M_S",
    "TRAVEL_PER_TICK",
    "Q_PER_TICK",
    "NO_TARGET",
    "FirmwarePlan",
    "firmware_plan",
    "quantise_plan",
]

#: wheel speed resolution of the plan tables [m/s] (signed 12 bits: up to ±0.41 m/s)
SPEED_LSB_M_S = 2e-4
_MAX_LSB = 2047
#: the controller's speed unit [m/s] (int32) and its line offset unit [m] (int16 table: ±31 mm)
SPEED_UNIT_M_S = 1e-7
DS_UNIT_M = 2.0**-20
#: planned wheel travel per segment is stored in this many parts of a tick (uint16)
TRAVEL_PER_TICK = 16
#: the odometry's fixed point: this many parts of a tick (Q12, int32)
Q_PER_TICK = 4096
#: a node the plan does not pass over (no odometry target)
NO_TARGET = -(2**31)
_MAX_DQ = 65535


@dataclass(frozen=True)
class FirmwarePlan:
    """A mission as the firmware drives it: the map, the route, its track, the quantised plan, the start pose,
    the integer tables (``tables``), the controller's constants (``constants``, C names) and the ΔM → ΔS
    table its integers give, for :func:`~topotrack.simulation.simulate` (``delta_s_table``)."""

    map: TopoMap
    route: Route
    path: TrackPath
    plan: TrajectoryPlan
    start_pose: tuple[float, float, float]
    tables: dict[str, np.ndarray]
    constants: dict[str, Any]
    options: MissionOptions
    profile: RobotProfile
    delta_s_table: np.ndarray


def _check_supported(options: MissionOptions) -> None:
    sim = options.sim_config()
    for what, value, need in (
        ("mode", sim.mode, "dynamic"),
        ("schedule", sim.schedule, "odometry"),
        ("offset source", sim.offset_source, "sensors"),
        ("line law", sim.controller.line_law, "p"),
    ):
        if value != need:
            raise FirmwareError(f"the firmware drives the {need} {what} only [got {value!r}]")


def quantise_plan(plan: TrajectoryPlan, tick_m: float) -> tuple[TrajectoryPlan, np.ndarray, np.ndarray, np.ndarray]:
    """``plan`` with its wheel speeds rounded to :data:`SPEED_LSB_M_S` and each segment's duration set so
    that its end falls half a sixteenth of a tick past the grid (long segments split). Returns (the
    quantised plan, travel per segment in 1/16 tick (uint16), left and right speeds in LSB (int16))."""
    segs, dq, ql, qr = [], [], [], []
    cum_exact, cum_q, end_prev = 0.0, 0, 0.0
    for s in plan.segments:
        vl, vr = round(s.v_left / SPEED_LSB_M_S), round(s.v_right / SPEED_LSB_M_S)
        if max(abs(vl), abs(vr)) > _MAX_LSB:
            raise FirmwareError(
                f"plan segment {len(segs)}: a wheel speed of {max(abs(s.v_left), abs(s.v_right)):g} "
                f"m/s does not fit the firmware's table (at most {_MAX_LSB * SPEED_LSB_M_S:g} m/s)"
            )
        cum_exact += (abs(s.v_left) + abs(s.v_right)) * s.duration_s
        total = math.floor(cum_exact / tick_m * TRAVEL_PER_TICK) - cum_q
        pieces = max(1, math.ceil(total / _MAX_DQ))
        speed = (abs(vl) + abs(vr)) * SPEED_LSB_M_S
        for k in range(pieces):
            d = total // pieces + (1 if k < total % pieces else 0)
            cum_q += d
            end = (cum_q + 0.5) / TRAVEL_PER_TICK * tick_m
            dur = (end - end_prev) / speed if speed > 0 else s.duration_s / pieces
            end_prev = end if speed > 0 else end_prev
            segs.append(replace(s, v_left=vl * SPEED_LSB_M_S, v_right=vr * SPEED_LSB_M_S, duration_s=dur))
            dq.append(d)
            ql.append(vl)
            qr.append(vr)
    qplan = replace(plan, segments=tuple(segs))
    return (qplan, np.array(dq, dtype=np.uint16), np.array(ql, dtype=np.int16), np.array(qr, dtype=np.int16))


def _q(metres: float, tick_m: float) -> int:
    return int(round(metres / tick_m * Q_PER_TICK))


def _thresholds(sp: np.ndarray) -> dict[str, int]:
    """Integer reading thresholds equal to the simulator's float ones on whole readings: floor is a
    reading above floor − fraction × contrast; a mark is a reading within a fifth of the contrast of
    floor − ratio × contrast (``perception.params``)."""
    out = {}
    for side, name in (("left", "LEFT"), ("right", "RIGHT")):
        floor, contrast = float(sp[f"floor_{side}"]), float(sp[f"contrast_{side}"])
        out[f"TT_FLOOR_{name}"] = math.floor(floor - float(sp["floor_fraction"]) * contrast) + 1
        mark, band = floor - float(sp["mark_contrast_ratio"]) * contrast, 0.2 * contrast
        out[f"TT_MARK_{name}_LO"] = math.floor(mark - band) + 1
        out[f"TT_MARK_{name}_HI"] = math.ceil(mark + band) - 1
    return out


def _coefficient(value: float, name: str) -> int:
    """A real coefficient below 1 as the uint32 c of ``mulhi(x, c)`` = x · c / 2^32 (``tt_controller.c``)."""
    if not 0.0 <= value < 1.0:
        raise FirmwareError(f"the firmware's {name} ({value:g} in its fixed point) is out of its range 0 … 1")
    return int(round(value * 2**32))


def _weights(r: np.ndarray) -> dict[str, int]:
    """The weight table as the controller takes it (``wheel_command``): per state the sum P_goal + P_line
    in Q30 and P_line in Q31."""
    out = {}
    for state in ("free", "obstructed", "lost"):
        pg, pl = float(r[f"{state}_goal"]), float(r[f"{state}_line"])
        if not (0.0 <= pg <= 1.0 and 0.0 <= pl <= 1.0):
            raise FirmwareError(f"the firmware takes weights from 0 to 1 [{state}: P_goal {pg:g}, P_line {pl:g}]")
        out[f"TT_W_{state.upper()}_SUM"] = int(round((pg + pl) * 2**30))
        out[f"TT_W_{state.upper()}_LINE"] = int(round(pl * 2**31))
    return out


def _split16(name: str, value: float) -> dict[str, int]:
    """A positive real as a whole part ``NAME_INT`` and a fraction ``NAME_FRAC16`` in 1/65536."""
    units = int(round(value * 65536))
    return {f"{name}_INT": units >> 16, f"{name}_FRAC16": units & 0xFFFF}


def _speed_loops(sp: np.ndarray, tick_m: float) -> dict[str, Any]:
    """The PI loops' constants (``pi_duty``): Q8 duty per speed unit for the reference (ff + kp + ki dt),
    per tick of the window for the measured speed ((kp + ki dt) × speed per tick, a whole part and a
    1/65536 fraction), per integrator unit (ki dt, speed units × control periods), and the speed
    per tick in speed units."""
    dt_c = int(sp["control_period_steps"]) * float(sp["dt_s"])
    window_s = int(sp["control_window_periods"]) * dt_c
    per_tick = tick_m / window_s  # [m/s] per tick counted over the window
    kp, ki, kd, ff = (
        float(sp[k]) for k in ("kp_duty_s_per_m", "ki_duty_per_m", "kd_duty_s2_per_m", "feedforward_duty_s_per_m")
    )
    if min(kp, ki, kd, ff) < 0:
        raise FirmwareError("the firmware's speed loops take non-negative gains (robot profile [speed_control])")
    q8 = 256.0 * SPEED_UNIT_M_S
    meas, tick_q8 = per_tick / SPEED_UNIT_M_S, (kp + ki * dt_c) * per_tick * 256.0
    return {
        "TT_PERIOD_STEPS": int(sp["control_period_steps"]),
        "TT_WINDOW_PERIODS": int(sp["control_window_periods"]),
        **_split16("TT_MEAS", meas),
        "TT_C_REF": _coefficient((ff + kp + ki * dt_c) * q8, "speed loop's reference gain"),
        **_split16("TT_C_TICK", tick_q8),
        "TT_C_KI": _coefficient(ki * q8 * dt_c, "K_i"),
        "TT_C_KD": _coefficient(kd * q8 / dt_c, "K_d"),
        "TT_DUTY_MAX": int(sp["duty_max"]),
    }


def _constants(sp: np.ndarray, r: np.ndarray, tick_m: float) -> dict[str, Any]:
    """The controller's parameters (``tt_plan.h``) from the simulator's own records ``sp``, ``r``: one
    source of truth for both. Thresholds the controller compares integers with are rounded the way
    that keeps each comparison's answer (x > a ⇔ x > floor(a), x ≥ a ⇔ x ≥ ceil(a))."""
    l_q = float(sp["wheel_base_m"]) / tick_m  # an angle [rad] in ticks of wheel-travel difference
    k_line = float(r["k_r"]) * 2.0 / float(sp["gain_width_m"])
    if round(1.0 / MARK_WINDOW_PER_M) * MARK_WINDOW_PER_M != 1.0:
        raise FirmwareError(f"the firmware divides by 1/MARK_WINDOW_PER_M [{MARK_WINDOW_PER_M:g}]")
    c: dict[str, Any] = {
        "TT_SPEED_PER_LSB": round(SPEED_LSB_M_S / SPEED_UNIT_M_S),
        **_line_gain(k_line),
        "TT_VMAX_S": _speed(float(sp["max_speed_m_s"])),
        "TT_DEAD_BAND_S": _speed(float(sp["dead_band_m_s"])),
        "TT_LOST_STEPS": int(r["lost_steps"]),
        "TT_STALL_STEPS": int(sp["stall_steps"]),
        "TT_STOP_ON_ALERT": int(bool(r["stop_on_alert"])),
        "TT_REANCHOR": int(bool(sp["reanchor_at_marks"])),
        "TT_CLOSE_ROTATIONS": int(bool(sp["close_rotations"])),
        "TT_ROTATION_WINDOW_Q": math.floor(float(sp["rotation_window_rad"]) * l_q * Q_PER_TICK),
        "TT_ROTATION_ARM_D": math.floor(ROTATION_ARM_M / DS_UNIT_M),
        "TT_APPROACH_S": _speed(float(sp["approach_speed_m_s"])),
        "TT_RECOVERY": int(bool(sp["recovery"])),
        "TT_SEARCH_SPEED_S": _speed(float(sp["search_speed_m_s"])),
        "TT_SEARCH_ANGLE_T": math.ceil(float(sp["search_angle_rad"]) * l_q),
        "TT_SEARCH_BACK_Q": _q(float(sp["search_back_margin_m"]), tick_m),
        "TT_ALIGN_MAX_T": math.floor(recovery.ALIGN_MAX_RAD * l_q),
        "TT_MARK_WINDOW_Q": _q(MARK_WINDOW_M, tick_m),
        "TT_MARK_WINDOW_DIV": round(1.0 / MARK_WINDOW_PER_M),
    }
    if int(sp["control_window_periods"]) + 1 > 8:
        raise FirmwareError(
            f"the speed window of {int(sp['control_window_periods'])} control periods does not fit "
            "the firmware's ring of 8 (robot profile [speed_control] window_s / period_s)"
        )
    if abs(float(sp["dt_s"]) - 0.001) > 1e-12:
        raise FirmwareError(f"the firmware steps every 1 ms [the simulation's dt_s is {float(sp['dt_s']):g} s]")
    return c | _weights(r) | _speed_loops(sp, tick_m) | _thresholds(sp)


def _line_gain(k_line: float) -> dict[str, int]:
    """K_R 2/w [1/m] as mulhi(ΔS × table speed, c) << shift in speed units."""
    value, shift = k_line * SPEED_LSB_M_S / SPEED_UNIT_M_S * DS_UNIT_M, 0
    while value >= 1.0:
        value, shift = value / 2.0, shift + 1
    return {"TT_K_LINE": _coefficient(value, "K_R 2/w"), "TT_K_LINE_SHIFT": shift}


def _pack_speeds(ql: np.ndarray, qr: np.ndarray) -> np.ndarray:
    """Two signed 12-bit speeds per segment in three bytes (``speed_lsb`` in tt_controller.c)."""
    a, b = ql.astype(np.int64) & 0xFFF, qr.astype(np.int64) & 0xFFF
    return np.column_stack([a & 0xFF, (a >> 8) | ((b & 0xF) << 4), b >> 4]).astype(np.uint8).ravel()


def _speed(v_m_s: float) -> int:
    return int(round(v_m_s / SPEED_UNIT_M_S))


def _node_targets(path_arrays: tuple, sp: np.ndarray, tick_m: float) -> tuple[np.ndarray, dict[str, Any]]:
    """Each node mark's odometry target (``perception.localise_at_mark``: planned odometry less twice the
    sensors' lead and half a mark) and the line end's at the goal (``localise_at_line_end``), Q12."""
    node_odo, first = path_arrays[6], path_arrays[8]
    lead, half = float(sp["sensor_lead_m"]), float(sp["mark_half_length_m"])
    targets = np.array([NO_TARGET if v < 0 else _q(v - 2.0 * (lead + half), tick_m) for v in node_odo], dtype=np.int64)
    goal = float(node_odo[-1]) if len(node_odo) else -1.0
    return targets.astype(np.int32), {
        "TT_LINE_ENDS": int(len(first) >= 2 and first[-1] == first[-2]),
        "TT_HAS_LINE_END_TARGET": int(goal >= 0.0),
        "TT_LINE_END_TARGET": _q(goal - 2.0 * (lead - half), tick_m) if goal >= 0.0 else 0,
    }


def _delta_s(sp: np.ndarray, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """The kernel's ΔS table in DS_UNIT_M (int16) over the ΔM the calibration covers (beyond it the value
    is the end's), and the whole 511-value table those integers give (the reference simulation's)."""
    lo, hi = math.floor(float(sp["calibration_dm_min"])), math.ceil(float(sp["calibration_dm_max"]))
    lo, hi = max(lo, -255), min(hi, 255)
    full = delta_s_table(
        coefficients, int(sp["calibration_degree"]), float(sp["calibration_dm_min"]), float(sp["calibration_dm_max"])
    )
    q = np.round(full / DS_UNIT_M)
    if np.abs(q[lo + 255 : hi + 256]).max(initial=0) > 32767:
        raise FirmwareError(
            f"the line calibration gives |ΔS| up to {np.abs(full).max() * 1000:.1f} mm; the "
            f"firmware's table holds ±{32767 * DS_UNIT_M * 1000:.1f} mm"
        )
    q = np.clip(q, -32767, 32767)
    idx = np.clip(np.arange(-255, 256), lo, hi) + 255
    return q[lo + 255 : hi + 256].astype(np.int16), q[idx] * DS_UNIT_M, {"TT_DM_LO": lo, "TT_DM_HI": hi}


def firmware_plan(m: TopoMap, route: Route, options: MissionOptions, profile: RobotProfile) -> FirmwarePlan:
    """The firmware's tables and constants for driving ``route`` on ``m`` (one leg, as ``topotrack run``
    plans it) with ``options`` (dynamic mode, odometry schedule, line sensors, the P law)."""
    _check_supported(options)
    if len(route.nodes) < 2:
        raise FirmwareError(f"map {m.name!r}: the route {route.nodes} has no edge to drive")
    heading = start_heading(m, route)
    path, plan = leg_plan(m, route, options, profile, heading)
    cfg = options.sim_config()
    tick_m = packing.tick_length_m(profile)
    qplan, dq, ql, qr = quantise_plan(plan, tick_m)
    pr = prepare(
        qplan, path, k_r=options.k_r, weights=options.weights, faults=options.faults, config=cfg, profile=profile
    )
    sp, rp, pa, closable = pr.sp, pr.rp, pr.path, pr.plan[4]
    if len(pa[2]) > 255 or len(qplan.segments) > 32767:
        raise FirmwareError(
            f"map {m.name!r}: the route has {len(pa[2])} nodes and {len(qplan.segments)} plan "
            "segments; the firmware holds at most 255 and 32767"
        )
    targets, line_end = _node_targets(pa, sp[0], tick_m)
    ds, ds_full, dm_range = _delta_s(sp[0], np.array(pr.calibration.coefficients, dtype=float))
    tables = {
        "tt_seg_dq4": dq,
        "tt_seg_v": _pack_speeds(ql, qr),
        "tt_seg_closable": np.packbits(closable.astype(np.uint8), bitorder="little"),
        "tt_node_target": targets,
        "tt_delta_s": ds,
    }
    constants = (
        _constants(sp[0], rp[0], tick_m)
        | line_end
        | dm_range
        | {"TT_N_SEG": len(qplan.segments), "TT_N_NODES": len(pa[2]), "TT_NO_TARGET": NO_TARGET}
    )
    return FirmwarePlan(
        m, route, path, qplan, tuple(float(v) for v in qplan.start_pose), tables, constants, options, profile, ds_full
    )
