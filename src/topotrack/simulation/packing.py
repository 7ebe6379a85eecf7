"""The kernel's inputs from the robot profile, the run configuration, the plan and the path.

Parameters go into the named records of ``kernel.layout``; plan and path arrays are built once
and kept on the (frozen) plan and path objects, so that a sweep of many calls over one route
does not rebuild them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..kinematics import diff_drive_step
from ..maps.junctions import JUNCTION_RADIUS_M
from .kernel import layout
from .kernel.geometry import chord_geometry, path_geometry, segment_flags
from .kernel.line_sensors import coverage_table
from .kernel.motor import discretise
from .params import ControllerConfig, FaultModel, SimConfig, fault_model

if TYPE_CHECKING:
    from ..execution.calibration import LineCalibration
    from ..execution.weights import SchemaWeights
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = [
    "shared_record",
    "robot_records",
    "plan_columns",
    "path_arrays",
    "start_segments",
    "sensor_coverage",
    "tick_length_m",
]


def sensor_coverage(profile: RobotProfile) -> tuple[np.ndarray, float, float]:
    """The line sensors' coverage tables for the profile's line, marks and spot (cached by value)."""
    ls = profile.require("line_sensors")
    return coverage_table(profile.line_width_m / 2, ls.mark_width_m / 2, ls.spot_sigma_m)


def tick_length_m(profile: RobotProfile) -> float:
    """Wheel travel per encoder tick [m]: the wheel's circumference over the ticks per turn."""
    return 2 * math.pi * profile.wheel_radius_m / profile.require("encoders").ticks_per_turn


def _hardware(sp: np.ndarray, profile: RobotProfile, cfg: SimConfig) -> None:
    """The robot's sensors, bumpers and (dynamic mode) motors and speed loops into ``sp``."""
    ls = profile.require("line_sensors")
    bu = profile.require("bumpers")
    sp["sensor_lead_m"] = ls.forward_m
    sp["sensor_half_spacing_m"] = ls.half_spacing_m
    sp["floor_left"], sp["floor_right"] = ls.floor_left, ls.floor_right
    sp["contrast_left"], sp["contrast_right"] = ls.contrast_left, ls.contrast_right
    sp["mark_contrast_ratio"] = ls.mark_contrast_ratio
    sp["mark_half_length_m"] = ls.mark_length_m / 2
    sp["reading_noise_std"] = ls.noise_std
    _, sp["coverage_p0_m"], sp["coverage_points_per_m"] = sensor_coverage(profile)
    sp["bumper_lead_m"], sp["bumper_width_m"], sp["bumper_switches"] = bu.lead_m, bu.width_m, bu.switches
    sp["tick_length_m"] = tick_length_m(profile)
    if cfg.mode != "dynamic":
        sp["control_period_steps"] = sp["control_window_periods"] = 1
        sp["duty_max"] = 255
        return
    mo = profile.require("motors")
    sc = profile.require("speed_control")
    ad, bd = discretise(profile, cfg.dt_s)
    for name, v in zip(("a00", "a01", "a10", "a11", "b00", "b01", "b10", "b11"), (*ad.ravel(), *bd.ravel())):
        sp[f"motor_{name}"] = v
    sp["supply_v"], sp["duty_max"] = mo.supply_v, mo.duty_max
    sp["wheel_per_motor_m_per_rad"] = profile.wheel_radius_m / mo.gear_ratio
    sp["coulomb_n_m"], sp["torque_n_m_per_a"] = mo.coulomb_n_m, mo.torque_n_m_per_a
    sp["control_period_steps"] = max(1, round(sc.period_s / cfg.dt_s))
    sp["control_window_periods"] = max(1, round(sc.window_s / sc.period_s))
    sp["kp_duty_s_per_m"], sp["ki_duty_per_m"], sp["kd_duty_s2_per_m"] = (
        sc.kp_duty_s_per_m,
        sc.ki_duty_per_m,
        sc.kd_duty_s2_per_m,
    )
    v_noload = mo.supply_v / mo.back_emf_v_s_per_rad * profile.wheel_radius_m / mo.gear_ratio
    sp["feedforward_duty_s_per_m"] = mo.duty_max / v_noload if sc.feedforward else 0.0


