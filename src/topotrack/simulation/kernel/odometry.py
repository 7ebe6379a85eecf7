"""Odometry: encoder ticks, the travelled distance (eq. 3.14) and dead reckoning.

Each wheel's encoder counts whole ticks of ``tick_length_m`` of wheel travel (the encoder sees
the wheel's own rotation: a bias or slip of the wheel on the floor is not seen). The
perceptual schema "odometry" of the thesis measures the travelled distance
DesR = (ODOM_R + ODOM_L)/2 (eq. 3.14); the follow-goal schedule here counts the wheel travel
|ΔODOM_L| + |ΔODOM_R| (twice DesR on a straight, and not zero during a rotation in place, so
that rotations advance the plan too). The estimated pose is the exact arc (eq. 2.6–2.13) of
each tick's wheel travel.
"""

from __future__ import annotations

import math

from numba import njit

from .motion import arc
from .state import Estimate

__all__ = ["count_ticks", "wheels_still", "reanchor_odometry", "is_rotation"]


@njit(cache=True, forceinline=True, _nrt=False)
def count_ticks(wheels, est, tick_m, l):
    """Whole ticks of the wheel travels ``wheels.enc_*_m`` [m] (a ``state.Wheels``); on a new tick the
    odometry grows by the travel of the new ticks and the estimated pose ``est`` (a ``state.Estimate``)
    moves along their arc (``tick_m`` [m] a tick, wheel base ``l`` [m]). Returns (tick_l, tick_r, est)."""
    new_l = int(math.floor(wheels.enc_left_m / tick_m))
    new_r = int(math.floor(wheels.enc_right_m / tick_m))
    if new_l != wheels.tick_left or new_r != wheels.tick_right:
        dl = (new_l - wheels.tick_left) * tick_m
        dr = (new_r - wheels.tick_right) * tick_m
        xe, ye, the = arc(est.x_m, est.y_m, est.theta_rad, dl, dr, 1.0, l)
        return new_l, new_r, Estimate(xe, ye, the, est.odometry_m + (abs(dl) + abs(dr)), est.anchor_m, est.next_node)
    return new_l, new_r, est


@njit(cache=True, forceinline=True, _nrt=False)
def wheels_still(still, vc_l, vc_r, same_l, same_r):
    """Steps each wheel has been commanded (``vc_*`` ≠ 0 [m/s]) without a new encoder tick
    (``same_*``: no tick this step): ``still`` (left, right) one step on. A stuck wheel, or one in
    the motor's dead band, stops ticking; the encoders are all the robot has to tell (the bias and
    slip of a wheel on the floor they do not see)."""
    return still[0] + 1 if vc_l != 0.0 and same_l else 0, still[1] + 1 if vc_r != 0.0 and same_r else 0


@njit(cache=True, _nrt=False)
def is_rotation(k, seg_vl, seg_vr):
    """Is planned segment ``k`` a rotation in place (wheels opposite and equal)?"""
    return seg_vl[k] * seg_vr[k] < 0.0 and abs(seg_vl[k] + seg_vr[k]) < 1e-12


@njit(cache=True, _nrt=False)
def reanchor_odometry(odo, target, max_move, seg, seg_travel_end, seg_vl, seg_vr):
    """The odometry [m] re-anchored at a node mark: ``target``, unless that moves it across or into a
    rotation in place (which would skip part of it or run it twice) or by more than ``max_move``
    [m] of wheel travel (more: the mark is another node's). ``seg`` is the current planned segment
    and ``seg_travel_end`` the planned wheel travel at each segment's end [m]."""
    n_seg = seg_travel_end.shape[0]
    if abs(target - odo) > max_move or n_seg == 0:
        return odo
    lo = min(odo, target)
    hi = max(odo, target)
    k = min(seg, n_seg - 1)
    while k >= 0:  # the current segment and those before it that reach into (lo, hi)
        start = seg_travel_end[k - 1] if k > 0 else 0.0
        if seg_travel_end[k] <= lo:
            break
        if start < hi and is_rotation(k, seg_vl, seg_vr):
            return odo
        k -= 1
    k = min(seg, n_seg - 1) + 1
    while k < n_seg and seg_travel_end[k - 1] < hi:  # the segments after it that begin before hi
        if is_rotation(k, seg_vl, seg_vr):
            return odo
        k += 1
    return target
