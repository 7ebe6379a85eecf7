"""The minimal closed-loop kernel ``topotrack bench`` runs beside the simulator: what a batch of line followers
costs with nothing but the loop itself.

Each robot is a differential drive on the straight line y = 0, started 5 cm off it: a forward-Euler
step of the unicycle, each wheel's speed with a uniform noise of its own from an inline xorshift64
stream, a proportional correction of the wheel speeds from the lateral offset, both wheels clamped
to ±``v_max`` — about 25 floating-point operations per robot-step, robots in parallel (``prange``).
The simulator's batch (:func:`topotrack.simulation.simulate`, kinematic mode) runs the same
closed loop with everything the thesis' robot has; ``batch_vs_minimal_kernel`` is its throughput
over this one's, measured side by side.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit, prange

__all__ = ["minimal_batch", "minimal_rate"]

#: the robot of the baseline: speed [m/s], wheel base [m], line gain [1/s], wheel clamp [m/s], noise [m/s]
SPEED_M_S, WHEEL_BASE_M, GAIN_PER_S, V_MAX_M_S, NOISE_M_S = 0.3, 0.1, 10.0, 0.5, 0.01


@njit(cache=True, parallel=True)
def minimal_batch(seeds: np.ndarray, steps: int, dt_s: float) -> np.ndarray:
    """Drive ``len(seeds)`` robots ``steps`` steps of ``dt_s`` [s]; each robot's final lateral offset [m] plus
    its distance driven [m] (returned so that no step can be left out)."""
    out = np.empty(seeds.size)
    for i in prange(seeds.size):
        s = np.uint64(seeds[i]) * np.uint64(0x9E3779B97F4A7C15) | np.uint64(1)
        x, y, th, dist = 0.0, 0.05, 0.0, 0.0
        for _ in range(steps):
            s ^= s << np.uint64(13)
            s ^= s >> np.uint64(7)
            s ^= s << np.uint64(17)
            noise_l = (float(s >> np.uint64(40)) * (1.0 / 16777216.0) - 0.5) * 2.0 * NOISE_M_S
            noise_r = (float(s & np.uint64(0xFFFFFF)) * (1.0 / 16777216.0) - 0.5) * 2.0 * NOISE_M_S
            u = GAIN_PER_S * y * WHEEL_BASE_M  # the offset's correction, as a wheel-speed difference
            vl = min(max(SPEED_M_S + u + noise_l, -V_MAX_M_S), V_MAX_M_S)
            vr = min(max(SPEED_M_S - u + noise_r, -V_MAX_M_S), V_MAX_M_S)
            v, w = 0.5 * (vl + vr), (vr - vl) / WHEEL_BASE_M
            x += v * math.cos(th) * dt_s
            y += v * math.sin(th) * dt_s
            th += w * dt_s
            dist += abs(v) * dt_s
        out[i] = y + dist + 0.0 * x
    return out


def minimal_rate(n: int, robot_steps: float, repeat: int = 5, dt_s: float = 0.001) -> float:
    """Robot-steps per second of :func:`minimal_batch` for ``n`` robots, the best of ``repeat`` calls of about
    ``robot_steps`` robot-steps each."""
    seeds = np.arange(n, dtype=np.int64)
    steps = max(1, int(robot_steps / n))
    minimal_batch(seeds[:2], 10, dt_s)
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        minimal_batch(seeds, steps, dt_s)
        best = min(best, time.perf_counter() - t)
    return n * steps / best
