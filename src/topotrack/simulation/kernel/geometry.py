"""Path geometry: the driven track as a polyline, and where a point lies along it.

The lateral error of the thesis' metrics (eq. 4.1) and the CDRT offset are measured against
the route's track sampled every 2 mm. :func:`locate` walks from the last match instead of
searching the whole path: that keeps the match on the stretch being driven where the track
crosses itself (the factory's rose). Where the path turns back on itself (a half turn at a dead
end: the stretch in and the stretch out lie on the same line, microns apart) nearness cannot tell
them apart; there the match is the stretch whose direction agrees with the robot's heading.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "path_geometry",
    "chord_geometry",
    "seg_dist2",
    "segment_flags",
    "locate",
    "TURN_AHEAD",
    "STRAIGHT",
    "FOLD",
    "LOCATE_WINDOW",
    "FOLD_REACH",
    "G_X",
    "G_Y",
    "G_S",
    "G_DX",
    "G_DY",
    "G_INV_L2",
    "G_UX",
    "G_UY",
]

#: columns of the path geometry ``geo`` (one row of 8 float64 per path point: a cache line);
#: the segment columns describe segment k = point k → point k + 1 (zero on the last row)
G_X, G_Y, G_S, G_DX, G_DY, G_INV_L2, G_UX, G_UY = range(8)

#: bits of ``seg_flags``: a corner within the look-ahead; the segment and its neighbours on one line;
#: within ``FOLD_REACH`` of a vertex where the path turns back (by more than ``FOLD_TURN_DEG``)
TURN_AHEAD = 1
STRAIGHT = 2
FOLD = 4

#: path segments :func:`locate` may walk from its last match in one call (2 mm each: 40 cm)
LOCATE_WINDOW = 200
_LOOKAHEAD = 25  # path segments (2 mm each) searched past a local minimum: 5 cm
#: path segments either side of a fold vertex that :func:`locate` matches by heading (2 mm each:
#: 10 cm, beyond the sensors' lead and a robot's overshoot of the dead end)
FOLD_REACH = 50
#: a turn at one vertex sharper than this [deg] is a fold
FOLD_TURN_DEG = 120.0


def _segments(geo: np.ndarray, d: np.ndarray) -> None:
    """Fill the segment columns of the rows ``geo`` from their segments' vectors ``d`` (k × 2) [m]."""
    l2 = np.einsum("ij,ij->i", d, d)
    geo[:, G_DX] = d[:, 0]
    geo[:, G_DY] = d[:, 1]
    ok = l2 > 0.0
    geo[:, G_INV_L2] = np.divide(1.0, l2, out=np.zeros_like(l2), where=ok)
    ln = np.sqrt(l2)
    geo[:, G_UX] = np.divide(d[:, 0], ln, out=np.ones_like(ln), where=ok)
    geo[:, G_UY] = np.divide(d[:, 1], ln, out=np.zeros_like(ln), where=ok)


