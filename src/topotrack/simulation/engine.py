"""Run a batch of simulated robots: pack the inputs into arrays, call the compiled kernel.

>>> from topotrack.maps import load_map
>>> from topotrack.maps.track import TrackPath
>>> from topotrack.planning.routes import plan_route
>>> from topotrack.planning.trajectory import plan_trajectory
>>> from topotrack.planning.waypoints import route_waypoints
>>> m = load_map("straight")
>>> route = plan_route(m, "S", "E")
>>> plan = plan_trajectory(route_waypoints(m, route), start_heading=1.5707963267948966)
>>> res = simulate(plan, TrackPath.from_route(m, route), seeds=[1, 2])
>>> res.outcome.tolist(), bool(res.max_error_m.max() < 0.001)  # Table 4.6 weights, line sensors
(['done', 'done'], True)
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..execution.perception import LineCalibration, default_calibration
from ..execution.schemas import TABLE_4_6, SchemaWeights
from . import layout as L
from .params import FaultModel, SimConfig, fault_model
from .result import SimResult

if TYPE_CHECKING:
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = ["simulate", "compile_kernel", "motor_discretisation", "seed_states"]


def motor_discretisation(profile: RobotProfile, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold matrices of the PMDC motor with its reflected load.

    State (current [A], motor speed [rad/s]); inputs (armature voltage [V], load torque [N·m]):
    L di/dt = V − R i − k_e ω,  J dω/dt = k_t i − b ω − τ.
    J adds half the robot's mass at the wheel, reflected through the gearbox (÷ G² η).
    """
    from scipy.linalg import expm

    mo = profile.require("motors")
    r = profile.wheel_radius_m
    j = mo.rotor_inertia_kg_m2 + 0.5 * mo.robot_mass_kg * r * r / (mo.gear_ratio**2 * mo.gear_efficiency)
    a = np.array([[-mo.resistance_ohm / mo.inductance_h, -mo.back_emf_v_s_per_rad / mo.inductance_h],
                  [mo.torque_n_m_per_a / j, -mo.viscous_n_m_s_per_rad / j]])
    b = np.array([[1.0 / mo.inductance_h, 0.0], [0.0, -1.0 / j]])
    big = np.zeros((4, 4))
    big[:2, :2] = a * dt_s
    big[:2, 2:] = b * dt_s
    e = expm(big)
    return e[:2, :2], e[:2, 2:]


def _broadcast(name: str, value: Any, n: int) -> list:
    if isinstance(value, (str, FaultModel, SchemaWeights)) or np.ndim(value) == 0:
        return [value] * n
    seq = list(value)
    if len(seq) != n:
        raise ValueError(f"{name} has {len(seq)} values for a batch of {n} robots")
    return seq


def _rows_by_identity(items: list, row: Callable[[Any], tuple], width: int) -> np.ndarray:
    """``row(v)`` for every item as an (n, width) array, computed once per distinct object (a batch
    has few; hashing a frozen dataclass per robot cost more than the rest of the set-up)."""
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


def _fault_row(f: FaultModel, dt_s: float) -> tuple:
    """A fault model's values in the kernel's ``rp`` columns NOISE_AMP … STUCK_STEP (times in steps)."""
    return (f.noise_amp_m_s, max(1, round(f.noise_hold_s / dt_s)), f.bias_left_m_s, f.bias_right_m_s, f.slip_left,
            f.slip_right, ("none", "left", "right").index(f.stuck), round(f.stuck_after_s / dt_s))


def _kept(obj: Any, name: str, build: Callable[[], Any]) -> Any:
    """``build()``, computed once and kept on ``obj`` (a frozen path or plan: they do not change)."""
    cached = obj.__dict__.get(name)
    if cached is None:
        cached = obj.__dict__[name] = build()
    return cached