def shared_record(profile: RobotProfile, cfg: SimConfig, plan_duration_s: float, cal: LineCalibration) -> np.ndarray:
    """The batch's ``layout.SHARED`` record (an array of one)."""
    sp = np.zeros(1, dtype=layout.SHARED)
    sp["dt_s"] = cfg.dt_s
    max_time = cfg.max_time_s if cfg.max_time_s is not None else 1.5 * plan_duration_s + 10.0
    sp["n_steps"] = int(math.ceil(max_time / cfg.dt_s))
    sp["record_every_steps"] = max(1, round((cfg.record_every_s or max_time) / cfg.dt_s))
    sp["mode"] = layout.MODES.index(cfg.mode)
    sp["schedule"] = layout.SCHEDULES.index(cfg.schedule)
    sp["offset_source"] = layout.OFFSET_SOURCES.index(cfg.offset_source)
    _controller(sp, cfg.controller, profile, cfg.dt_s)
    sp["wheel_base_m"] = profile.wheel_base_m
    sp["max_speed_m_s"] = profile.max_speed_m_s
    sp["dead_band_m_s"] = profile.dead_band_m_s
    sp["line_half_width_m"] = profile.line_width_m / 2
    sp["calibration_degree"] = cal.degree
    sp["calibration_dm_min"], sp["calibration_dm_max"] = cal.dm_min, cal.dm_max
    sp["obstacle_radius_m"] = cfg.obstacle_radius_m
    _hardware(sp, profile, cfg)
    return sp


#: the controller's settings the kernel reads as they are, by the same name in ``layout.SHARED``
_CONTROLLER_AS_IS = (
    "reanchor_at_marks",
    "close_rotations",
    "rotation_window_rad",
    "recovery",
    "line_td_s",
    "line_ti_s",
    "kalman_meas_std_m",
    "kalman_accel_std_m_s2",
    "search_angle_rad",
    "search_back_margin_m",
    "floor_fraction",
)


def _controller(sp: np.ndarray, ctl: ControllerConfig, profile: RobotProfile, dt_s: float) -> None:
    """The controller's part of the ``layout.SHARED`` record ``sp``: the settings kept as they are, by name;
    the others in the kernel's units (steps, codes) or with the profile's value where the setting is None."""
    for name in _CONTROLLER_AS_IS:
        sp[name] = getattr(ctl, name)
    sp["stall_steps"] = 0 if ctl.stall_after_s is None else max(1, round(ctl.stall_after_s / dt_s))
    sp["approach_speed_m_s"] = ctl.approach_speed_m_s or 0.0
    sp["line_law"] = layout.LINE_LAWS.index(ctl.line_law)
    sp["search_speed_m_s"] = ctl.search_speed_m_s if ctl.search_speed_m_s is not None else 2.0 * profile.dead_band_m_s
    sp["gain_width_m"] = ctl.gain_width_m if ctl.gain_width_m is not None else profile.line_width_m


def _rows_by_identity(items: list, row: Callable[[Any], tuple], width: int) -> np.ndarray:
    """``row(v)`` for every item as an (n, width) array, computed once per distinct object (a batch
    has few, and a frozen dataclass is not hashed per robot)."""
    first = items[0]
    if all(v is first for v in items):
        return np.broadcast_to(np.array(row(first), dtype=float), (len(items), width))
    index: dict[int, int] = {}
    rows: list[tuple] = []
    which = np.empty(len(items), dtype=np.int64)
    for k, v in enumerate(items):
        j = index.get(id(v))
        if j is None:
            j = index[id(v)] = len(rows)
            rows.append(row(v))
        which[k] = j
    return np.array(rows, dtype=float).reshape(len(rows), width)[which]


_WEIGHT_FIELDS = ("free_goal", "free_line", "obstructed_goal", "obstructed_line", "lost_goal", "lost_line")
_FAULT_FIELDS = (
    "noise_amp_m_s",
    "noise_hold_steps",
    "bias_left_m_s",
    "bias_right_m_s",
    "slip_left",
    "slip_right",
    "stuck_side",
    "stuck_step",
)


