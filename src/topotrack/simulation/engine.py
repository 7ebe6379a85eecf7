"""Run a batch of simulated robots: check the inputs, pack them, call the compiled kernel, unpack.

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
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..execution.perception import LineCalibration, default_calibration
from ..execution.schemas import TABLE_4_6, SchemaWeights
from . import packing
from .kernel import layout
from .kernel.perception import delta_s_table
from .kernel.rng import mix_seeds
from .kernel.step import run_batch
from .turns import closable_rotations
from .params import FaultModel, SimConfig
from .result import SimResult

if TYPE_CHECKING:
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = ["simulate", "compile_kernel", "seed_states", "line_calibration", "result_of"]


def seed_states(seeds: Sequence[int]) -> np.ndarray:
    """Each robot's random-stream state (uint64) from its seed: splitmix64's output function applied
    twice to the seed, so that neighbouring seeds start far apart in the stream.

    >>> seed_states([0, 1, 2]).dtype, len(set(seed_states(range(1000)).tolist()))
    (dtype('uint64'), 1000)
    >>> int(seed_states([2**64 - 1, 1])[0]) == int(seed_states([2**64 - 1])[0])
    True
    """
    if isinstance(seeds, np.ndarray):
        arr = seeds
    else:  # whole numbers as given: numpy would read [2**63, 1] as floats and lose the low bits
        seeds = list(seeds)
        arr = np.array(seeds, dtype=object) if any(isinstance(v, int) and v > 2**63 - 1 for v in seeds) \
            else np.asarray(seeds)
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
    return mix_seeds(arr.astype(np.uint64))


def _run_watched(kernel: Callable, args: tuple, out: np.ndarray, duration_s: float,
                 progress: Callable[[float], None]) -> None:
    """Run the kernel (it releases the GIL) while a helper thread reports its progress."""
    import threading

    stop = threading.Event()

    def watch() -> None:
        while not stop.wait(0.1):
            progress(float(np.mean(np.minimum(out["t_end_s"] / duration_s, 1.0))))

    watcher = threading.Thread(target=watch, name="topotrack-progress", daemon=True)
    watcher.start()
    try:
        kernel(*args)
    finally:
        stop.set()
        watcher.join()
    progress(1.0)


@functools.cache
def _default_profile() -> RobotProfile:
    from ..robot import load_profile

    return load_profile()


def _broadcast(name: str, value: Any, n: int) -> list:
    if isinstance(value, (str, FaultModel, SchemaWeights)) or np.ndim(value) == 0:
        return [value] * n
    seq = list(value)
    if len(seq) != n:
        raise ValueError(f"{name} has {len(seq)} values for a batch of {n} robots")
    return seq


def _gains(k_r: float | Sequence[float], n: int) -> np.ndarray:
    krs = np.asarray(_broadcast("k_r", k_r, n), dtype=float) if np.ndim(k_r) else np.full(n, float(k_r))
    bad = ~(np.isfinite(krs) & (krs >= 0))
    if bad.any():
        raise ValueError(f"the follow-line gain K_R must be a non-negative number [got {float(krs[bad][0])!r}]")
    return krs


def _poses(plan: TrajectoryPlan, start_pose: Any, n: int) -> np.ndarray:
    poses = np.array([plan.start_pose if start_pose is None else start_pose], dtype=float).reshape(-1, 3)
    if len(poses) == 1:
        return np.repeat(poses, n, axis=0)
    if len(poses) != n:
        raise ValueError(f"start_pose has {len(poses)} poses for a batch of {n} robots")
    return poses


def _start_segments(path: TrackPath, poses: np.ndarray, lead_m: float) -> np.ndarray:
    """(N, 2) path segments nearest each robot's axle and sensors at its start pose."""
    if (poses == poses[0]).all():  # the usual case: one start pose for the whole batch
        distinct, which = poses[:1], np.zeros(len(poses), dtype=np.int64)
    else:
        distinct, which = np.unique(poses, axis=0, return_inverse=True)
    k = [packing.start_segments(path, tuple(float(v) for v in p), lead_m) for p in distinct]
    return np.array(k, dtype=np.int64).reshape(-1, 2)[which.ravel()]


def line_calibration(profile: RobotProfile, calibration: LineCalibration | None = None) -> LineCalibration:
    """The ΔM → ΔS calibration a run uses: ``calibration``, else the profile's, else the fit to Table 4.1."""
    if calibration is None and profile.line_calibration is not None:
        lc = profile.line_calibration
        return LineCalibration(lc.coefficients, lc.degree, lc.dm_min, lc.dm_max, lc.rms_residual_m, {})
    return calibration or default_calibration()