def _shared_params(profile: RobotProfile, cfg: SimConfig, plan_duration: float, cal: LineCalibration) -> np.ndarray:
    sp = np.zeros(L.N_SP)
    sp[L.DT] = cfg.dt_s
    sp[L.WHEEL_BASE] = profile.wheel_base_m
    sp[L.WHEEL_RADIUS] = profile.wheel_radius_m
    sp[L.V_MAX] = profile.max_speed_m_s
    sp[L.DEAD_BAND] = profile.dead_band_m_s
    sp[L.LINE_HALF_WIDTH] = profile.line_width_m / 2
    sp[L.GAIN_WIDTH] = cfg.gain_width_m if cfg.gain_width_m is not None else profile.line_width_m
    sp[L.MODE] = ("kinematic", "dynamic").index(cfg.mode)
    sp[L.SCHEDULE] = ("time", "odometry").index(cfg.schedule)
    sp[L.OFFSET_SOURCE] = ("sensors", "cdrt-axle", "cdrt-sensor").index(cfg.offset_source)
    ls = profile.line_sensors
    if ls is None:
        if cfg.offset_source == "sensors":
            profile.require("line_sensors")
        sp[L.SENS_HALF] = 0.005
        sp[L.SENS_SIGMA] = 0.002
        sp[L.CONTRAST_L] = sp[L.CONTRAST_R] = 50.0
        sp[L.FLOOR_L] = sp[L.FLOOR_R] = 180.0
        sp[L.MARK_RATIO] = 0.5
    else:
        sp[L.SENS_FORWARD] = ls.forward_m
        sp[L.SENS_HALF] = ls.half_spacing_m
        sp[L.SENS_SIGMA] = ls.spot_sigma_m
        sp[L.FLOOR_L] = ls.floor_left
        sp[L.FLOOR_R] = ls.floor_right
        sp[L.CONTRAST_L] = ls.contrast_left
        sp[L.CONTRAST_R] = ls.contrast_right
        sp[L.MARK_RATIO] = ls.mark_contrast_ratio
        sp[L.MARK_HALF_WIDTH] = ls.mark_width_m / 2
        sp[L.MARK_HALF_LENGTH] = ls.mark_length_m / 2
        sp[L.READ_NOISE] = ls.noise_std
    enc = profile.encoders
    ticks = enc.ticks_per_turn if enc is not None else 40
    sp[L.TICK_LENGTH] = 2 * math.pi * profile.wheel_radius_m / ticks
    if cfg.mode == "dynamic":
        mo = profile.require("motors")
        sc = profile.require("speed_control")
        profile.require("encoders")
        ad, bd = motor_discretisation(profile, cfg.dt_s)
        sp[[L.AD00, L.AD01, L.AD10, L.AD11]] = ad.ravel()
        sp[[L.BD00, L.BD01, L.BD10, L.BD11]] = bd.ravel()
        sp[L.SUPPLY_V] = mo.supply_v
        sp[L.WHEEL_PER_MOTOR] = profile.wheel_radius_m / mo.gear_ratio
        sp[L.COULOMB] = mo.coulomb_n_m
        sp[L.KT] = mo.torque_n_m_per_a
        sp[L.PID_PERIOD_STEPS] = max(1, round(sc.period_s / cfg.dt_s))
        sp[L.PID_WINDOW] = max(1, round(sc.window_s / sc.period_s))
        sp[L.KP] = sc.kp_duty_s_per_m
        sp[L.KI] = sc.ki_duty_per_m
        sp[L.KD] = sc.kd_duty_s2_per_m
        v_noload = mo.supply_v / mo.back_emf_v_s_per_rad * profile.wheel_radius_m / mo.gear_ratio
        sp[L.FF_GAIN] = mo.duty_max / v_noload if sc.feedforward else 0.0
        sp[L.DUTY_MAX] = mo.duty_max
    else:
        sp[L.PID_PERIOD_STEPS] = 1
        sp[L.PID_WINDOW] = 1
        sp[L.DUTY_MAX] = 255
    max_time = cfg.max_time_s if cfg.max_time_s is not None else 1.5 * plan_duration + 10.0
    sp[L.N_STEPS] = int(math.ceil(max_time / cfg.dt_s))
    every = cfg.record_every_s if cfg.record_every_s else max_time
    sp[L.RECORD_EVERY] = max(1, round(every / cfg.dt_s))
    sp[L.OBSTACLE_RADIUS] = cfg.obstacle_radius_m
    sp[L.FRONT] = cfg.bumper_m
    sp[L.LOCATE_WINDOW] = 200
    sp[L.POLY_DEGREE] = cal.degree
    sp[L.FLOOR_SEEN] = cfg.floor_fraction
    sp[L.POLY_DM_MIN] = cal.dm_min
    sp[L.POLY_DM_MAX] = cal.dm_max
    sp[L.STALL_STEPS] = 0 if cfg.stall_after_s is None else max(1, round(cfg.stall_after_s / cfg.dt_s))
    sp[L.REANCHOR] = 1.0 if cfg.reanchor_at_marks else 0.0
    return sp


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
    from ..kinematics import diff_drive_step

    for k, sgm in enumerate(plan.segments):
        n = max(1, int(math.ceil((sgm.length_m or 0.0) / 0.005)))
        x, y, th = poses[k]
        for q in range(n + 1):
            f = q / n
            if q:
                x, y, th = diff_drive_step(*poses[k], sgm.v_left, sgm.v_right, sgm.duration_s * f,
                                           plan.wheel_base_m)
            xs.append((x, y))
            ts.append(travel[k] + f * (travel[k + 1] - travel[k]))
    xs_a = np.array(xs)
    ts_a = np.array(ts)
    start = 0
    for j, p in enumerate(node_xy):
        d = np.hypot(*(xs_a[start:] - p).T)
        if len(d) == 0:
            break
        k = int(np.argmin(d))
        if d[k] < 0.02:
            out[j] = ts_a[start + k]
            start += k
    return out