def _weight_row(w: SchemaWeights) -> tuple:
    """A weight table's values in ``_WEIGHT_FIELDS`` order, by name."""
    by_name = {
        f"{state}_{schema}": getattr(getattr(w, state), schema)
        for state in ("free", "obstructed", "lost")
        for schema in ("goal", "line")
    }
    return tuple(by_name[name] for name in _WEIGHT_FIELDS)


def _fault_row(f: FaultModel, dt_s: float) -> tuple:
    """A fault model's values in ``_FAULT_FIELDS`` order, by name (times in steps)."""
    by_name = {
        "noise_amp_m_s": f.noise_amp_m_s,
        "noise_hold_steps": max(1, round(f.noise_hold_s / dt_s)),
        "bias_left_m_s": f.bias_left_m_s,
        "bias_right_m_s": f.bias_right_m_s,
        "slip_left": f.slip_left,
        "slip_right": f.slip_right,
        "stuck_side": ("none", "left", "right").index(f.stuck),
        "stuck_step": round(f.stuck_after_s / dt_s),
    }
    return tuple(by_name[name] for name in _FAULT_FIELDS)


def robot_records(
    poses: np.ndarray, krs: np.ndarray, ws: list[SchemaWeights], fs: list[str | FaultModel], cfg: SimConfig
) -> np.ndarray:
    """One ``layout.ROBOT`` record per robot."""
    rp = np.zeros(len(krs), dtype=layout.ROBOT)
    rp["x0_m"], rp["y0_m"], rp["theta0_rad"] = poses[:, 0], poses[:, 1], poses[:, 2]
    rp["k_r"] = krs
    # one row of values per distinct weight table and fault model (a batch has few), then gathered
    for items, names, row in (
        (ws, _WEIGHT_FIELDS, _weight_row),
        (fs, _FAULT_FIELDS, lambda f: _fault_row(fault_model(f), cfg.dt_s)),
    ):
        values = _rows_by_identity(items, row, len(names))
        for k, name in enumerate(names):
            rp[name] = values[:, k]
    rp["lost_steps"] = max(1, round(cfg.controller.lost_after_s / cfg.dt_s))
    rp["stop_on_alert"] = cfg.controller.stop_on_alert  # per robot: a mission's legs differ
    return rp


def _kept(obj: Any, name: str, build: Callable[[], Any]) -> Any:
    """``build()``, computed once and kept in ``obj._cache`` (a path or a plan: they do not change)."""
    cached = obj._cache.get(name)
    if cached is None:
        cached = obj._cache[name] = build()
    return cached


def plan_columns(plan: TrajectoryPlan) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's plan tuple: segment end times [s], wheel travel at segment ends [m], wheel speeds [m/s]."""

    def build() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        a = plan.arrays()
        n = len(a["duration_s"])
        return (
            np.cumsum(a["duration_s"]) if n else np.zeros(0),
            np.cumsum(a["wheel_travel_m"]) if n else np.zeros(0),
            np.ascontiguousarray(a["v_left"]),
            np.ascontiguousarray(a["v_right"]),
        )

    return _kept(plan, "_kernel_columns", build)


def _node_odometry(plan: TrajectoryPlan, node_xy: np.ndarray) -> np.ndarray:
    """Planned wheel travel (|left| + |right|, as the odometry schedule counts it) when the axle
    reaches each node, in path order; -1 where the plan does not pass within 2 cm."""
    out = -np.ones(len(node_xy))
    if not plan.segments:
        return out
    a = plan.arrays()
    poses = plan.integrate()
    travel = np.concatenate([[0.0], np.cumsum(a["wheel_travel_m"])])
    # sample each segment finely so that a node inside a long segment is found too
    xs, ts = [], []
    for k, sgm in enumerate(plan.segments):
        n = max(1, int(math.ceil((sgm.length_m or 0.0) / 0.005)))
        x, y, th = poses[k]
        for q in range(n + 1):
            f = q / n
            if q:
                x, y, th = diff_drive_step(*poses[k], sgm.v_left, sgm.v_right, sgm.duration_s * f, plan.wheel_base_m)
            xs.append((x, y))
            ts.append(travel[k] + f * (travel[k + 1] - travel[k]))
    xs_a = np.array(xs)
    ts_a = np.array(ts)
    start = 0
    for j, p in enumerate(node_xy):
        d = np.hypot(*(xs_a[start:] - p).T)
        near = np.flatnonzero(d < 0.02)
        if len(near) == 0:
            continue
        # the plan's first pass near the node (a tour passes the factory's M four times), and on it
        # the closest sample: the first of a rotation in place there
        gaps = np.flatnonzero(np.diff(near) > 1)
        last = near[gaps[0]] if len(gaps) else near[-1]
        k = near[0] + int(np.argmin(d[near[0] : last + 1]))
        out[j] = ts_a[start + k]
        start += k
    return out


