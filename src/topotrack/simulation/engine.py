"""Run robots in the compiled kernel: :func:`simulate` a batch to its end, or step a :class:`World` in windows.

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

The same run, half a second at a time:

>>> world = World(plan, TrackPath.from_route(m, route), seeds=[1, 2])
>>> world.advance(0.5).state["t_s"].round(9).tolist()
[0.5, 0.5]
>>> while not world.done:
...     _ = world.advance(world.t_s + 0.5)
>>> bool((world.result().max_error_m == res.max_error_m).all())
True
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import numba
import numpy as np

from ..errors import SimulationError
from ..execution.calibration import LineCalibration
from ..execution.weights import TABLE_4_6, SchemaWeights
from ..maps.io import build_map
from ..maps.track import TrackPath
from ..planning.routes import plan_route
from ..planning.trajectory import plan_trajectory
from .kernel import layout
from .kernel.start import at_rest, variant
from .kernel.step import run_batch
from .params import STATES, FaultModel, SimConfig
from .prepare import line_calibration, obstacle_rows, prepare, seed_states
from .result import SimResult

if TYPE_CHECKING:
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = ["simulate", "World", "compile_kernel", "seed_states", "line_calibration", "result_of"]

#: the numeric fields of :attr:`World.state`, as the kernel's state record names them
_STATE_COLUMNS = (
    "x_m",
    "y_m",
    "theta_rad",
    "t_s",
    "x_est_m",
    "y_est_m",
    "theta_est_rad",
    "progress_m",
    "lateral_error_m",
    "segment",
    "distance_m",
)


class World:
    """A batch of robots driving ``plan`` on ``path`` (the arguments of :func:`simulate`), advanced
    in windows of simulated time: :meth:`advance` steps every robot up to a time and stops, so a
    caller can look at :attr:`state` and change what the robots' bump switches touch
    (:meth:`set_obstacles`) between windows. Advanced in windows of any size, the robots run bit
    for bit as in one :func:`simulate` call (which is one world advanced to its end).
    """

    def __init__(
        self,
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
        delta_s_table: np.ndarray | None = None,
    ) -> None:
        self._p = p = prepare(
            plan,
            path,
            seeds=seeds,
            k_r=k_r,
            weights=weights,
            faults=faults,
            config=config,
            profile=profile,
            start_pose=start_pose,
            calibration=calibration,
            delta_s_table=delta_s_table,
        )
        self._obstacles = obstacle_rows([obstacles_s] * p.n)
        self._st = at_rest(p.rp, p.streams, p.k_init, p.path[0], p.path[1])
        self._out = np.zeros(p.n, dtype=layout.RESULT)
        self._rec = np.zeros((p.n, p.n_records), dtype=layout.RECORD)
        self._hists = np.zeros((p.n, 2, int(p.sp["control_window_periods"][0]) + 1), dtype=np.int64)
        self._turns = np.full((p.n, p.n_rotations), np.nan)
        self._duration_s = max(plan.duration_s, p.dt_s)
        self._parts = variant(p.sp)  # what of the kernel the run compiles and uses
        self._step = 0
        self._wall_s = 0.0

    @property
    def n_robots(self) -> int:
        return self._p.n

    @property
    def t_s(self) -> float:
        """The simulated time [s] the world has been advanced to (robots that stopped stay where they stopped)."""
        return self._step * self._p.dt_s

    @property
    def end_s(self) -> float:
        """The time limit [s] (``SimConfig.max_time_s`` or the plan's duration and its margin)."""
        return self._p.n_steps * self._p.dt_s

    @property
    def done(self) -> bool:
        """Every robot has stopped (its goal reached, an alert, or out of time)."""
        return bool(self._st["ended"].all())

    def advance(self, t_s: float, progress: Callable[[float], None] | None = None) -> World:
        """Step every robot up to simulated time ``t_s`` [s] (whole steps: ⌊t_s / dt⌋; ``math.inf``:
        to the end) and stop. ``progress``: as in :func:`simulate`. Returns the world."""
        t = float(t_s)
        if math.isnan(t) or t < self.t_s - 0.5 * self._p.dt_s:
            raise SimulationError(
                f"advance(t_s): t_s must be a time [s] not before the world's {self.t_s!r} [got {t_s!r}]"
            )
        until = self._p.n_steps if t >= self.end_s else max(self._step, int(math.floor(t / self._p.dt_s + 1e-9)))
        p = self._p
        args = (
            p.sp,
            p.rp,
            p.path,
            p.plan,
            (self._obstacles, p.ds_table, p.cov_table, self._parts),
            self._st,
            (self._hists, self._out, self._rec, self._turns),
        )
        t0 = time.perf_counter()
        if progress is None:
            _run_parts(args, p.n, until)
        else:
            _run_watched(lambda: _run_parts(args, p.n, until), self._out, self._duration_s, progress)
        self._wall_s += time.perf_counter() - t0
        self._step = until
        return self

    def set_obstacles(self, obstacles_s: Sequence[float], robots: int | Sequence[int] | None = None) -> None:
        """From the next window on, the obstacles standing on the track for ``robots`` (an index, a list
        of indices; default all) are at arc lengths ``obstacles_s`` [m] along the path."""
        which = range(self.n_robots) if robots is None else [robots] if np.ndim(robots) == 0 else list(robots)
        rows = [list(r[np.isfinite(r)]) for r in self._obstacles]
        for i in which:
            if not (isinstance(i, (int, np.integer)) and 0 <= i < self.n_robots):
                raise SimulationError(f"set_obstacles: no robot {i!r} in a world of {self.n_robots}")
            rows[int(i)] = obstacles_s
        self._obstacles = obstacle_rows(rows)
        self._st["next_obstacle"][list(which)] = 0  # the kernel walks past those behind again

    def column(self, name: str) -> np.ndarray:
        """One field of :attr:`state` for every robot (a copy), without making the others: a caller
        polling the robots every window (a fleet's traffic control) reads only what it needs."""
        if name in ("state", "outcome"):
            return self.state[name]
        if name not in _STATE_COLUMNS:
            raise SimulationError(
                f"column(name): no state field {name!r} (fields: {', '.join(_STATE_COLUMNS)}, state, outcome)"
            )
        return self._st[name].copy()

    @property
    def state(self) -> dict[str, np.ndarray]:
        """Each robot's state now (copies): true pose ``x_m``, ``y_m``, ``theta_rad``; ``t_s``; the
        estimated pose ``x_est_m``, ``y_est_m``, ``theta_est_rad``; ``progress_m`` and
        ``lateral_error_m`` along the path; ``segment`` of the plan; ``distance_m`` driven; ``state``
        (free, obstructed, lost, stalled); ``outcome`` (``running`` until the robot stops)."""
        st = self._st
        out = {k: st[k].copy() for k in _STATE_COLUMNS}
        out["state"] = np.array(STATES)[st["state"]]
        out["outcome"] = np.where(st["ended"], np.array(layout.OUTCOMES)[st["outcome"]], "running")
        return out

    def result(self) -> SimResult:
        """The :class:`SimResult` of the run, once every robot has stopped (``advance(math.inf)``)."""
        if not self.done:
            running = np.flatnonzero(~self._st["ended"])
            raise SimulationError(
                f"the world's robots {running[:5].tolist()} are still running at t = {self.t_s} s: "
                f"advance it to its end (advance(math.inf)) before asking for the result"
            )
        p = self._p
        return result_of(
            self._out,
            self._rec,
            self._st["n_records"].copy(),
            self._turns,
            p.rp,
            p.seeds,
            p.krs,
            p.profile,
            self._wall_s,
        )


@functools.cache
def _pool(threads: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(threads, thread_name_prefix="topotrack-kernel")


def _run_parts(args: tuple, n: int, until: int) -> None:
    """``run_batch`` over the whole batch, on as many threads as numba is set to use
    (``NUMBA_NUM_THREADS``): the robots in parts of about a quarter of a thread's share each, taken
    in turn by the threads, so that a part whose robots stop early leaves its thread free."""
    threads = min(numba.get_num_threads(), n)
    if threads <= 1:
        run_batch(*args, (0, n, until))
        return
    edges = np.linspace(0, n, min(n, 4 * threads) + 1).astype(int).tolist()
    parts = [_pool(threads).submit(run_batch, *args, (lo, hi, until)) for lo, hi in zip(edges, edges[1:])]
    for part in parts:
        part.result()


def _run_watched(
    run: Callable[[], None], out: np.ndarray, duration_s: float, progress: Callable[[float], None]
) -> None:
    """Run the kernel (it releases the GIL) while a helper thread reports its progress."""
    stop = threading.Event()

    def watch() -> None:
        while not stop.wait(0.1):
            progress(float(np.mean(np.minimum(out["t_end_s"] / duration_s, 1.0))))

    watcher = threading.Thread(target=watch, name="topotrack-progress", daemon=True)
    watcher.start()
    try:
        run()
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
    delta_s_table: np.ndarray | None = None,
) -> SimResult:
    """Simulate a batch of robots driving ``plan`` on ``path``: one :class:`World` advanced to its end.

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
    world = World(
        plan,
        path,
        seeds=seeds,
        k_r=k_r,
        weights=weights,
        faults=faults,
        config=config,
        profile=profile,
        start_pose=start_pose,
        obstacles_s=obstacles_s,
        calibration=calibration,
        delta_s_table=delta_s_table,
    )
    return world.advance(math.inf, progress).result()


def result_of(
    out: np.ndarray,
    rec: np.ndarray,
    written: np.ndarray,
    turns: np.ndarray,
    rp: np.ndarray,
    seeds: list,
    krs: np.ndarray,
    profile: RobotProfile,
    wall_s: float,
) -> SimResult:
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
        params={
            "seed": np.array(seeds),
            "k_r": krs,
            "noise_amp_m_s": rp["noise_amp_m_s"].copy(),
            "bias_right_m_s": rp["bias_right_m_s"].copy(),
            "p_goal": rp["free_goal"].copy(),
            "p_line": rp["free_line"].copy(),
        },
        wall_s=wall_s,
    )


def compile_kernel() -> float:
    """Compile (or load from the on-disk cache) the kernel; returns the seconds it took."""
    t0 = time.perf_counter()

    m = build_map("warm-up", [("A", 0.0, 0.0), ("B", 0.2, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (0.2, 0)])])
    r = plan_route(m, "A", "B")
    simulate(plan_trajectory([(0.0, 0.0), (0.2, 0.0)]), TrackPath.from_route(m, r), config=SimConfig(max_time_s=0.01))
    return time.perf_counter() - t0