@functools.cache
def _default_profile() -> RobotProfile:
    from ..robot import load_profile

    return load_profile("asuro")


def _plan_columns(plan: TrajectoryPlan) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's plan arrays (segment end times, wheel travel at segment ends, wheel speeds), kept
    on the plan."""
    def build() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        a = plan.arrays()
        n = len(a["duration_s"])
        return (np.cumsum(a["duration_s"]) if n else np.zeros(0), np.cumsum(a["wheel_travel_m"]) if n else np.zeros(0),
                np.ascontiguousarray(a["v_left"]), np.ascontiguousarray(a["v_right"]))

    return _kept(plan, "_kernel_columns", build)


def _node_points(path: TrackPath) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc lengths and x, y of the path's node marks, kept on the path."""
    def build() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        node_s = np.asarray(path.node_s, dtype=float)
        node_xy = np.array([path.point_at(v) for v in node_s]).reshape(-1, 2)
        return node_s, np.ascontiguousarray(node_xy[:, 0]), np.ascontiguousarray(node_xy[:, 1])

    return _kept(path, "_kernel_nodes", build)


def _segment_flags(path: TrackPath) -> np.ndarray:
    """The kernel's per-segment flags (``kernel.TURN_AHEAD``, ``kernel.STRAIGHT``), kept on the path."""
    def build() -> np.ndarray:
        from .kernel import STRAIGHT, TURN_AHEAD

        turn = _compute_turn_ahead(path)
        d = np.diff(np.asarray(path.xy, dtype=float), axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        u = d / np.where(ln > 0, ln, 1.0)[:, None]
        # consecutive segments on one line: same direction to within 1e-9 rad (and neither of zero length)
        same = (np.abs(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]) < 1e-9) & (np.einsum("ij,ij->i", u[:-1], u[1:]) > 0)
        same &= (ln[:-1] > 0) & (ln[1:] > 0)
        straight = np.ones(len(d), dtype=bool)
        straight[1:] &= same
        straight[:-1] &= same
        return np.where(turn, TURN_AHEAD, 0).astype(np.uint8) | np.where(straight & ~turn, STRAIGHT, 0).astype(np.uint8)

    return _kept(path, "_segment_flags", build)


def _geometry(path: TrackPath) -> np.ndarray:
    """The kernel's per-point geometry rows (:func:`kernel.path_geometry`), kept on the path."""
    from .kernel import path_geometry

    return _kept(path, "_kernel_geometry",
                 lambda: path_geometry(np.asarray(path.xy, dtype=float), np.asarray(path.s, dtype=float)))