def path_geometry(xy: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The kernel's ``geo`` array for a polyline ``xy`` (n × 2) [m] with arc lengths ``s`` [m]."""
    n = len(xy)
    geo = np.zeros((n, 8))
    geo[:, G_X] = xy[:, 0]
    geo[:, G_Y] = xy[:, 1]
    geo[:, G_S] = s
    _segments(geo[:-1], np.diff(xy, axis=0))
    return geo


def chord_geometry(chords: np.ndarray) -> np.ndarray:
    """``geo`` rows for separate chords (x0, y0, x1, y1) [m] (k × 4), one row each (``G_S`` unused):
    :func:`seg_dist2` measures them as it measures the path's segments."""
    chords = np.asarray(chords, dtype=float).reshape(-1, 4)
    geo = np.zeros((len(chords), 8))
    geo[:, G_X] = chords[:, 0]
    geo[:, G_Y] = chords[:, 1]
    _segments(geo, chords[:, 2:4] - chords[:, 0:2])
    return geo


def _turn_ahead(xy: np.ndarray, lookahead: int = _LOOKAHEAD, min_turn_deg: float = 5.0) -> np.ndarray:
    """Per path segment: does the path turn by more than ``min_turn_deg`` within ``lookahead`` segments?"""
    d = np.diff(xy, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi) > math.radians(min_turn_deg)
    # also a sharp change accumulated over a few segments (a tight arc is many small turns)
    acc = np.abs((h[np.minimum(np.arange(len(h)) + 5, len(h) - 1)] - h + np.pi) % (2 * np.pi) - np.pi)
    flag = np.concatenate([turn, [False]]) | (acc > math.radians(min_turn_deg))
    out = np.zeros(len(h), dtype=np.bool_)
    idx = np.flatnonzero(flag)
    for j in idx:  # mark the segments that have this vertex within their look-ahead
        out[max(0, j - lookahead - 1) : j + 1] = True
    return out


def segment_flags(xy: np.ndarray) -> np.ndarray:
    """The per-segment flags :func:`locate` reads (``TURN_AHEAD``, ``STRAIGHT``) for a polyline [m]."""
    xy = np.asarray(xy, dtype=float)
    turn = _turn_ahead(xy)
    d = np.diff(xy, axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    u = d / np.where(ln > 0, ln, 1.0)[:, None]
    # consecutive segments on one line: same direction to within 1e-9 rad (and neither of zero length)
    same = (np.abs(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]) < 1e-9) & (np.einsum("ij,ij->i", u[:-1], u[1:]) > 0)
    same &= (ln[:-1] > 0) & (ln[1:] > 0)
    straight = np.ones(len(d), dtype=bool)
    straight[1:] &= same
    straight[:-1] &= same
    fold = np.zeros(len(d), dtype=bool)
    for j in np.flatnonzero(np.einsum("ij,ij->i", u[:-1], u[1:]) < math.cos(math.radians(FOLD_TURN_DEG))):
        fold[max(0, j + 1 - FOLD_REACH) : j + 1 + FOLD_REACH] = True  # vertex j + 1 joins segments j and j + 1
    return (
        np.where(turn, TURN_AHEAD, 0).astype(np.uint8)
        | np.where(straight & ~turn, STRAIGHT, 0).astype(np.uint8)
        | np.where(fold, FOLD, 0).astype(np.uint8)
    )


@njit(cache=True, forceinline=True, _nrt=False)
def seg_dist2(geo, k, x, y):
    """(Squared distance [m²] from (x, y) to segment ``k`` of ``geo``, its parameter 0…1 there)."""
    dx = geo[k, G_DX]
    dy = geo[k, G_DY]
    rx = x - geo[k, G_X]
    ry = y - geo[k, G_Y]
    t = min(max((rx * dx + ry * dy) * geo[k, G_INV_L2], 0.0), 1.0)
    qx = t * dx - rx
    qy = t * dy - ry
    return qx * qx + qy * qy, t


# The functions the step loop calls with arrays are compiled without numba's reference counting
# (``_nrt=False``: they only read and write elements). Otherwise every call increments and
# decrements the arrays' shared counters atomically, and with two threads those counters bounce
# between the cores.


@njit(cache=True, _nrt=False)
def locate(geo, seg_flags, k, x, y, window, hx, hy):
    """Nearest path segment to (x, y) [m] found by walking from segment ``k`` (at most ``window`` steps).

    Returns (segment, progress s [m], signed offset [m, left positive]); the path's unit tangent
    there is ``geo[segment, G_UX:G_UY + 1]``.
    ``seg_flags[k] & TURN_AHEAD`` marks segments with a corner within the look-ahead: only there
    can a small rise in distance hide a closer stretch just past the corner. Near a fold
    (``seg_flags[k] & FOLD``) the match is :func:`_locate_in_fold`'s, by the heading (``hx``, ``hy``).
    """
    if seg_flags[k] & FOLD:
        return _locate_in_fold(geo, k, x, y, hx, hy)
    rx = x - geo[k, G_X]
    ry = y - geo[k, G_Y]
    t0 = (rx * geo[k, G_DX] + ry * geo[k, G_DY]) * geo[k, G_INV_L2]
    if 0.01 < t0 < 0.99 and seg_flags[k] & STRAIGHT:
        # the common case, decided without the walk: on a straight, a point projecting inside segment k
        # (by more than 1 % of it) is strictly closer to k than to its neighbours on the same line,
        # by far more than their deviation from it (< 1e-9 rad)
        return k, geo[k, G_S] + t0 * (geo[k + 1, G_S] - geo[k, G_S]), geo[k, G_UX] * ry - geo[k, G_UY] * rx
    last = geo.shape[0] - 2
    best, bt = seg_dist2(geo, k, x, y)
    # forward through ties: past a corner the incoming straight is a plateau of equal distances,
    # and the robot drives forward along its path; backward only on a strict improvement
    start = k
    steps = 0
    kk, bb, tt = k, best, bt
    while steps < window and kk < last:
        d, t = seg_dist2(geo, kk + 1, x, y)
        if d <= bb:
            kk, bb, tt = kk + 1, d, t
            steps += 1
            continue
        # a small bump before a corner (the robot a little outside it): look a few segments further
        if not seg_flags[kk] & TURN_AHEAD:
            break
        jump = -1
        for j in range(kk + 2, min(kk + 2 + _LOOKAHEAD, last + 1)):
            d, t = seg_dist2(geo, j, x, y)
            if d < bb:
                jump, bb, tt = j, d, t
                break
        if jump < 0:
            break
        steps += jump - kk
        kk = jump
    if bb < best or kk != start:
        k, best, bt = kk, bb, tt
    if k == start:
        steps = 0
        while steps < window and k > 0:
            d, t = seg_dist2(geo, k - 1, x, y)
            if d < best:
                best, bt, k = d, t, k - 1
                steps += 1
            else:
                break
    return _offset_on(geo, k, last, best, bt, x, y)


@njit(cache=True, _nrt=False)
def _locate_in_fold(geo, k, x, y, hx, hy):
    """:func:`locate` near a fold: the nearest of the segments within twice ``FOLD_REACH`` of ``k`` whose
    direction agrees with the heading (``hx``, ``hy``) (a unit vector), or the nearest of all if none
    does. Both stretches of a fold are candidates at about the same distance; the robot drives the one
    it faces, and while it turns round on the spot the match passes from one to the other where both
    meet, so its progress does not jump."""
    last = geo.shape[0] - 2
    best, bt, kb = math.inf, 0.0, k
    agree, at, ka = math.inf, 0.0, -1
    for j in range(max(0, k - 2 * FOLD_REACH), min(last, k + 2 * FOLD_REACH) + 1):
        d, t = seg_dist2(geo, j, x, y)
        if d < best:
            best, bt, kb = d, t, j
        if d < agree and geo[j, G_UX] * hx + geo[j, G_UY] * hy >= 0.0:
            agree, at, ka = d, t, j
    if ka >= 0:
        return _offset_on(geo, ka, last, agree, at, x, y)
    return _offset_on(geo, kb, last, best, bt, x, y)


@njit(cache=True, forceinline=True, _nrt=False)
def _offset_on(geo, k, last, best, bt, x, y):
    """(segment, progress [m], signed offset [m]) of (x, y) matched to segment ``k`` at parameter ``bt``."""
    dx = geo[k, G_DX]
    dy = geo[k, G_DY]
    rx = x - geo[k, G_X]
    ry = y - geo[k, G_Y]
    cross = dx * ry - dy * rx
    ds = geo[k + 1, G_S] - geo[k, G_S]
    inv_l2 = geo[k, G_INV_L2]
    if inv_l2 > 0.0 and (k == 0 or k == last):
        t_raw = (rx * dx + ry * dy) * inv_l2
        if (k == 0 and t_raw < 0.0) or (k == last and t_raw > 1.0):
            # before the start or past the end: the offset from the path's end line, not from its end point
            return k, geo[k, G_S] + t_raw * ds, cross * math.sqrt(inv_l2)
    off = math.sqrt(best)
    if cross < 0.0:
        off = -off
    return k, geo[k, G_S] + bt * ds, off
