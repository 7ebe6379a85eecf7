"""A simulation's set-up, written once: check the arguments, pack them into the kernel's records.

:func:`prepare` serves every caller of the kernel: :func:`~topotrack.simulation.engine.simulate`,
:class:`~topotrack.simulation.engine.World`, the hardware-in-the-loop run and the firmware's tables.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SimulationError
from ..execution.calibration import LineCalibration, default_calibration
from ..execution.weights import TABLE_4_6, SchemaWeights
from ..robot import load_profile
from . import packing
from .kernel.perception import delta_s_table as _table_of
from .kernel.rng import mix_seeds
from .params import FaultModel, SimConfig
from .turns import closable_rotations

if TYPE_CHECKING:
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = ["Prepared", "prepare", "seed_states", "line_calibration", "obstacle_rows"]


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
        arr = (
            np.array(seeds, dtype=object)
            if any(isinstance(v, int) and v > 2**63 - 1 for v in seeds)
            else np.asarray(seeds)
        )
    if arr.ndim != 1:
        raise SimulationError(f"seeds must be a sequence of whole numbers from 0 to 2**64 - 1 [got {seeds!r}]")
    if arr.size and arr.dtype.kind not in "iuO":
        bad = arr[0].item()
    elif arr.dtype.kind == "i":
        bad = int(arr[arr < 0][0]) if (arr < 0).any() else None
    elif arr.dtype.kind == "O":
        bad = next(
            (v for v in arr.tolist() if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**64), None
        )
    else:
        bad = None
    if bad is not None:
        raise SimulationError(f"seeds must be whole numbers from 0 to 2**64 - 1 [got {bad!r}]")
    return mix_seeds(arr.astype(np.uint64))


@functools.cache
def _default_profile() -> RobotProfile:

    return load_profile()


def _broadcast(name: str, value: Any, n: int) -> list:
    if isinstance(value, (str, FaultModel, SchemaWeights)) or np.ndim(value) == 0:
        return [value] * n
    seq = list(value)
    if len(seq) != n:
        raise SimulationError(f"{name} has {len(seq)} values for a batch of {n} robots")
    return seq


def _gains(k_r: float | Sequence[float], n: int) -> np.ndarray:
    krs = np.asarray(_broadcast("k_r", k_r, n), dtype=float) if np.ndim(k_r) else np.full(n, float(k_r))
    bad = ~(np.isfinite(krs) & (krs >= 0))
    if bad.any():
        raise SimulationError(f"the follow-line gain K_R must be a non-negative number [got {float(krs[bad][0])!r}]")
    return krs


def _poses(plan: TrajectoryPlan, start_pose: Any, n: int) -> np.ndarray:
    poses = np.array([plan.start_pose if start_pose is None else start_pose], dtype=float).reshape(-1, 3)
    if len(poses) == 1:
        return np.repeat(poses, n, axis=0)
    if len(poses) != n:
        raise SimulationError(f"start_pose has {len(poses)} poses for a batch of {n} robots")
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
        return profile.line_calibration
    return calibration or default_calibration()


def _delta_s(p: np.ndarray, cal: LineCalibration, table: np.ndarray | None) -> np.ndarray:
    """The kernel's ΔM → ΔS table: ``table`` if given (511 finite values), else the calibration's."""
    if table is None:
        return _table_of(
            np.array(cal.coefficients, dtype=float),
            p["calibration_degree"],
            p["calibration_dm_min"],
            p["calibration_dm_max"],
        )
    arr = np.ascontiguousarray(table, dtype=float)
    if arr.shape != (511,) or not np.isfinite(arr).all():
        raise SimulationError(f"delta_s_table must be 511 finite values, ΔM = -255 … 255 [got shape {arr.shape}]")
    return arr


def obstacle_rows(per_robot: Sequence[Sequence[float]]) -> np.ndarray:
    """The kernel's (N, M) obstacle table: each robot's obstacles' arc lengths [m] sorted, +inf past
    its last (M ≥ 1)."""
    seen: dict[int, np.ndarray] = {}  # a batch shares one list, or has a few: each read once
    rows = []
    for i, obs in enumerate(per_robot):
        if id(obs) not in seen:
            arr = np.asarray(obs, dtype=float).ravel() if np.size(obs) else np.zeros(0)
            if not np.isfinite(arr).all():
                raise SimulationError(f"obstacles_s of robot {i} must be finite arc lengths [m] [got {obs!r}]")
            seen[id(obs)] = np.sort(arr)
        rows.append(seen[id(obs)])
    out = np.full((len(rows), max([1, *(len(r) for r in seen.values())])), np.inf)
    if len(seen) == 1:
        out[:, : len(rows[0])] = rows[0]
        return out
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


@dataclass(frozen=True)
class Prepared:
    """The kernel's inputs for a batch (``kernel.step.run_batch``'s arguments) and what the result needs."""

    sp: np.ndarray  #: one ``layout.SHARED`` record
    rp: np.ndarray  #: one ``layout.ROBOT`` record per robot
    seeds: list  #: the seeds as given
    streams: np.ndarray  #: the random streams' states (:func:`seed_states`)
    krs: np.ndarray  #: the follow-line gains K_R
    k_init: np.ndarray  #: (N, 2) path segments nearest the axle and the sensors
    path: tuple  #: ``packing.path_arrays``
    plan: tuple  #: the plan's columns and its rotations that may close on the line
    ds_table: np.ndarray  #: ΔS [m] for each ΔM = −255 … 255
    cov_table: np.ndarray  #: the line sensors' coverage tables
    profile: RobotProfile
    calibration: LineCalibration  #: the ΔM → ΔS calibration (:func:`line_calibration`)
    n_records: int  #: rows of recording per robot (0: none)
    n_rotations: int  #: rotations in place in the plan (at least 1: the ``turns`` table's width)

    @property
    def n(self) -> int:
        return len(self.seeds)

    @property
    def dt_s(self) -> float:
        return float(self.sp["dt_s"][0])

    @property
    def n_steps(self) -> int:
        return int(self.sp["n_steps"][0])


def prepare(
    plan: TrajectoryPlan,
    path: TrackPath,
    *,
    seeds: Sequence[int] | int = (0,),
    k_r: float | Sequence[float] = 10.0,
    weights: SchemaWeights | Sequence[SchemaWeights] = TABLE_4_6,
    faults: str | FaultModel | Sequence[str | FaultModel] = "none",
    config: SimConfig | None = None,
    profile: RobotProfile | None = None,
    start_pose: Any = None,
    calibration: LineCalibration | None = None,
    delta_s_table: np.ndarray | None = None,
) -> Prepared:
    """Check a simulation's arguments (those of ``simulate``) and pack them for the kernel."""
    profile = profile or _default_profile()
    cfg = config or SimConfig()
    cal = line_calibration(profile, calibration)
    seeds_list = [seeds] if np.ndim(seeds) == 0 else list(seeds)
    n = len(seeds_list)
    if n == 0:
        raise SimulationError("simulate needs at least one robot (one seed)")
    krs = _gains(k_r, n)
    ws = _broadcast("weights", weights, n)
    fs = _broadcast("faults", faults, n)  # names or models: fault_model() once per distinct object
    sp = packing.shared_record(profile, cfg, plan.duration_s, cal)
    poses = _poses(plan, start_pose, n)
    rp = packing.robot_records(poses, krs, ws, fs, cfg)
    streams = seed_states(seeds_list)
    k_init = _start_segments(path, poses, float(sp["sensor_lead_m"][0]))
    n_rec = 0 if cfg.record_every_s is None else int(sp["n_steps"][0] // sp["record_every_steps"][0]) + 2
    closable = (
        closable_rotations(plan, path, profile, cfg.controller.rotation_window_rad)
        if cfg.controller.close_rotations
        else np.zeros(len(plan.segments), dtype=np.bool_)
    )
    return Prepared(
        sp,
        rp,
        seeds_list,
        streams,
        krs,
        k_init,
        packing.path_arrays(path, plan, cfg.controller.reanchor_at_marks),
        (*packing.plan_columns(plan), closable),
        _delta_s(sp[0], cal, delta_s_table),
        packing.sensor_coverage(profile)[0],
        profile,
        cal,
        n_rec,
        max(1, sum(sg.kind == "rotate" for sg in plan.segments)),
    )
