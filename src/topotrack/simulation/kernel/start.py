"""What a robot's run starts from: the parameters it reads, by name; the scene it drives in; its state at rest.

:func:`params` reads the shared record (``layout.SHARED``) and a robot's record (``layout.ROBOT``)
into named tuples once per call of the time loop (``step``), leaving out the parts a run does not
use (:func:`variant`); :func:`scene` names the path, plan, obstacle and table arrays; :func:`at_rest`
makes the ``state.STATE`` records of robots set down at their start poses. Times [s], lengths [m],
speeds [m/s], angles [rad].
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from . import bumpers, faults, line_laws, line_sensors, motor, perception, recovery, schemas, speed_control, state
from .geometry import LOCATE_WINDOW, locate
from .layout import MODES, OUTCOMES, SCHEDULES

__all__ = ["variant", "params", "scene", "at_rest", "RunParams", "Params", "Scene", "Logs"]

_KINEMATIC = MODES.index("kinematic")
_BY_ODOMETRY = SCHEDULES.index("odometry")
_TIMEOUT = OUTCOMES.index("timeout")

RunParams = namedtuple(
    "RunParams",
    [
        "dt",
        "l",
        "vmax",
        "dead_band",
        "mode",
        "by_odometry",
        "source",
        "n_steps",
        "rec_every",
        "line_half_width",
        "tick_m",
        "stall_steps",
        "reanchor",
        "gain",
        "kr",
        "lost_steps",
        "stop_on_alert",
        "close_rotations",
        "rotation_window",
        "approach",
    ],
)
#: every parameter a robot's run reads, read once per call into named tuples (the loop's stores to
#: the state and the records could alias the parameter records; tuples they cannot)
Params = namedtuple(
    "Params", ["run", "sensors", "marks", "bumpers", "motor", "speed", "faults", "weights", "search", "law", "timed"]
)
#: the world a robot drives in: the path (``geo`` rows, segment flags, node marks' arc lengths,
#: ``nodes`` = (x, y, track heading, planned odometry), ``junctions`` = (chord rows, each node's first
#: chord, the stretches near the nodes)), the plan's columns, the obstacles' sorted arc lengths, the
#: ΔM → ΔS table, the coverage tables, and whether the line ends at the goal
Scene = namedtuple(
    "Scene",
    ["geo", "seg_flags", "node_s", "nodes", "junctions", "plan", "obstacles", "ds_table", "cov_table", "line_ends"],
)
#: what a robot's run writes besides its state: its ``layout.RESULT`` record, its recorded rows, its
#: rotations' end errors, its speed loops' encoder counts
Logs = namedtuple("Logs", ["out", "rec", "turns", "hist"])


@njit(cache=True)
def _run_params(p, r):
    """The run's own fields of the shared record ``p`` and robot record ``r``; ``gain`` is 2/w of eq. 3.15."""
    return RunParams(
        dt=p["dt_s"],
        l=p["wheel_base_m"],
        vmax=p["max_speed_m_s"],
        dead_band=p["dead_band_m_s"],
        mode=p["mode"],
        by_odometry=p["schedule"] == _BY_ODOMETRY,
        source=p["offset_source"],
        n_steps=p["n_steps"],
        rec_every=p["record_every_steps"],
        line_half_width=p["line_half_width_m"],
        tick_m=p["tick_length_m"],
        stall_steps=p["stall_steps"],
        reanchor=p["reanchor_at_marks"],
        gain=2.0 / p["gain_width_m"],
        kr=r["k_r"],
        lost_steps=r["lost_steps"],
        stop_on_alert=r["stop_on_alert"],
        close_rotations=p["close_rotations"],
        rotation_window=p["rotation_window_rad"],
        approach=p["approach_speed_m_s"],
    )


def variant(sp: np.ndarray) -> tuple:
    """What a run of shared record ``sp`` uses of the kernel: (the motors and speed loops, the kinematic
    step timed to the plan, a follow-line law with a state of its own, the lost-line search), each True
    or None. :func:`params` leaves out what is None, and the compiler the code that would use it: a
    run compiles only its own parts (each variant is compiled, and cached, the first time it runs)."""
    p = sp[0]
    dynamic = p["mode"] != _KINEMATIC
    return (
        True if dynamic else None,
        True if not dynamic and p["schedule"] != _BY_ODOMETRY else None,
        True if p["line_law"] != line_laws.LAW_P else None,
        True if p["recovery"] else None,
    )