def _compute_turn_ahead(path: TrackPath, lookahead: int = 25, min_turn_deg: float = 5.0) -> np.ndarray:
    """Per path segment: does the path turn by more than ``min_turn_deg`` within ``lookahead`` segments?"""
    d = np.diff(path.xy, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi) > math.radians(min_turn_deg)
    # also a sharp change accumulated over a few segments (a tight arc is many small turns)
    acc = np.abs((h[np.minimum(np.arange(len(h)) + 5, len(h) - 1)] - h + np.pi) % (2 * np.pi) - np.pi)
    flag = np.concatenate([turn, [False]]) | (acc > math.radians(min_turn_deg))
    out = np.zeros(len(h), dtype=np.bool_)
    idx = np.flatnonzero(flag)
    for j in idx:  # mark the segments that have this vertex within their look-ahead
        out[max(0, j - lookahead - 1): j + 1] = True
    return out


def _start_segments(path: TrackPath, pose: tuple[float, float, float], forward_m: float) -> tuple[int, int]:
    """The path segments nearest the axle and the sensors at a start pose (kept on the path)."""
    cache = _kept(path, "_start_segments", dict)
    key = (pose, forward_m)
    if key not in cache:
        x0, y0, th0 = pose
        last = len(path.s) - 2
        s0, _ = path.locate(x0, y0)
        s1, _ = path.locate(x0 + forward_m * math.cos(th0), y0 + forward_m * math.sin(th0), hint_s=s0, window_m=0.2)
        cache[key] = (min(last, max(0, int(np.searchsorted(path.s, s0)) - 1)),
                      min(last, max(0, int(np.searchsorted(path.s, s1)) - 1)))
    return cache[key]


def seed_states(seeds: Sequence[int]) -> np.ndarray:
    """Each robot's random-stream state (uint64) from its seed: splitmix64's output function applied
    twice to the seed, so that neighbouring seeds start far apart in the stream.

    >>> seed_states([0, 1, 2]).dtype, len(set(seed_states(range(1000)).tolist()))
    (dtype('uint64'), 1000)
    """
    arr = np.asarray(seeds)
    if arr.ndim != 1:
        raise ValueError(f"seeds must be a sequence of whole numbers from 0 to 2**64 - 1 [got {seeds!r}]")
    if arr.size and arr.dtype.kind not in "iuO":
        bad = arr[0].item()
    elif arr.dtype.kind == "i":
        bad = int(arr[arr < 0][0]) if (arr < 0).any() else None
    elif arr.dtype.kind == "O":
        bad = next((v for v in arr.tolist() if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**64),
                   None)
    else:
        bad = None
    if bad is not None:
        raise ValueError(f"seeds must be whole numbers from 0 to 2**64 - 1 [got {bad!r}]")
    from .kernel import mix_seeds

    return mix_seeds(arr.astype(np.uint64))


def _run_watched(kernel: Callable, args: tuple, out: np.ndarray, duration_s: float,
                 progress: Callable[[float], None]) -> None:
    """Run the kernel (it releases the GIL) while a helper thread reports its progress."""
    import threading

    stop = threading.Event()

    def watch() -> None:
        while not stop.wait(0.1):
            progress(float(np.mean(np.minimum(out[:, L.T_END] / duration_s, 1.0))))

    watcher = threading.Thread(target=watch, name="topotrack-progress", daemon=True)
    watcher.start()
    try:
        kernel(*args)
    finally:
        stop.set()
        watcher.join()
    progress(1.0)