def path_arrays(path: TrackPath, plan: TrajectoryPlan, reanchor: bool) -> tuple:
    """The kernel's path tuple: geometry rows, segment flags, node marks' arc lengths [m], x, y [m],
    the track's heading arriving at each node [rad] (leaving it at the first), the planned
    odometry at each node [m] (all -1 without re-anchoring) and the other lines at the nodes
    (``TrackPath.junctions``: its chords as ``geometry.chord_geometry`` rows, where each node's start,
    and :func:`junction_windows`)."""

    def nodes() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        node_s = np.asarray(path.node_s, dtype=float)
        node_xy = np.array([path.point_at(v) for v in node_s]).reshape(-1, 2)
        # 5 mm before the node: the line the sensors follow onto its mark
        node_th = np.array([path.heading_at(max(v - 0.005, 0.0)) for v in node_s])
        return node_s, np.ascontiguousarray(node_xy[:, 0]), np.ascontiguousarray(node_xy[:, 1]), node_th

    geo = _kept(
        path,
        "_kernel_geometry",
        lambda: path_geometry(np.asarray(path.xy, dtype=float), np.asarray(path.s, dtype=float)),
    )
    flags = _kept(path, "_segment_flags", lambda: segment_flags(path.xy))
    node_s, node_x, node_y, node_th = _kept(path, "_kernel_nodes", nodes)
    if reanchor:  # kept on the plan per path: a fleet drives one stretch's plan many times
        odo = _kept(plan, "_node_odometry", dict)
        key = (node_x.tobytes(), node_y.tobytes())
        if key not in odo:
            odo[key] = _node_odometry(plan, np.column_stack([node_x, node_y]))
        node_odo = odo[key].copy()
    else:
        node_odo = -np.ones(len(node_s))
    chords, first = path.junctions
    rows = _kept(path, "_junction_rows", lambda: chord_geometry(chords))
    windows = _kept(path, "_junction_windows", lambda: junction_windows(node_s, first))
    return geo, flags, node_s, node_x, node_y, node_th, node_odo, rows, first, windows


def junction_windows(node_s: np.ndarray, first: np.ndarray) -> np.ndarray:
    """The stretches of the path within ``JUNCTION_RADIUS_M`` of a node with other lines: (from, to
    [m], node index) rows in path order, so that the kernel looks at a junction's lines only there."""
    rows = [
        (s - JUNCTION_RADIUS_M, s + JUNCTION_RADIUS_M, float(j))
        for j, s in enumerate(node_s)
        if first[j + 1] > first[j]
    ]
    return np.array(rows, dtype=float).reshape(-1, 3)


def start_segments(path: TrackPath, pose: tuple[float, float, float], forward_m: float) -> tuple[int, int]:
    """The path segments nearest the axle and the sensors at a start pose (kept on the path)."""
    cache = _kept(path, "_start_segments", dict)
    key = (pose, forward_m)
    if key not in cache:
        x0, y0, th0 = pose
        last = len(path.s) - 2
        s0, _ = path.locate(x0, y0)
        s1, _ = path.locate(x0 + forward_m * math.cos(th0), y0 + forward_m * math.sin(th0), hint_s=s0, window_m=0.2)
        cache[key] = (
            min(last, max(0, int(np.searchsorted(path.s, s0)) - 1)),
            min(last, max(0, int(np.searchsorted(path.s, s1)) - 1)),
        )
    return cache[key]
