"""Random streams: one splitmix64 stream per robot; uniforms from its top 53 bits and standard
normals by the ziggurat method (Marsaglia & Tsang, 2000, with numpy's table layout).

Each robot's stream state is mixed from its seed (:func:`mix_seeds`), so a robot's run does not
depend on which other robots share its batch, and no global random state is used.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["mix_seeds", "standard_normals", "uniform", "normal", "ZIG_R"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_INV53 = 1.0 / 9007199254740992.0


@njit(cache=True, forceinline=True, _nrt=False)
def bits(state):
    """splitmix64: returns (new state, 64 random bits)."""
    z = state + _GOLDEN
    s = z
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return s, z ^ (z >> np.uint64(31))


@njit(cache=True, forceinline=True, _nrt=False)
def uniform(state):
    """Returns (new state, uniform in [0, 1)) from the top 53 of 64 random bits."""
    state, z = bits(state)
    return state, float(np.int64(z >> np.uint64(11))) * _INV53


def _ziggurat_tables(layers: int = 256, r: float = 3.6541528853610088, v: float = 0.00492867323399):
    """Marsaglia & Tsang's (2000) ziggurat for the standard normal: 256 layers of equal area ``v``,
    the base layer reaching to ``r``; the layout of numpy's tables (52-bit magnitudes)."""
    m = 2.0**52
    k = np.zeros(layers, dtype=np.uint64)
    w = np.zeros(layers)
    f = np.zeros(layers)
    dn = tn = r
    q = v / math.exp(-0.5 * dn * dn)
    k[0] = np.uint64(dn / q * m)
    w[0] = q / m
    w[-1] = dn / m
    f[0] = 1.0
    f[-1] = math.exp(-0.5 * dn * dn)
    for i in range(layers - 2, 0, -1):
        dn = math.sqrt(-2.0 * math.log(v / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = np.uint64(dn / tn * m)
        tn = dn
        f[i] = math.exp(-0.5 * dn * dn)
        w[i] = dn / m
    return k, w, f


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
#: where the ziggurat's base layer ends and its tail begins
ZIG_R = 3.6541528853610088
_MASK52 = np.uint64(0x000FFFFFFFFFFFFF)


@njit(cache=True, forceinline=True, _nrt=False)
def _ziggurat_draw(state):
    """One 64-bit draw: (new state, layer, candidate x, whether x is accepted at once)."""
    state, z = bits(state)
    idx = int(z & np.uint64(0xFF))
    z = z >> np.uint64(8)
    mag = (z >> np.uint64(1)) & _MASK52
    x = float(np.int64(mag)) * _ZIG_W[idx]
    if z & np.uint64(1):
        x = -x
    return state, idx, x, mag < _ZIG_K[idx]


@njit(cache=True)
def _normal_slow(state, idx, x):
    """The ziggurat's rare branch (< 1.3 % of draws): the wedge of layer ``idx`` or the tail."""
    while True:
        if idx == 0:
            # the tail beyond r (Marsaglia 1964)
            while True:
                state, u1 = uniform(state)
                state, u2 = uniform(state)
                xx = -math.log1p(-u1) / ZIG_R
                yy = -math.log1p(-u2)
                if yy + yy > xx * xx:
                    return state, (ZIG_R + xx) if x >= 0.0 else -(ZIG_R + xx)
        state, u = uniform(state)
        if (_ZIG_F[idx - 1] - _ZIG_F[idx]) * u + _ZIG_F[idx] < math.exp(-0.5 * x * x):
            return state, x
        state, idx, x, accepted = _ziggurat_draw(state)  # rejected: a fresh draw
        if accepted:
            return state, x


@njit(cache=True, forceinline=True, _nrt=False)
def normal(state):
    """Returns (new state, a standard normal): the ziggurat, one 64-bit draw in 98.8 % of calls."""
    state, idx, x, accepted = _ziggurat_draw(state)
    if accepted:
        return state, x
    return _normal_slow(state, idx, x)


@njit(cache=True)
def mix_seeds(seeds):
    """Each robot's stream state from its seed (uint64 array): splitmix64's output function, twice."""
    out = np.empty_like(seeds)
    for j in range(seeds.shape[0]):
        _, z = bits(seeds[j])
        _, out[j] = bits(z)
    return out


@njit(cache=True)
def standard_normals(seed, n):
    """``n`` standard normals from the kernel's stream seeded with ``seed`` (uint64), for tests."""
    out = np.empty(n)
    state = np.uint64(seed)
    for j in range(n):
        state, out[j] = normal(state)
    return out
