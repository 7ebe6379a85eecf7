"""Motor schemas and the schema controller (thesis section 3.5, 4.6; Table 4.6).

Behaviours, each a pair of wheel speeds (V_L, V_R) [m/s]:

- follow-goal: the planned speeds of the current segment (deliberative); the segment is the
  one the elapsed time or the odometry says the robot is in;
- follow-line (eq. 3.15–3.16): V_R = V_M + K_R·ΔS·V_M·2/w, V_L = V_M − K_R·ΔS·V_M·2/w, with V_M
  each wheel's planned speed, ΔS the line's offset [m] (left positive) and w the width in the
  law [m], clamped to ± the maximum speed (reactive);
- avoid-obstacle and alert: stop (their weights scale nothing: they are the absence of motion,
  and the alert is the state the run reports).

The controller's output is the weighted sum (eq. 3.17–3.19) V = P_goal·V_goal + P_line·V_line
with the weights of the current state (Table 4.6 by default: free 0.8 / 0.2, obstructed and lost 0 / 0).
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from .perception import FREE, OBSTRUCTED

__all__ = ["WeightTable", "weights", "state_weights", "current_segment", "follow_line", "keep_turning", "command"]

#: the robot's weights (``layout.ROBOT``): (P_goal, P_line) per state
WeightTable = namedtuple("WeightTable", ["free_goal", "free_line", "obstructed_goal", "obstructed_line",
                                         "lost_goal", "lost_line"])


@njit(cache=True)
def weights(r):
    """The weight table of robot record ``r``."""
    return WeightTable(r["free_goal"], r["free_line"], r["obstructed_goal"], r["obstructed_line"], r["lost_goal"],
                       r["lost_line"])


@njit(cache=True, inline="always")
def state_weights(wt, state):
    """(P_goal, P_line) in ``state``; lost and stalled share the lost pair."""
    if state == FREE:
        return wt.free_goal, wt.free_line
    if state == OBSTRUCTED:
        return wt.obstructed_goal, wt.obstructed_line
    return wt.lost_goal, wt.lost_line


@njit(cache=True, inline="always")
def current_segment(seg, by_odometry, t_s, odo_m, seg_t_end, seg_travel_end):
    """The planned segment follow-goal runs: the first not yet ended by time ``t_s`` [s] or by wheel
    travel ``odo_m`` [m]; ``len(seg_t_end)`` when the plan is done."""
    n_seg = seg_t_end.shape[0]
    if not by_odometry:
        while seg < n_seg and t_s >= seg_t_end[seg]:
            seg += 1
    else:
        while seg < n_seg and odo_m >= seg_travel_end[seg]:
            seg += 1
    return seg


@njit(cache=True, inline="always")
def follow_line(g, ds, kr, gain, vmax, sign):
    """Eq. 3.15 (``sign`` +1, right wheel) and 3.16 (``sign`` −1, left wheel): the planned speed ``g``
    [m/s] corrected by K_R·ΔS·g·2/w (``gain`` = 2/w [1/m]), clamped to ± ``vmax``."""
    return min(max(g + sign * kr * ds * g * gain, -vmax), vmax)


@njit(cache=True, inline="always")
def keep_turning(v, planned, dead_band):
    """A wheel the plan drives (|planned| ≥ dead band) is not commanded into the dead band."""
    if abs(planned) >= dead_band and abs(v) < dead_band:
        return math.copysign(dead_band, planned)
    return v


@njit(cache=True, inline="always")
def command(seg, seg_vl, seg_vr, ds, kr, gain, vmax, pg, pl, dead_band):
    """The controller's wheel speeds (V_L, V_R) [m/s]: eq. 3.17–3.19, the weighted sum of follow-goal
    (segment ``seg``'s planned speeds) and follow-line; (0, 0) when the plan is done."""
    if seg >= seg_vl.shape[0]:
        return 0.0, 0.0
    g_l = seg_vl[seg]
    g_r = seg_vr[seg]
    if g_l * g_r < 0.0:
        # a rotation in place: eq. 3.15-3.16 assume driving along the line; follow the plan
        return (pg + pl) * g_l, (pg + pl) * g_r
    line_l = follow_line(g_l, ds, kr, gain, vmax, -1.0)
    line_r = follow_line(g_r, ds, kr, gain, vmax, 1.0)
    v_l = pg * g_l + pl * line_l
    v_r = pg * g_r + pl * line_r
    if pg + pl > 0.0:
        v_l = keep_turning(v_l, g_l, dead_band)
        v_r = keep_turning(v_r, g_r, dead_band)
    return v_l, v_r
