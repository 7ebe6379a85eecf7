"""The PMDC motor with its gearbox and reflected load (the DD&GP blockset's motor and gearbox).

State (armature current i [A], motor speed ω [rad/s]); inputs (armature voltage V [V], load
torque τ [N·m]):

    L di/dt = V − R i − k_e ω
    J dω/dt = k_t i − b ω − τ

with dry (Coulomb) friction τ = ±τ_c against the motion and stiction holding a rotor at rest
while |k_t i| ≤ τ_c. J adds half the robot's mass at the wheel, reflected through the gearbox
(÷ G² η). The linear part is integrated exactly over a step (zero-order hold,
:func:`discretise`); the wheel's ground speed is ω · r / G.
"""

from __future__ import annotations

from collections import namedtuple
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from scipy.linalg import expm

if TYPE_CHECKING:
    from ...robot import RobotProfile

__all__ = ["discretise", "MotorParams", "params", "motor_step"]


def discretise(profile: RobotProfile, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold matrices (A_d, B_d) of the motor of ``profile`` for a step ``dt_s`` [s]:
    x[k+1] = A_d x[k] + B_d u[k], x = (i, ω), u = (V, τ)."""

    mo = profile.require("motors")
    r = profile.wheel_radius_m
    j = mo.rotor_inertia_kg_m2 + 0.5 * mo.robot_mass_kg * r * r / (mo.gear_ratio**2 * mo.gear_efficiency)
    a = np.array(
        [
            [-mo.resistance_ohm / mo.inductance_h, -mo.back_emf_v_s_per_rad / mo.inductance_h],
            [mo.torque_n_m_per_a / j, -mo.viscous_n_m_s_per_rad / j],
        ]
    )
    b = np.array([[1.0 / mo.inductance_h, 0.0], [0.0, -1.0 / j]])
    big = np.zeros((4, 4))
    big[:2, :2] = a * dt_s
    big[:2, 2:] = b * dt_s
    e = expm(big)
    return e[:2, :2], e[:2, 2:]


MotorParams = namedtuple(
    "MotorParams",
    [
        "a00",
        "a01",
        "a10",
        "a11",
        "b00",
        "b01",
        "b10",
        "b11",
        "coulomb_n_m",
        "torque_n_m_per_a",
        "volt_per_duty",
        "wheel_per_motor_m_per_rad",
    ],
)


@njit(cache=True)
def params(p):
    """The motor's fields of the shared record ``p`` (its matrices from :func:`discretise`)."""
    return MotorParams(
        p["motor_a00"],
        p["motor_a01"],
        p["motor_a10"],
        p["motor_a11"],
        p["motor_b00"],
        p["motor_b01"],
        p["motor_b10"],
        p["motor_b11"],
        p["coulomb_n_m"],
        p["torque_n_m_per_a"],
        p["supply_v"] / p["duty_max"],
        p["wheel_per_motor_m_per_rad"],
    )


@njit(cache=True, forceinline=True, _nrt=False)
def motor_step(mp, cur, w, volt, stuck):
    """One exact step of the motor from current ``cur`` [A] and speed ``w`` [rad/s] at armature voltage
    ``volt`` [V]; a ``stuck`` rotor does not turn. Returns (current, speed)."""
    if stuck:
        # a blocked rotor: only the electrical part moves (w = 0)
        return mp.a00 * cur + mp.b00 * volt, 0.0
    tau_c = mp.coulomb_n_m
    drive = mp.torque_n_m_per_a * cur
    if w == 0.0 and abs(drive) <= tau_c:
        return mp.a00 * cur + mp.b00 * volt, 0.0  # stiction holds
    load = tau_c if (w > 0.0 or (w == 0.0 and drive > 0.0)) else -tau_c
    cur2 = mp.a00 * cur + mp.a01 * w + mp.b00 * volt + mp.b01 * load
    w2 = mp.a10 * cur + mp.a11 * w + mp.b10 * volt + mp.b11 * load
    if w != 0.0 and w2 * w < 0.0:
        w2 = 0.0  # friction stops the rotor within the step
    return cur2, w2
