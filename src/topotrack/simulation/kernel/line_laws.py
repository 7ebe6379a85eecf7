"""Follow-line laws beyond the thesis' P law — its own future work (chapter 5: "PI, PD, PID …
ou métodos de estimação").

Every law turns the line offset ΔS [m] the perception gives into the offset ``u`` [m] that
eq. 3.15–3.16 multiply by K_R·2/w, so K_R keeps its meaning:

- ``p`` (the thesis): u = ΔS;
- ``pd``: u = ΔS + T_d·dΔS/dt, the derivative low-passed over ``FILTER_S`` (the readings are
  whole numbers, so a raw difference over 1 ms is mostly quantisation);
- ``pid``: the PD law plus (1/T_i)·∫ΔS dt (the integral bounded to ±``INTEGRAL_MAX_M_S`` [m·s], so
  that a long stretch beside the line does not wind it up);
- ``kalman``: a two-state Kalman filter over the offset at the sensors and its rate (constant
  rate between readings, ΔS read with the calibration's noise), and u = ê + T_d·ê̇ from the
  estimate — the derivative without the noise of differencing.

Where the sensors see no line (bare floor, or a node mark under both) ΔS carries no information:
the laws hold their state (the Kalman filter predicts only) and u is ΔS as the thesis' law has it.
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

__all__ = [
    "LawParams",
    "params",
    "LAW_P",
    "LAW_PD",
    "LAW_PID",
    "LAW_KALMAN",
    "FILTER_S",
    "INTEGRAL_MAX_M_S",
    "line_law",
    "INITIAL",
]

LAW_P, LAW_PD, LAW_PID, LAW_KALMAN = 0, 1, 2, 3
#: the derivative's low-pass time constant [s]
FILTER_S = 0.02
#: bound of the integral ∫ΔS dt [m·s]
INTEGRAL_MAX_M_S = 0.01
#: the laws' state: (last ΔS [m], filtered derivative [m/s], integral [m·s], ê [m], ê̇ [m/s], P00, P01, P11)
INITIAL = (0.0, 0.0, 0.0, 0.0, 0.0, 1e-4, 0.0, 1e-2)

LawParams = namedtuple("LawParams", ["law", "td_s", "ti_s", "meas_std_m", "accel_std_m_s2", "dt_s"])


@njit(cache=True)
def params(p):
    """The follow-line law's fields of the shared record ``p`` (``layout.SHARED``)."""
    return LawParams(
        p["line_law"], p["line_td_s"], p["line_ti_s"], p["kalman_meas_std_m"], p["kalman_accel_std_m_s2"], p["dt_s"]
    )


@njit(cache=True, forceinline=True, _nrt=False)
def _kalman(lp, st, ds, seen):
    """One predict (and, when the line is ``seen``, update) step of the offset filter."""
    _, _, _, e, v, p00, p01, p11 = st
    dt = lp.dt_s
    q = lp.accel_std_m_s2 * lp.accel_std_m_s2
    # constant-rate model, white acceleration: Q = q [dt³/3 dt²/2; dt²/2 dt]
    e = e + v * dt
    p00 = p00 + dt * (2.0 * p01 + dt * p11) + q * dt * dt * dt / 3.0
    p01 = p01 + dt * p11 + q * dt * dt / 2.0
    p11 = p11 + q * dt
    if seen:
        s = p00 + lp.meas_std_m * lp.meas_std_m
        k0 = p00 / s
        k1 = p01 / s
        r = ds - e
        e = e + k0 * r
        v = v + k1 * r
        p11 = p11 - k1 * p01
        p01 = p01 - k0 * p01
        p00 = p00 - k0 * p00
    return e, v, p00, p01, p11


@njit(cache=True, forceinline=True, _nrt=False)
def line_law(lp, st, ds, seen):
    """The offset u [m] the follow-line behaviour is fed, by law ``lp.law``, from ΔS ``ds`` [m] (``seen``:
    the sensors see the line). Returns (u, new state)."""
    if lp.law == LAW_P:
        return ds, st
    last, deriv, integ, e, v, p00, p01, p11 = st
    if lp.law == LAW_KALMAN:
        e, v, p00, p01, p11 = _kalman(lp, st, ds, seen)
        u = e + lp.td_s * v if seen else ds
        return u, (ds, deriv, integ, e, v, p00, p01, p11)
    if not seen:
        return ds, st
    a = lp.dt_s / (FILTER_S + lp.dt_s)
    deriv = deriv + a * ((ds - last) / lp.dt_s - deriv)
    u = ds + lp.td_s * deriv
    if lp.law == LAW_PID and lp.ti_s > 0.0:
        integ = min(max(integ + ds * lp.dt_s, -INTEGRAL_MAX_M_S), INTEGRAL_MAX_M_S)
        u += integ / lp.ti_s
    return u, (ds, deriv, integ, e, v, p00, p01, p11)
