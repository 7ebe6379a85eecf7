"""The front bump switches: which close against an obstacle standing on the line.

``bumper_switches`` switches side by side over ``bumper_width_m`` across the robot's front,
``bumper_lead_m`` ahead of the wheel axle (robot profile ``[bumpers]``; the ASURO has six over
its 10 cm front). Obstacles stand on the track at given arc lengths and are
``2 × obstacle_radius_m`` long and wide.
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

__all__ = ["BumperParams", "params", "bump_switches"]

BumperParams = namedtuple("BumperParams", ["lead_m", "half_width_m", "switch_width_m", "switches", "obstacle_radius_m"])


@njit(cache=True)
def params(p):
    """The bumper's and the obstacles' fields of the shared record ``p``."""
    return BumperParams(
        p["bumper_lead_m"],
        0.5 * p["bumper_width_m"],
        p["bumper_width_m"] / p["bumper_switches"],
        p["bumper_switches"],
        p["obstacle_radius_m"],
    )


@njit(cache=True, forceinline=True, _nrt=False)
def bump_switches(bp, obstacles, jo, s_m, e_m):
    """The switches closed for the axle at progress ``s_m`` [m] and lateral offset ``e_m`` [m, left
    positive] past the obstacles at sorted arc lengths ``obstacles`` [m], the next one ``jo``.

    Returns (next obstacle, any switch closed, closed switches as a bit mask, bit 0 the leftmost).
    """
    n_obst = obstacles.shape[0]
    r = bp.obstacle_radius_m
    while jo < n_obst and obstacles[jo] < s_m - r:
        jo += 1
    switches = 0
    # reached along the track, and across it: the obstacle (±r about the line) overlaps the front
    if not (jo < n_obst and s_m + bp.lead_m >= obstacles[jo] - r and abs(e_m) < bp.half_width_m + r):
        return jo, False, switches
    # the obstacle stands on the line, -e_m to the left of the robot's centre line
    for b in range(bp.switches):
        lo_b = bp.half_width_m - (b + 1) * bp.switch_width_m
        hi_b = lo_b + bp.switch_width_m
        if -e_m + r > lo_b and -e_m - r < hi_b:
            switches |= 1 << b
    return jo, True, switches