def simulate(
    plan: TrajectoryPlan,
    path: TrackPath,
    *,
    seeds: Sequence[int] | int = (0,),
    k_r: float | Sequence[float] = 10.0,
    weights: SchemaWeights | Sequence[SchemaWeights] = TABLE_4_6,
    faults: str | FaultModel | Sequence[str | FaultModel] = "none",
    config: SimConfig | None = None,
    profile: RobotProfile | None = None,
    start_pose: tuple[float, float, float] | Sequence[tuple[float, float, float]] | None = None,
    obstacles_s: Sequence[float] = (),
    calibration: LineCalibration | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimResult:
    """Simulate a batch of robots driving ``plan`` on ``path``.

    The batch has one robot per seed; ``k_r``, ``weights`` and ``faults`` are one value for all
    or one per robot. Each robot's random stream starts from its seed (:func:`seed_states`): the
    same seed and inputs give the same run, whatever else is in the batch.

    Parameters:
        plan: planned segments (their wheel speeds are the follow-goal behaviour).
        path: the track being driven (the lateral error is measured against it).
        seeds: an int (one robot) or one per robot.
        k_r: the follow-line gain K_R.
        weights: the schema controller's weight table (default Table 4.6).
        faults: ``"none"``, ``"light"``, ``"severe"`` or a :class:`FaultModel`.
        config: time step, mode, schedule, offset source, recording (see :class:`SimConfig`).
        profile: the robot; default ``asuro``.
        start_pose: default the plan's start pose; one (x, y, θ) for all or one per robot.
        obstacles_s: arc lengths along ``path`` where obstacles stand [m].
        calibration: ΔM→ΔS calibration of the line sensors; default the profile's
            ``[line_calibration]`` if it has one, else the fit to Table 4.1.
        progress: called about ten times a second from a helper thread with the fraction done
            (simulated time over the plan's duration, averaged over the batch, 0…1), and with 1.0
            at the end.
    """
    from .kernel import coverage_table, run_batch

    if profile is None:
        profile = _default_profile()
    cfg = config or SimConfig()
    if calibration is None and profile.line_calibration is not None:
        lc = profile.line_calibration
        calibration = LineCalibration(lc.coefficients, lc.degree, lc.dm_min, lc.dm_max, lc.rms_residual_m, {})
    cal = calibration or default_calibration()
    seeds_list = [seeds] if np.ndim(seeds) == 0 else list(seeds)
    n = len(seeds_list)
    if n == 0:
        raise ValueError("simulate needs at least one robot (one seed)")
    krs = np.asarray(_broadcast("k_r", k_r, n), dtype=float) if np.ndim(k_r) else np.full(n, float(k_r))
    bad = ~(np.isfinite(krs) & (krs >= 0))
    if bad.any():
        raise ValueError(f"the follow-line gain K_R must be a non-negative number [got {float(krs[bad][0])!r}]")
    ws = _broadcast("weights", weights, n)
    fs = _broadcast("faults", faults, n)  # names or models: fault_model() once per distinct object, below

    seg_t_end, seg_travel_end, seg_vl, seg_vr = _plan_columns(plan)
    sp = _shared_params(profile, cfg, plan.duration_s, cal)
    poses = np.array([plan.start_pose if start_pose is None else start_pose], dtype=float).reshape(-1, 3)
    if len(poses) == 1:
        poses = np.repeat(poses, n, axis=0)
    elif len(poses) != n:
        raise ValueError(f"start_pose has {len(poses)} poses for a batch of {n} robots")

    rp = np.zeros((n, L.N_RP))
    rp[:, L.X0], rp[:, L.Y0], rp[:, L.TH0] = poses[:, 0], poses[:, 1], poses[:, 2]
    rp[:, L.KR] = krs
    # one row of values per distinct weight table and fault model (a batch has few), then gathered
    w_cols = [L.W_FREE_GOAL, L.W_FREE_LINE, L.W_OBST_GOAL, L.W_OBST_LINE, L.W_LOST_GOAL, L.W_LOST_LINE]
    f_cols = [L.NOISE_AMP, L.HOLD_STEPS, L.BIAS_L, L.BIAS_R, L.SLIP_L, L.SLIP_R, L.STUCK_SIDE, L.STUCK_STEP]
    for items, cols, row in (
        (ws, w_cols, lambda w: (w.free.goal, w.free.line, w.obstructed.goal, w.obstructed.line, w.lost.goal,
                                w.lost.line)),
        (fs, f_cols, lambda f: _fault_row(fault_model(f), cfg.dt_s)),
    ):
        rp[:, cols] = _rows_by_identity(items, row, len(cols))
    rp[:, L.LOST_STEPS] = max(1, round(cfg.lost_after_s / cfg.dt_s))
    rp[:, L.STOP_ON_ALERT] = 1.0 if cfg.stop_on_alert else 0.0

    seeds_u = seed_states(seeds_list)
    k_init = np.empty((n, 2), dtype=np.int64)
    if (poses == poses[0]).all():  # the usual case: one start pose for the whole batch
        distinct_poses, which_pose = poses[:1], np.zeros(n, dtype=np.int64)
    else:
        distinct_poses, which_pose = np.unique(poses, axis=0, return_inverse=True)
    k_init[:] = np.array([_start_segments(path, tuple(float(v) for v in p), float(sp[L.SENS_FORWARD]))
                          for p in distinct_poses], dtype=np.int64).reshape(-1, 2)[which_pose.ravel()]

    n_rec = 0 if cfg.record_every_s is None else int(sp[L.N_STEPS] // sp[L.RECORD_EVERY]) + 2
    out = np.zeros((n, L.N_OUT))
    rec = np.zeros((n, n_rec, L.N_REC))
    written = np.zeros(n, dtype=np.int64)
    cov_table, sp[L.COV_P0], sp[L.COV_INV_STEP] = coverage_table(float(sp[L.LINE_HALF_WIDTH]),
                                                                 float(sp[L.MARK_HALF_WIDTH]), float(sp[L.SENS_SIGMA]))
    t0 = time.perf_counter()
    node_s, node_x, node_y = _node_points(path)
    args = (sp, rp, seeds_u, k_init, _geometry(path), _segment_flags(path), node_s, node_x, node_y,
            _node_odometry(plan, np.column_stack([node_x, node_y])) if cfg.reanchor_at_marks else -np.ones(len(node_s)),
            np.sort(np.asarray(obstacles_s, dtype=float)), seg_t_end, seg_travel_end, seg_vl, seg_vr,
            np.array(cal.coefficients, dtype=float), cov_table, out, rec, written)
    if progress is None:
        run_batch(*args)
    else:
        _run_watched(run_batch, args, out, max(plan.duration_s, cfg.dt_s), progress)
    wall = time.perf_counter() - t0

    n_err = np.maximum(out[:, L.N_ERR], 2)
    outcome = np.array(L.OUTCOMES)[out[:, L.OUTCOME].astype(np.int64)]
    max_err = out[:, L.MAX_ERR]
    return SimResult(
        max_error_m=max_err,
        rms_error_m=np.sqrt(out[:, L.SUM_SQ_ERR] / (n_err * (n_err - 1))),
        sum_sq_error_m2=out[:, L.SUM_SQ_ERR].copy(),
        n_samples=out[:, L.N_ERR].astype(np.int64),
        left_track=max_err > profile.line_width_m / 2,
        outcome=outcome,
        completed=(outcome == "done") & (out[:, L.GOAL_DIST] < 0.05),
        time_s=out[:, L.T_END],
        distance_m=out[:, L.DISTANCE],
        goal_distance_m=out[:, L.GOAL_DIST],
        final_pose=out[:, [L.X_END, L.Y_END, L.TH_END]],
        estimated_final_pose=out[:, [L.XE_END, L.YE_END, L.TH_E_END]],
        stop_progress_m=out[:, L.STOP_S],
        left_at_m=np.where(out[:, L.LEFT_S] >= 0, out[:, L.LEFT_S], np.nan),
        left_at_s=np.where(out[:, L.LEFT_T] >= 0, out[:, L.LEFT_T], np.nan),
        series=rec,
        n_records=written,
        params={"seed": np.array(seeds_list), "k_r": krs,
                "noise_amp_m_s": rp[:, L.NOISE_AMP], "bias_right_m_s": rp[:, L.BIAS_R],
                "p_goal": rp[:, L.W_FREE_GOAL], "p_line": rp[:, L.W_FREE_LINE]},
        wall_s=wall,
    )


def compile_kernel() -> float:
    """Compile (or load from the on-disk cache) the kernel; returns the seconds it took."""
    t0 = time.perf_counter()
    from ..maps.model import TopoMap
    from ..maps.track import TrackPath
    from ..planning.routes import plan_route
    from ..planning.trajectory import plan_trajectory

    m = TopoMap.build("warm-up", [("A", 0.0, 0.0), ("B", 0.2, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (0.2, 0)])])
    r = plan_route(m, "A", "B")
    simulate(plan_trajectory([(0.0, 0.0), (0.2, 0.0)]), TrackPath.from_route(m, r), config=SimConfig(max_time_s=0.01))
    return time.perf_counter() - t0
