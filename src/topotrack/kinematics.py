"""Differential-drive kinematics (thesis eq. 2.6–2.13), exact for constant wheel speeds.

With wheel speeds V_L, V_R held for a time dt the robot moves on a circular arc (or a straight
line, or turns in place): V = (V_R + V_L)/2, ω = (V_R − V_L)/l. The update below is that arc
in chord form — chord length V·dt·sinc(ω·dt/2) along θ + ω·dt/2 — which is exact for every
case and has no 0/0 at ω = 0 (no 1e-16 tricks).

>>> diff_drive_step(0.0, 0.0, 0.0, 0.1, 0.1, 2.0, 0.1)
(0.2, 0.0, 0.0)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["diff_drive_step", "integrate_wheel_speeds", "half_sinc", "wrap_angle"]


def wrap_angle(a, half_turn: float = math.pi):
    """The angle ``a`` [rad] (a number or a numpy array) brought into [−π, π); ``half_turn=180.0`` for
    degrees. The one wrap of the package (the kernel's compiled ones are its own).

    >>> wrap_angle(3 * math.pi / 2), wrap_angle(270.0, 180.0)
    (-1.5707963267948966, -90.0)
    """
    return (a + half_turn) % (2 * half_turn) - half_turn


def half_sinc(h: float) -> float:
    """sin(h)/h, with its series near 0."""
    if abs(h) < 1e-4:
        return 1.0 - h * h / 6.0
    return math.sin(h) / h


def diff_drive_step(
    x: float, y: float, theta: float, v_left: float, v_right: float, dt: float, wheel_base: float
) -> tuple[float, float, float]:
    """Pose [m, m, rad] after holding ``v_left``, ``v_right`` [m/s] for ``dt`` [s] (wheel base [m])."""
    v = 0.5 * (v_left + v_right)
    dtheta = (v_right - v_left) / wheel_base * dt
    chord = v * dt * half_sinc(0.5 * dtheta)
    mid = theta + 0.5 * dtheta
    return (x + chord * math.cos(mid), y + chord * math.sin(mid), theta + dtheta)


def integrate_wheel_speeds(
    start_pose: tuple[float, float, float],
    v_left: np.ndarray,
    v_right: np.ndarray,
    durations: np.ndarray,
    wheel_base: float,
) -> np.ndarray:
    """Poses after each constant-speed piece, shape (n + 1, 3), starting with ``start_pose``."""
    out = np.empty((len(durations) + 1, 3))
    out[0] = start_pose
    x, y, th = start_pose
    for k, (vl, vr, dt) in enumerate(zip(v_left, v_right, durations)):
        x, y, th = diff_drive_step(x, y, th, float(vl), float(vr), float(dt), wheel_base)
        out[k + 1] = (x, y, th)
    return out
