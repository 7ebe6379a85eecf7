"""Motor schemas and the schema controller (thesis section 3.5, 4.6; Table 4.6).

Behaviours, each a pair of wheel speeds (V_L, V_R) [m/s]:

- follow-goal: the planned speeds of the current segment (deliberative); the segment is the
  one the elapsed time or the odometry says the robot is in;
- follow-line (eq. 3.15–3.16): V_R = V_M + K_R·ΔS·V_M·2/w, V_L = V_M − K_R·ΔS·V_M·2/w, with V_M
  each wheel's planned speed, ΔS the line's offset [m] (left positive) and w the width in the
  law [m], clamped to ± the maximum speed (reactive);
- rotations closed on the line (missions; the thesis' rotations are open loop on the encoders):
  a rotation in place ends when the line sensors find the line centred inside a window around
  the planned angle, measured by the encoders from the rotation's start — so that at a junction
  a line of another branch, outside the window, is never taken;
- avoid-obstacle and alert: stop (their weights scale nothing: they are the absence of motion,
  and the alert is the state the run reports).

The controller's output is the weighted sum (eq. 3.17–3.19) V = P_goal·V_goal + P_line·V_line
with the weights of the current state (Table 4.6 by default: free 0.8 / 0.2, obstructed and lost 0 / 0).
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from .odometry import is_rotation
from .perception import FREE, OBSTRUCTED
from .state import Control, Estimate

__all__ = [
    "WeightTable",
    "weights",
    "state_weights",
    "current_segment",
    "close_rotation",
    "next_segment",
    "follow_line",
    "keep_turning",
    "command",
    "approach",
]

#: |ΔS| [m] on the side a rotation turns to that arms its closing on the line (:func:`close_rotation`)
ROTATION_ARM_M = 0.001

#: the robot's weights (``layout.ROBOT``): (P_goal, P_line) per state
WeightTable = namedtuple(
    "WeightTable", ["free_goal", "free_line", "obstructed_goal", "obstructed_line", "lost_goal", "lost_line"]
)


@njit(cache=True)
def weights(r):
    """The weight table of robot record ``r``."""
    return WeightTable(
        r["free_goal"], r["free_line"], r["obstructed_goal"], r["obstructed_line"], r["lost_goal"], r["lost_line"]
    )


@njit(cache=True, forceinline=True, _nrt=False)
def state_weights(wt, state):
    """(P_goal, P_line) in ``state``; lost and stalled share the lost pair."""
    if state == FREE:
        return wt.free_goal, wt.free_line
    if state == OBSTRUCTED:
        return wt.obstructed_goal, wt.obstructed_line
    return wt.lost_goal, wt.lost_line


@njit(cache=True, forceinline=True, _nrt=False)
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


@njit(cache=True, forceinline=True, _nrt=False)
def close_rotation(rn, plan, seg_new, held, wheels, line_seen, ds, odo):
    """A rotation in place closed on the line. ``seg_new`` is the segment the odometry ``odo`` [m]
    says; ``held`` = (rotation k, its state, its start ticks left and right). While rotation k is
    open (state > 0) it is held until the sensors cross the centre of a line in the direction of
    the turn — ΔS ``ds`` [m] first beyond ``ROTATION_ARM_M`` on the side the robot turns to (state
    2, armed), then at or past zero, with the line seen (``line_seen``) — with the rotated angle φ
    (``wheels``' encoder ticks since the start, ``rn.tick_m`` [m] each, wheel base ``rn.l`` [m])
    within ``rn.rotation_window`` [rad] of the planned γ. Only a centre crossing counts: between two
    lines of a junction, seen 3 cm from the axle, both sensors are dark and ΔS is near zero too; and
    the line the robot stands on, centred, never arms it. Past the window the rotation gives up
    (the lost alert or the recovery act). On closing, the odometry jumps to the rotation's planned
    end. A rotation not ``closable`` (``simulation.turns``: its line is not told apart from the
    others there) is left to the odometry.
    Returns (segment, odometry [m], held) with the state 0 closed, 1 open, 2 armed."""
    _, seg_travel_end, seg_vl, seg_vr, closable = plan
    rot_k, rot_state, tl0, tr0 = held
    tick_l, tick_r = wheels.tick_left, wheels.tick_right
    n_seg = seg_travel_end.shape[0]
    if seg_new < n_seg and seg_new != rot_k and is_rotation(seg_new, seg_vl, seg_vr):
        return seg_new, odo, (seg_new, 1 if closable[seg_new] else 0, tick_l, tick_r)  # a new rotation starts
    if rot_state == 0 or seg_new < rot_k:
        return seg_new, odo, held
    l, window_rad = rn.l, rn.rotation_window
    start = seg_travel_end[rot_k - 1] if rot_k > 0 else 0.0
    gamma = math.copysign((seg_travel_end[rot_k] - start) / l, seg_vr[rot_k])
    phi = ((tick_r - tr0) - (tick_l - tl0)) * rn.tick_m / l
    turn_side = ds if gamma > 0.0 else -ds  # > 0: the line is on the side the robot turns to
    if turn_side > ROTATION_ARM_M and line_seen:
        rot_state = 2
    elif rot_state == 2 and turn_side <= 0.0 and line_seen:
        if abs(phi - gamma) <= window_rad:
            return max(seg_new, rot_k + 1), seg_travel_end[rot_k], (rot_k, 0, tl0, tr0)
        rot_state = 1  # a line's centre outside the window: another branch
    if (phi - gamma if gamma > 0.0 else gamma - phi) > window_rad:
        return max(seg_new, rot_k + 1), seg_travel_end[rot_k], (rot_k, 0, tl0, tr0)
    return rot_k, odo, (rot_k, rot_state, tl0, tr0)


@njit(cache=True, forceinline=True, _nrt=False)
def next_segment(rn, plan, ctl, wheels, est, t, line_seen, turn):
    """The planned segment follow-goal runs at time ``t`` [s] (:func:`current_segment`; with rotations
    closed on the line, :func:`close_rotation`), and each rotation's end-heading error: the true
    heading θ [rad] less the track's (unit tangent (ux, uy) where the sensors are) when it ends,
    into ``turns_i``, with ``turn`` = (turns_i, θ, ux, uy). ``ctl.rotation`` = (rotation held, its
    state (0 closed, 1 open, 2 armed), its start ticks left and right, rotation being driven,
    rotations ended, segment at the last call). Only a change of segment (or an open rotation)
    costs more than a comparison. Returns (``state.Control``, ``state.Estimate``: the odometry)."""
    seg_t_end, seg_travel_end, seg_vl, seg_vr, _ = plan
    rot_k, rot_state, tl0, tr0, in_rot, n_turn, last = ctl.rotation
    odo = est.odometry_m
    seg = current_segment(ctl.segment, rn.by_odometry, t, odo, seg_t_end, seg_travel_end)
    if rn.close_rotations and rn.by_odometry and (rot_state > 0 or seg != last):
        seg, odo, (rot_k, rot_state, tl0, tr0) = close_rotation(
            rn, plan, seg, (rot_k, rot_state, tl0, tr0), wheels, line_seen, ctl.delta_s_m, odo
        )
    if seg != last:
        turns_i, th, ux, uy = turn
        if in_rot >= 0:
            if n_turn < turns_i.shape[0]:
                turns_i[n_turn] = (th - math.atan2(uy, ux) + math.pi) % (2.0 * math.pi) - math.pi
            n_turn += 1
            in_rot = -1
        if seg < seg_vl.shape[0] and is_rotation(seg, seg_vl, seg_vr):
            in_rot = seg
        last = seg
    ctl = Control(seg, ctl.delta_s_m, (rot_k, rot_state, tl0, tr0, in_rot, n_turn, last), ctl.search, ctl.law)
    return ctl, Estimate(est.x_m, est.y_m, est.theta_rad, odo, est.anchor_m, est.next_node)


@njit(cache=True, forceinline=True, _nrt=False)
def follow_line(g, ds, kr, gain, vmax, sign):
    """Eq. 3.15 (``sign`` +1, right wheel) and 3.16 (``sign`` −1, left wheel): the planned speed ``g``
    [m/s] corrected by K_R·ΔS·g·2/w (``gain`` = 2/w [1/m]), clamped to ± ``vmax``."""
    return min(max(g + sign * kr * ds * g * gain, -vmax), vmax)


@njit(cache=True, forceinline=True, _nrt=False)
def keep_turning(v, planned, dead_band):
    """A wheel the plan drives (|planned| ≥ dead band) is not commanded into the dead band."""
    if abs(planned) >= dead_band and abs(v) < dead_band:
        return math.copysign(dead_band, planned)
    return v


@njit(cache=True, forceinline=True, _nrt=False)
def approach(v, cap, at_goal_mark):
    """The wheel speeds ``v`` = (V_L, V_R) [m/s], once the goal's mark is matched (``at_goal_mark``),
    slowed, both in proportion, so that neither exceeds ``cap`` [m/s] (0: unchanged): the last few
    centimetres to the goal, so that a robot whose motors take ~7 mm to run down from 0.3 m/s stops
    on the mark, not past it."""
    v_l, v_r = v
    top = max(abs(v_l), abs(v_r))
    if not at_goal_mark or cap <= 0.0 or top <= cap:
        return v_l, v_r
    return v_l * cap / top, v_r * cap / top


@njit(cache=True, forceinline=True, _nrt=False)
def command(rn, seg_vl, seg_vr, seg, ds, weights):
    """The controller's wheel speeds (V_L, V_R) [m/s]: eq. 3.17–3.19, the weighted sum of follow-goal
    (segment ``seg``'s planned speeds) and follow-line for line offset ``ds`` [m], with ``weights`` =
    (P_goal, P_line) and the gain, clamp and dead band of ``rn``; (0, 0) when the plan is done."""
    if seg >= seg_vl.shape[0]:
        return 0.0, 0.0
    pg, pl = weights
    g_l = seg_vl[seg]
    g_r = seg_vr[seg]
    if g_l * g_r < 0.0:
        # a rotation in place: eq. 3.15-3.16 assume driving along the line; follow the plan
        return (pg + pl) * g_l, (pg + pl) * g_r
    line_l = follow_line(g_l, ds, rn.kr, rn.gain, rn.vmax, -1.0)
    line_r = follow_line(g_r, ds, rn.kr, rn.gain, rn.vmax, 1.0)
    v_l = pg * g_l + pl * line_l
    v_r = pg * g_r + pl * line_r
    if pg + pl > 0.0:
        v_l = keep_turning(v_l, g_l, rn.dead_band)
        v_r = keep_turning(v_r, g_r, rn.dead_band)
    return v_l, v_r
