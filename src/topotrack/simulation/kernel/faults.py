"""Motor faults (thesis section 4.6) and the user's own (``FaultModel``).

- noise: a uniform value in ± ``noise_amp_m_s`` added to each motor's output [m/s], drawn anew
  every ``noise_hold_steps``; the encoders see it (it turns the wheel);
- bias: a constant speed added to a wheel's ground speed [m/s] (unequal wheels: the encoders
  do not see it), e.g. the thesis' severe fault, +0.005 m/s on one wheel;
- slip: a fraction of a wheel's ground speed lost (0…1; not seen by the encoders);
- stuck: a wheel that blocks from ``stuck_step`` on (0 none, 1 left, 2 right).
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

from .rng import uniform

__all__ = ["FaultParams", "params", "draw_noise", "wheel_noise", "stuck_wheels", "ground_speed"]

FaultParams = namedtuple(
    "FaultParams",
    [
        "noise_amp_m_s",
        "hold_steps",
        "bias_left_m_s",
        "bias_right_m_s",
        "grip_left",
        "grip_right",
        "stuck_side",
        "stuck_step",
    ],
)


@njit(cache=True)
def params(r):
    """The faults of robot record ``r`` (``layout.ROBOT``)."""
    return FaultParams(
        noise_amp_m_s=r["noise_amp_m_s"],
        hold_steps=max(1, r["noise_hold_steps"]),
        bias_left_m_s=r["bias_left_m_s"],
        bias_right_m_s=r["bias_right_m_s"],
        grip_left=1.0 - r["slip_left"],
        grip_right=1.0 - r["slip_right"],
        stuck_side=r["stuck_side"],
        stuck_step=r["stuck_step"],
    )


@njit(cache=True, forceinline=True, _nrt=False)
def draw_noise(fp, rs, noise_l, noise_r):
    """New noise values [m/s] for both motors (two uniforms from the stream ``rs``), or the old ones
    when there is no noise. Returns (rs, noise left, noise right)."""
    if fp.noise_amp_m_s > 0.0:
        rs, u1 = uniform(rs)
        rs, u2 = uniform(rs)
        return rs, fp.noise_amp_m_s * (2.0 * u1 - 1.0), fp.noise_amp_m_s * (2.0 * u2 - 1.0)
    return rs, noise_l, noise_r


@njit(cache=True, forceinline=True, _nrt=False)
def wheel_noise(fp, rs, hold_left, noise_l, noise_r):
    """The wheel noise [m/s] for this step: drawn anew when ``hold_left`` (steps until the next draw)
    reaches 0. Returns (rs, hold_left for the next step, noise left, noise right)."""
    if hold_left == 0:
        hold_left = fp.hold_steps
        rs, noise_l, noise_r = draw_noise(fp, rs, noise_l, noise_r)
    return rs, hold_left - 1, noise_l, noise_r


@njit(cache=True, forceinline=True, _nrt=False)
def stuck_wheels(fp, step):
    """(left stuck, right stuck) at time step ``step``."""
    return fp.stuck_side == 1 and step >= fp.stuck_step, fp.stuck_side == 2 and step >= fp.stuck_step


@njit(cache=True, forceinline=True, _nrt=False)
def ground_speed(wheel, bias, grip):
    """A wheel's speed over the floor [m/s] from its rim speed ``wheel``: bias added, slip taken off."""
    return (wheel + bias) * grip