def _delta_s(p: np.ndarray, cal: LineCalibration, table: np.ndarray | None) -> np.ndarray:
    """The kernel's ΔM → ΔS table: ``table`` if given (511 finite values), else the calibration's."""
    if table is None:
        return delta_s_table(np.array(cal.coefficients, dtype=float), p["calibration_degree"],
                             p["calibration_dm_min"], p["calibration_dm_max"])
    arr = np.ascontiguousarray(table, dtype=float)
    if arr.shape != (511,) or not np.isfinite(arr).all():
        raise ValueError(f"delta_s_table must be 511 finite values, ΔM = -255 … 255 [got shape {arr.shape}]")
    return arr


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
    delta_s_table: np.ndarray | None = None,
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
        profile: the robot; default ``asuro``. It needs ``[line_sensors]``, ``[bumpers]`` and
            ``[encoders]``, and in dynamic mode ``[motors]`` and ``[speed_control]``
            (``ProfileError`` naming the missing section otherwise).
        start_pose: default the plan's start pose; one (x, y, θ) for all or one per robot.
        obstacles_s: arc lengths along ``path`` where obstacles stand [m].
        calibration: ΔM→ΔS calibration of the line sensors; default the profile's
            ``[line_calibration]`` if it has one, else the fit to Table 4.1.
        delta_s_table: ΔS [m] for each ΔM = −255 … 255 (511 values) in place of the calibration's
            (the firmware's integer table, ``topotrack.firmware``).
        progress: called about ten times a second from a helper thread with the fraction done
            (simulated time over the plan's duration, averaged over the batch, 0…1), and with 1.0
            at the end.
    """
    profile = profile or _default_profile()
    cfg = config or SimConfig()
    cal = line_calibration(profile, calibration)
    seeds_list = [seeds] if np.ndim(seeds) == 0 else list(seeds)
    n = len(seeds_list)
    if n == 0:
        raise ValueError("simulate needs at least one robot (one seed)")
    krs = _gains(k_r, n)
    ws = _broadcast("weights", weights, n)
    fs = _broadcast("faults", faults, n)  # names or models: fault_model() once per distinct object
    sp = packing.shared_record(profile, cfg, plan.duration_s, cal)
    poses = _poses(plan, start_pose, n)
    rp = packing.robot_records(poses, krs, ws, fs, cfg)
    seeds_u = seed_states(seeds_list)
    k_init = _start_segments(path, poses, float(sp["sensor_lead_m"][0]))
    n_rec = 0 if cfg.record_every_s is None else int(sp["n_steps"][0] // sp["record_every_steps"][0]) + 2
    out = np.zeros(n, dtype=layout.RESULT)
    rec = np.zeros((n, n_rec), dtype=layout.RECORD)
    written = np.zeros(n, dtype=np.int64)
    hists = np.zeros((n, 2, int(sp["control_window_periods"][0]) + 1), dtype=np.int64)
    cov_table, _, _ = packing.sensor_coverage(profile)
    turns = np.full((n, max(1, sum(sg.kind == "rotate" for sg in plan.segments))), np.nan)
    t0 = time.perf_counter()
    closable = (closable_rotations(plan, path, profile, cfg.rotation_window_rad) if cfg.close_rotations
                else np.zeros(len(plan.segments), dtype=np.bool_))
    args = (sp, rp, seeds_u, k_init, packing.path_arrays(path, plan, cfg.reanchor_at_marks),
            (*packing.plan_columns(plan), closable),
            np.sort(np.asarray(obstacles_s, dtype=float)), _delta_s(sp[0], cal, delta_s_table), cov_table, hists,
            out, rec, written, turns)
    if progress is None:
        run_batch(*args)
    else:
        _run_watched(run_batch, args, out, max(plan.duration_s, cfg.dt_s), progress)
    wall = time.perf_counter() - t0
    return result_of(out, rec, written, turns, rp, seeds_list, krs, profile, wall)


def result_of(out: np.ndarray, rec: np.ndarray, written: np.ndarray, turns: np.ndarray, rp: np.ndarray, seeds: list,
            krs: np.ndarray, profile: RobotProfile, wall_s: float) -> SimResult:
    """The :class:`SimResult` of a batch from the kernel's records (``layout.RESULT``, ``RECORD``)."""
    n_err = np.maximum(out["n_samples"], 2).astype(float)
    outcome = np.array(layout.OUTCOMES)[out["outcome"]]
    max_err = out["max_error_m"].copy()
    return SimResult(
        max_error_m=max_err,
        rms_error_m=np.sqrt(out["sum_sq_error_m2"] / (n_err * (n_err - 1))),
        sum_sq_error_m2=out["sum_sq_error_m2"].copy(),
        n_samples=out["n_samples"].copy(),
        left_track=max_err > profile.line_width_m / 2,
        outcome=outcome,
        completed=(outcome == "done") & (out["goal_distance_m"] < 0.05),
        time_s=out["t_end_s"].copy(),
        distance_m=out["distance_m"].copy(),
        goal_distance_m=out["goal_distance_m"].copy(),
        final_pose=np.column_stack([out["x_end_m"], out["y_end_m"], out["theta_end_rad"]]),
        estimated_final_pose=np.column_stack([out["x_est_end_m"], out["y_est_end_m"], out["theta_est_end_rad"]]),
        stop_progress_m=out["stop_progress_m"].copy(),
        left_at_m=np.where(out["left_progress_m"] >= 0, out["left_progress_m"], np.nan),
        left_at_s=np.where(out["left_time_s"] >= 0, out["left_time_s"], np.nan),
        series=rec.view(np.float64).reshape(rec.shape + (len(layout.REC_NAMES),)),
        n_records=written,
        turn_error_rad=[turns[i, : min(int(k), turns.shape[1])].copy() for i, k in enumerate(out["turns_done"])],
        params={"seed": np.array(seeds), "k_r": krs, "noise_amp_m_s": rp["noise_amp_m_s"].copy(),
                "bias_right_m_s": rp["bias_right_m_s"].copy(), "p_goal": rp["free_goal"].copy(),
                "p_line": rp["free_line"].copy()},
        wall_s=wall_s,
    )


def compile_kernel() -> float:
    """Compile (or load from the on-disk cache) the kernel; returns the seconds it took."""
    t0 = time.perf_counter()
    from ..maps.io import build_map
    from ..maps.track import TrackPath
    from ..planning.routes import plan_route
    from ..planning.trajectory import plan_trajectory

    m = build_map("warm-up", [("A", 0.0, 0.0), ("B", 0.2, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (0.2, 0)])])
    r = plan_route(m, "A", "B")
    simulate(plan_trajectory([(0.0, 0.0), (0.2, 0.0)]), TrackPath.from_route(m, r), config=SimConfig(max_time_s=0.01))
    return time.perf_counter() - t0