@njit(cache=True)
def params(p, r, parts):
    """The :class:`Params` of shared record ``p`` (``layout.SHARED``) and robot record ``r`` (``ROBOT``),
    with None for the parts (:func:`variant`) the run does not use."""
    dynamic, timed, law, search = parts
    return Params(
        _run_params(p, r),
        line_sensors.params(p),
        perception.params(p),
        bumpers.params(p),
        _motor(dynamic, p),
        _speed(dynamic, p),
        faults.params(r),
        schemas.weights(r),
        _search(search, p),
        _law(law, p),
        timed,
    )


@njit(cache=True, forceinline=True)
def _motor(dynamic, p):
    return None if dynamic is None else motor.params(p)


@njit(cache=True, forceinline=True)
def _speed(dynamic, p):
    return None if dynamic is None else speed_control.params(p)


@njit(cache=True, forceinline=True)
def _search(search, p):
    return None if search is None else recovery.params(p)


@njit(cache=True, forceinline=True)
def _law(law, p):
    return None if law is None else line_laws.params(p)


@njit(cache=True)
def scene(path, plan, obstacles, ds_table, cov_table):
    """The :class:`Scene` of the kernel's path and plan tuples (``run_batch``) and a robot's obstacles."""
    geo, seg_flags, node_s, node_x, node_y, node_th, node_odo, chords, first, windows = path
    line_ends = first[first.shape[0] - 1] == first[first.shape[0] - 2]  # no other line at the goal
    return Scene(
        geo,
        seg_flags,
        node_s,
        (node_x, node_y, node_th, node_odo),
        (chords, first, windows),
        plan,
        obstacles,
        ds_table,
        cov_table,
        line_ends,
    )


def at_rest(
    rp: np.ndarray, streams: np.ndarray, k_init: np.ndarray, geo: np.ndarray, seg_flags: np.ndarray
) -> np.ndarray:
    """The ``state.STATE`` records of robots at rest at their start poses (``layout.ROBOT`` records
    ``rp``), with random stream states ``streams`` and ``k_init`` (N, 2) the path segments nearest
    their axle and their sensors: nothing counted, driven or recorded yet, the first node passed, no
    rotation held, no search, the line law's initial state."""
    starts = np.column_stack([rp["x0_m"], rp["y0_m"], rp["theta0_rad"], k_init])
    if (starts == starts[0]).all():  # the usual case: the whole batch set down alike
        distinct, which = starts[:1], np.zeros(len(starts), dtype=np.int64)
    else:
        distinct, which = np.unique(starts, axis=0, return_inverse=True)
    one = np.zeros(len(distinct), dtype=state.STATE)  # one record per distinct start, then copied
    for i, (x, y, th, ka, ks) in enumerate(distinct.tolist()):
        # math's cos and sin: the libm calls the kernel makes
        ka, s_a, e_a = locate(geo, seg_flags, int(ka), x, y, LOCATE_WINDOW, math.cos(th), math.sin(th))
        one[i] = _at_rest_record(x, y, th, (ka, s_a, e_a, int(ks)))
    rows = one.view(np.uint8).reshape(len(one), state.STATE.itemsize)  # copied as rows of bytes, not field by field
    st = rows[which.ravel()].view(state.STATE).ravel()
    st["stream"] = streams
    return st


def _at_rest_record(x: float, y: float, th: float, place: tuple) -> tuple:
    """One ``state.STATE`` record (as a tuple) of a robot at rest at (x, y, θ); ``place`` = (axle's path
    segment, its progress [m], its lateral error [m], the sensors' path segment)."""
    st = np.zeros(1, dtype=state.STATE)
    for name, v in (
        ("x_m", x),
        ("y_m", y),
        ("theta_rad", th),
        ("x_est_m", x),
        ("y_est_m", y),
        ("theta_est_rad", th),
        ("cos_theta", math.cos(th)),
        ("sin_theta", math.sin(th)),
        ("k_axle", place[0]),
        ("progress_m", place[1]),
        ("lateral_error_m", place[2]),
        ("k_sensors", place[3]),
        ("next_node", 1),
        ("rot_segment", -1),
        ("rot_driven", -1),
        ("rot_last_segment", -1),
        ("search_phase", recovery.IDLE),
        ("left_progress_m", -1.0),
        ("left_time_s", -1.0),
        ("stop_progress_m", -1.0),
        ("outcome", _TIMEOUT),
    ):
        st[name] = v
    for name, v in zip(
        ("law_ds_m", "law_deriv_m_s", "law_integral_m_s", "law_e_m", "law_v_m_s", "law_p00", "law_p01", "law_p11"),
        line_laws.INITIAL,
    ):
        st[name] = v
    return st[0].item()
