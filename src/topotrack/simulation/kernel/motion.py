"""Motion: the exact arc a differential-drive robot drives in one step at constant wheel speeds.

Eq. 2.6–2.13 (thesis section 2.5): V = (V_R + V_L)/2 [m/s], ω = (V_R − V_L)/l [rad/s], no lateral
motion. Over a step Δt [s] at constant speeds the robot moves along a circular arc of turn
Δθ = ω Δt, and its centre moves by the chord 2 (V/ω) sin(Δθ/2) in the direction θ + Δθ/2.
``topotrack.kinematics.diff_drive_step`` is the same model in plain Python (the reference).
"""

from __future__ import annotations

import math

from numba import njit

from .state import Pose

__all__ = ["arc_pose", "arc"]


@njit(cache=True, forceinline=True, _nrt=False)
def arc_pose(pose, vl, vr, dt, l):
    """The exact arc of a step at wheel speeds ``vl``, ``vr`` [m/s] over ``dt`` [s], wheel base ``l`` [m],
    from ``pose`` (a ``state.Pose``: x [m], y [m], θ [rad] and its cosine and sine).

    Returns the ``Pose`` at the end: the new cosine and sine by rotating the old ones by Δθ, so that
    a step needs no trigonometric call (|Δθ| < 0.02 rad, nearly always)."""
    x, y, th, cth, sth = pose
    v = 0.5 * (vl + vr)
    dth = (vr - vl) / l * dt
    h = 0.5 * dth
    h2 = h * h
    th2 = th + dth
    if abs(h) < 0.01:
        # series of sin(h)/h and cos(h); the first omitted terms (h⁶/5040, h⁸/40320) are below 2e-16
        f = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0)
        ch = 1.0 - 0.5 * h2 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0))
        sh = h * f
        c2 = 1.0 - 2.0 * sh * sh  # cos 2h, sin 2h
        s2 = 2.0 * sh * ch
        cth2 = cth * c2 - sth * s2
        sth2 = sth * c2 + cth * s2
    else:
        sh = math.sin(h)
        ch = math.cos(h)
        f = sh / h
        cth2 = math.cos(th2)
        sth2 = math.sin(th2)
    c = v * dt * f
    return Pose(x + c * (cth * ch - sth * sh), y + c * (sth * ch + cth * sh), th2, cth2, sth2)


@njit(cache=True, forceinline=True, _nrt=False)
def arc(x, y, th, vl, vr, dt, l):
    """:func:`arc_pose` from (x [m], y [m], θ [rad]) alone: returns (x, y, θ)."""
    end = arc_pose(Pose(x, y, th, math.cos(th), math.sin(th)), vl, vr, dt, l)
    return end.x_m, end.y_m, end.theta_rad
