"""Perceptual schemas (thesis section 3.5): line, obstacle, state, and node marks.

- line: the lateral offset ΔS [m] from the two readings through the calibration ΔM → ΔS
  (Table 4.1, a polynomial of ΔM = left − right), or the thesis' CDRT (the true offset at the
  axle) or the true offset at the sensors;
- state: path free (0), path obstructed (1: a bump switch closed), robot lost (2: both sensors
  on bare floor for ``lost_steps``), stalled (3: commanded to move, not moving);
- node marks (thesis 3.2, Fig. 3.6): a grey patch on the floor at every node, which the
  robot perceives when both readings fall in the mark's grey band, and uses to localise.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .layout import OFFSET_SOURCES
from .odometry import reanchor_odometry

__all__ = ["MarkParams", "params", "delta_s_table", "polyval", "mark_under", "mark_seen", "line_offset",
           "robot_state", "localise_at_mark", "FREE", "OBSTRUCTED", "LOST", "STALLED",
           "SENSORS", "CDRT_AXLE", "CDRT_SENSOR"]

#: robot states (``RECORD.state``)
FREE, OBSTRUCTED, LOST, STALLED = 0, 1, 2, 3
#: offset sources (``layout.OFFSET_SOURCES``)
SENSORS, CDRT_AXLE, CDRT_SENSOR = (OFFSET_SOURCES.index(k) for k in ("sensors", "cdrt-axle", "cdrt-sensor"))
#: localisation looks this far [m] from the believed sensor position for the mark of one of the next nodes
_MARK_SEARCH_M = 0.3
_MARK_CANDIDATES = 3

MarkParams = namedtuple("MarkParams", ["half_length_m", "read_left", "read_right", "band_left", "band_right"])


@njit(cache=True)
def params(p):
    """The node marks' fields of the shared record ``p``: a mark's half length along the track and the
    readings it gives, with the band (a fifth of each sensor's contrast) in which a reading counts as grey."""
    return MarkParams(p["mark_half_length_m"], p["floor_left"] - p["mark_contrast_ratio"] * p["contrast_left"],
                      p["floor_right"] - p["mark_contrast_ratio"] * p["contrast_right"], 0.2 * p["contrast_left"],
                      0.2 * p["contrast_right"])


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


@njit(cache=True, inline="always")
def mark_under(node_s, jm, s_m, half_length_m):
    """Is the point at progress ``s_m`` [m] on a node mark? Returns (index of the next mark, on it),
    advancing ``jm`` past the marks behind."""
    n_marks = node_s.shape[0]
    while jm < n_marks - 1 and node_s[jm] < s_m - half_length_m:
        jm += 1
    return jm, n_marks > 0 and abs(node_s[jm] - s_m) <= half_length_m


@njit(cache=True, inline="always")
def mark_seen(mk, read_l, read_r):
    """A node mark as the sensors perceive it: both readings in the mark's grey band."""
    return abs(read_l - mk.read_left) < mk.band_left and abs(read_r - mk.read_right) < mk.band_right


@njit(cache=True, inline="always")
def line_offset(source, ds_table, read_l, read_r, floor, seen_mark, e_axle, e_sensor):
    """ΔS [m], the line's offset from the robot (left positive), that follow-line is fed."""
    if source == SENSORS:
        if floor or seen_mark:
            return 0.0  # no line in sight (or a mark under both sensors): the line schema has nothing to say
        return ds_table[int(read_l - read_r) + 255]  # Table 4.1's ΔS, negated
    if source == CDRT_AXLE:
        return -e_axle
    return -e_sensor


@njit(cache=True, inline="always")
def robot_state(bump, n_lost, lost_steps):
    """Obstructed when a switch is closed, lost after ``lost_steps`` steps on bare floor, else free."""
    if bump:
        return OBSTRUCTED
    if lost_steps > 0 and n_lost >= lost_steps:
        return LOST
    return FREE


@njit(cache=True, _nrt=False)
def localise_at_mark(mk, lead_m, xe, ye, the, odo, next_node, seg, node_x, node_y, node_odo, seg_travel_end,
                     seg_vl, seg_vr):
    """Localisation at a node mark (thesis 3.2): which of the next nodes is it? The one nearest to where
    the robot believes its sensors are. The estimated pose (xe, ye [m], θe [rad]) is moved to that
    node less the sensors' lead plus half a mark (the sensors meet the mark's near edge), and the
    odometry to the planned wheel travel there (:func:`odometry.reanchor_odometry`).
    Returns (xe, ye, odo, next node)."""
    n_marks = node_x.shape[0]
    ex = xe + lead_m * math.cos(the)
    ey = ye + lead_m * math.sin(the)
    best_j = -1
    best_d = _MARK_SEARCH_M
    for j in range(next_node, min(next_node + _MARK_CANDIDATES, n_marks)):
        d = math.hypot(node_x[j] - ex, node_y[j] - ey)
        if d < best_d:
            best_d = d
            best_j = j
    if best_j < 0:
        return xe, ye, odo, next_node
    lead = lead_m + mk.half_length_m
    xe = node_x[best_j] - lead * math.cos(the)
    ye = node_y[best_j] - lead * math.sin(the)
    if node_odo[best_j] >= 0.0:
        odo = reanchor_odometry(odo, node_odo[best_j] - 2.0 * lead, seg, seg_travel_end, seg_vl, seg_vr)
    return xe, ye, odo, best_j + 1
