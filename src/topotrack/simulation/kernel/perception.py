"""Perceptual schemas (thesis section 3.5): line, obstacle, state, and node marks.

- line: the lateral offset ΔS [m] from the two readings through the calibration ΔM → ΔS
  (Table 4.1, a polynomial of ΔM = left − right), or the thesis' CDRT (the true offset at the
  axle) or the true offset at the sensors;
- state: path free (0), path obstructed (1: a bump switch closed), robot lost (2: both sensors
  on bare floor for ``lost_steps``, except while the plan turns it in place), stalled (3:
  commanded to move, not moving);
- node marks (thesis 3.2, Fig. 3.6): a grey patch on the floor at every node, which the
  robot perceives when both readings fall in the mark's grey band, and uses to localise.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .layout import OFFSET_SOURCES, STATES
from .odometry import reanchor_odometry
from .state import Estimate

__all__ = [
    "MarkParams",
    "params",
    "delta_s_table",
    "polyval",
    "mark_under",
    "junction_at",
    "mark_seen",
    "line_offset",
    "robot_state",
    "turning_state",
    "localise",
    "localise_at_mark",
    "localise_at_line_end",
    "LINE_END_STEPS",
    "FREE",
    "OBSTRUCTED",
    "LOST",
    "STALLED",
    "SENSORS",
    "CDRT_AXLE",
    "CDRT_SENSOR",
    "MARK_WINDOW_M",
    "MARK_WINDOW_PER_M",
    "MARK_SEARCH_M",
]

#: robot states (``RECORD.state``; ``layout.STATES`` names them)
FREE, OBSTRUCTED, LOST, STALLED = (STATES.index(k) for k in ("free", "obstructed", "lost", "stalled"))
#: offset sources (``layout.OFFSET_SOURCES``)
SENSORS, CDRT_AXLE, CDRT_SENSOR = (OFFSET_SOURCES.index(k) for k in ("sensors", "cdrt-axle", "cdrt-sensor"))
#: a node mark is matched to one of the next nodes whose planned odometry is within this [m of wheel
#: travel] plus this share of the wheel travel since the last mark (the severe fault's unseen bias
#: makes the odometry count ~2 % short; slip faults more)
MARK_WINDOW_M = 0.1
MARK_WINDOW_PER_M = 0.1
#: ... or, for a node the plan does not pass over, within this distance [m] of the estimated sensors
MARK_SEARCH_M = 0.3
_MARK_CANDIDATES = 3
#: steps on bare floor [1 ms each] before the end of the line counts as seen (3 mm at 0.3 m/s)
LINE_END_STEPS = 10

MarkParams = namedtuple("MarkParams", ["half_length_m", "read_left", "read_right", "band_left", "band_right"])


@njit(cache=True)
def params(p):
    """The node marks' fields of the shared record ``p``: a mark's half length along the track and the
    readings it gives, with the band (a fifth of each sensor's contrast) in which a reading counts as grey."""
    return MarkParams(
        p["mark_half_length_m"],
        p["floor_left"] - p["mark_contrast_ratio"] * p["contrast_left"],
        p["floor_right"] - p["mark_contrast_ratio"] * p["contrast_right"],
        0.2 * p["contrast_left"],
        0.2 * p["contrast_right"],
    )


@njit(cache=True)
def polyval(poly, degree, x):
    """Horner's rule over ``poly[0 … degree]`` (highest power first)."""
    acc = 0.0
    for k in range(degree + 1):
        acc = acc * x + poly[k]
    return acc


@njit(cache=True)
def delta_s_table(poly, degree, dm_min, dm_max):
    """ΔS for every ΔM a pair of 8-bit readings can give (−255 … 255, index ΔM + 255): the
    calibration polynomial of ΔM clamped to its range, negated (robot left of the line > 0).
    Readings are whole numbers, so the table is exact, and one load replaces a degree-9 Horner
    evaluation each step."""
    out = np.empty(511)
    for k in range(511):
        out[k] = -polyval(poly, degree, min(max(float(k - 255), dm_min), dm_max))
    return out


@njit(cache=True, forceinline=True, _nrt=False)
def mark_under(node_s, jm, s_m, half_length_m):
    """Is the point at progress ``s_m`` [m] on a node mark? Returns (index of the next mark, on it),
    advancing ``jm`` past the marks behind."""
    n_marks = node_s.shape[0]
    while jm < n_marks - 1 and node_s[jm] < s_m - half_length_m:
        jm += 1
    return jm, n_marks > 0 and abs(node_s[jm] - s_m) <= half_length_m


@njit(cache=True, forceinline=True, _nrt=False)
def junction_at(windows, jw, s_m):
    """The junction under the sensors at progress ``s_m`` [m]: ``windows`` (K, 3) are the stretches
    (from, to [m], node) of the path near a node with other lines, in path order, and ``jw`` the one
    last looked at. Returns (window index, node index or -1)."""
    n = windows.shape[0]
    if n == 0:
        return jw, -1
    while jw < n - 1 and s_m > windows[jw, 1]:
        jw += 1
    while jw > 0 and s_m < windows[jw - 1, 1]:
        jw -= 1
    if windows[jw, 0] <= s_m <= windows[jw, 1]:
        return jw, int(windows[jw, 2])
    return jw, -1


@njit(cache=True, forceinline=True, _nrt=False)
def mark_seen(mk, read_l, read_r):
    """A node mark as the sensors perceive it: both readings in the mark's grey band."""
    return abs(read_l - mk.read_left) < mk.band_left and abs(read_r - mk.read_right) < mk.band_right


@njit(cache=True, forceinline=True, _nrt=False)
def line_offset(source, ds_table, read_l, read_r, floor, seen_mark, e_axle, e_sensor):
    """ΔS [m], the line's offset from the robot (left positive), that follow-line is fed."""
    if source == SENSORS:
        if floor or seen_mark:
            return 0.0  # no line in sight (or a mark under both sensors): the line schema has nothing to say
        return ds_table[int(read_l - read_r) + 255]  # Table 4.1's ΔS, negated
    if source == CDRT_AXLE:
        return -e_axle
    return -e_sensor


@njit(cache=True, forceinline=True, _nrt=False)
def robot_state(bump, n_lost, lost_steps):
    """Obstructed when a switch is closed, lost after ``lost_steps`` steps on bare floor, else free."""
    if bump:
        return OBSTRUCTED
    if lost_steps > 0 and n_lost >= lost_steps:
        return LOST
    return FREE


@njit(cache=True, forceinline=True, _nrt=False)
def turning_state(state, rotating):
    """The state while the plan turns the robot in place (``rotating``): free where the perception
    says lost. The sensors sweep bare floor by plan then — a half turn at a dead end keeps them off
    the line about 3 s at the ASURO's turning speed, longer than the 2 s that make a robot lost — and
    the rotation is bounded by its own rule (its planned time, or its angle window when closed on the
    line). The count of steps on bare floor goes on, so a robot that ends its turn off the line is
    lost at the first step after it."""
    if rotating and state == LOST:
        return FREE
    return state


@njit(cache=True, forceinline=True, _nrt=False)
def _mark_window(odo, odo_anchor):
    """How far [m of wheel travel] the odometry ``odo`` may be from a node's planned odometry for a mark
    seen now to be that node's: ``MARK_WINDOW_M`` and ``MARK_WINDOW_PER_M`` of the travel since the
    last mark (``odo_anchor``)."""
    return MARK_WINDOW_M + MARK_WINDOW_PER_M * max(odo - odo_anchor, 0.0)


@njit(cache=True, _nrt=False)
def localise_at_mark(mk, lead_m, est, seg, nodes, plan):
    """Localisation at a node mark (thesis 3.2): which of the next nodes is it? The one whose planned
    odometry is nearest to the robot's, within ``MARK_WINDOW_M`` plus ``MARK_WINDOW_PER_M`` of the
    wheel travel counted since the last mark (``est.anchor_m``): the odometry's error grows with
    the distance driven, and unlike the dead-reckoned position it does not depend on the heading,
    which follow-line's corrections of an unseen wheel bias turn by tens of degrees over a few
    metres. Nodes the plan does not pass over (no planned odometry) are matched by the estimated
    position, within ``MARK_SEARCH_M``. ``est`` is a ``state.Estimate``, ``nodes`` = (x, y, track
    heading, planned odometry) per node and ``plan`` the kernel's plan tuple.

    The estimated pose is set to the node less the sensors' lead plus half a mark (the sensors meet
    the mark's near edge) along the track's heading there, which is the robot's heading too (it is
    following the line), and the odometry to the planned wheel travel at that point
    (:func:`odometry.reanchor_odometry`). Returns the new ``Estimate`` (anchored at this mark)."""
    node_x, node_y, node_th, node_odo = nodes
    _, seg_travel_end, seg_vl, seg_vr, _ = plan
    odo, next_node = est.odometry_m, est.next_node
    n_marks = node_x.shape[0]
    lead = lead_m + mk.half_length_m
    window = _mark_window(odo, est.anchor_m)
    ex = est.x_m + lead_m * math.cos(est.theta_rad)
    ey = est.y_m + lead_m * math.sin(est.theta_rad)
    best_j = -1
    best_d = 1.0
    for j in range(next_node, min(next_node + _MARK_CANDIDATES, n_marks)):
        if node_odo[j] >= 0.0:
            d = abs(node_odo[j] - 2.0 * lead - odo) / window
        else:
            d = math.hypot(node_x[j] - ex, node_y[j] - ey) / MARK_SEARCH_M
        if d < best_d:
            best_d = d
            best_j = j
    if best_j < 0:
        return est
    th = node_th[best_j]
    xe = node_x[best_j] - lead * math.cos(th)
    ye = node_y[best_j] - lead * math.sin(th)
    if node_odo[best_j] >= 0.0:
        odo = reanchor_odometry(odo, node_odo[best_j] - 2.0 * lead, window, seg, seg_travel_end, seg_vl, seg_vr)
    return Estimate(xe, ye, th, odo, odo, best_j + 1)


@njit(cache=True, _nrt=False)
def localise_at_line_end(mk, lead_m, est, goal_odo, seg, plan):
    """Localisation at the end of the line (thesis 3.2's marks, at a goal where the line ends): the
    sensors have just lost the line with the goal, by the odometry ``est.odometry_m``, within the
    marks' window (:func:`localise_at_mark`) ahead. They read the floor half a mark past the node,
    so the axle is the sensors' lead less that before it: the odometry [m] is set there, forward
    only (it is called once the line is out of sight, and a robot short of the end does not see it
    end). ``goal_odo`` [m] is the goal's planned odometry (< 0: none). Returns the odometry."""
    _, seg_travel_end, seg_vl, seg_vr, _ = plan
    odo = est.odometry_m
    window = _mark_window(odo, est.anchor_m)
    target = goal_odo - 2.0 * (lead_m - mk.half_length_m)
    if goal_odo < 0.0 or target <= odo or target - odo > window:
        return odo
    return reanchor_odometry(odo, target, window, seg, seg_travel_end, seg_vl, seg_vr)


@njit(cache=True, forceinline=True, _nrt=False)
def localise(mk, lead_m, new_mark, line_end, est, seg, nodes, plan):
    """Localisation (thesis 3.2) when the sensors have just met a mark (``new_mark``,
    :func:`localise_at_mark`) or seen the line end at the goal (``line_end``,
    :func:`localise_at_line_end`); ``nodes`` = (x, y, track heading, planned odometry) per node,
    ``plan`` the kernel's plan tuple. Returns the ``state.Estimate``."""
    node_odo = nodes[3]
    if new_mark and est.next_node < node_odo.shape[0]:
        return localise_at_mark(mk, lead_m, est, seg, nodes, plan)
    if line_end:
        odo = localise_at_line_end(mk, lead_m, est, node_odo[node_odo.shape[0] - 1], seg, plan)
        return Estimate(est.x_m, est.y_m, est.theta_rad, odo, est.anchor_m, est.next_node)
    return est
