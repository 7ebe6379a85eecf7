"""Local search for the order of many stops (compiled): 2-opt and segment moves with each move's
cost change in constant time, iterated from random kicks for as long as it is given — in turn a
fifth of the stops taken out and put back where they cost least, and a double bridge.

The sequences are whole paths ``seq`` = [0, stops…, n + 1] over a cost matrix ``c`` whose first row
is the start and last the goal; the ends stay put. Costs may differ each way (a map's directed
weights), so a reversed stretch is priced by prefix sums of its arcs both ways. ``before[k - 1]`` is
the bit mask of the stops that must precede stop k (a drop after its pickup); a move that breaks one
is not taken.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

__all__ = ["search_order"]

_EPS = 1e-12
#: rounds of 50 kicks in a row that find nothing better before the search gives up early
STALE_ROUNDS = 30


@njit(cache=True)
def _prefix(c, seq, fwd, bwd):
    """fwd[k] / bwd[k]: the cost of seq[0 … k] driven forward / of each of its arcs driven backward."""
    fwd[0] = 0.0
    bwd[0] = 0.0
    for k in range(seq.shape[0] - 1):
        fwd[k + 1] = fwd[k] + c[seq[k], seq[k + 1]]
        bwd[k + 1] = bwd[k] + c[seq[k + 1], seq[k]]


@njit(cache=True)
def _feasible(seq, before):
    seen = 0
    for k in range(1, seq.shape[0] - 1):
        s = seq[k]
        if seen & before[s - 1] != before[s - 1]:
            return False
        seen |= 1 << (s - 1)
    return True


@njit(cache=True)
def _two_opt(c, seq, fwd, bwd, before, precedence):
    """The first reversal of seq[i … j] that lowers the cost (and keeps the precedences): True if made."""
    m = seq.shape[0]
    for i in range(1, m - 2):
        for j in range(i + 1, m - 1):
            a, b, d, e = seq[i - 1], seq[i], seq[j], seq[j + 1]
            delta = (c[a, d] + c[b, e] - c[a, b] - c[d, e]) + (bwd[j] - bwd[i]) - (fwd[j] - fwd[i])
            if delta < -_EPS:
                seq[i : j + 1] = seq[i : j + 1][::-1].copy()
                if not precedence or _feasible(seq, before):
                    return True
                seq[i : j + 1] = seq[i : j + 1][::-1].copy()
    return False


@njit(cache=True)
def _move(c, seq, before, precedence):
    """The first move of a stretch of 1 to 3 stops elsewhere that lowers the cost: True if made."""
    m = seq.shape[0]
    for length in range(1, 4):
        for i in range(1, m - length):
            j = i + length - 1  # the stretch seq[i … j]
            a, b, d, e = seq[i - 1], seq[i], seq[j], seq[j + 1]
            removed = c[a, e] - c[a, b] - c[d, e]
            for p in range(0, m - 1):  # between seq[p] and seq[p + 1], outside the stretch
                if i - 1 <= p <= j:
                    continue
                x, y = seq[p], seq[p + 1]
                delta = removed + c[x, b] + c[d, y] - c[x, y]
                if delta < -_EPS:
                    trial = _moved(seq, i, j, p)
                    if not precedence or _feasible(trial, before):
                        seq[:] = trial
                        return True
    return False


@njit(cache=True)
def _moved(seq, i, j, p):
    """seq with seq[i … j] taken out and put back after seq[p]."""
    out = np.empty_like(seq)
    k = 0
    for q in range(seq.shape[0]):
        if i <= q <= j:
            continue
        out[k] = seq[q]
        k += 1
        if q == p:
            for r in range(i, j + 1):
                out[k] = seq[r]
                k += 1
    return out


@njit(cache=True)
def _pair_move(c, seq, before):
    """The first move of a stop j and a stop k that must follow it (a pickup and its drop), both taken
    out and put back anywhere with j first, that lowers the cost: True if made."""
    m = seq.shape[0]
    pos = np.empty(m, dtype=np.int64)
    for q in range(m):
        pos[seq[q]] = q
    r = np.empty(m - 2, dtype=np.int64)
    for k in range(1, m - 1):
        if before[k - 1] == 0:
            continue
        for j in range(1, m - 1):
            if not before[k - 1] >> (j - 1) & 1:
                continue
            i, l = pos[j], pos[k]
            if l == i + 1:
                removed = c[seq[i - 1], seq[l + 1]] - c[seq[i - 1], j] - c[j, k] - c[k, seq[l + 1]]
            else:
                removed = (
                    c[seq[i - 1], seq[i + 1]]
                    - c[seq[i - 1], j]
                    - c[j, seq[i + 1]]
                    + c[seq[l - 1], seq[l + 1]]
                    - c[seq[l - 1], k]
                    - c[k, seq[l + 1]]
                )
            w = 0
            for q in range(m):
                if q != i and q != l:
                    r[w] = seq[q]
                    w += 1
            for a in range(m - 3):
                add_j = c[r[a], j] + c[j, r[a + 1]] - c[r[a], r[a + 1]]
                for b in range(a, m - 3):
                    if b == a:
                        added = c[r[a], j] + c[j, k] + c[k, r[a + 1]] - c[r[a], r[a + 1]]
                    else:
                        added = add_j + c[r[b], k] + c[k, r[b + 1]] - c[r[b], r[b + 1]]
                    if removed + added < -_EPS:
                        trial = np.empty_like(seq)
                        t = 0
                        for q in range(m - 2):
                            trial[t] = r[q]
                            t += 1
                            if q == a:
                                trial[t] = j
                                t += 1
                            if q == b:
                                trial[t] = k
                                t += 1
                        if _feasible(trial, before):
                            seq[:] = trial
                            return True
    return False


@njit(cache=True)
def _descend(c, seq, before, precedence):
    """``seq`` improved in place until no reversal, no stretch move and (with precedences) no pair move
    lowers its cost."""
    fwd = np.empty(seq.shape[0])
    bwd = np.empty(seq.shape[0])
    while True:
        _prefix(c, seq, fwd, bwd)
        if _two_opt(c, seq, fwd, bwd, before, precedence):
            continue
        if _move(c, seq, before, precedence):
            continue
        if not (precedence and _pair_move(c, seq, before)):
            return


@njit(cache=True)
def _cost(c, seq):
    t = 0.0
    for k in range(seq.shape[0] - 1):
        t += c[seq[k], seq[k + 1]]
    return t


@njit(cache=True)
def _kick(seq):
    """A double bridge: the stops split in four stretches A B C D, rejoined A C B D."""
    n = seq.shape[0] - 2
    cuts = np.sort(np.random.choice(n - 1, 3, replace=False) + 1)
    p, q, r = cuts[0], cuts[1], cuts[2]
    out = seq.copy()
    body = seq[1 : n + 1]
    k = 1
    for part in (body[:p], body[q:r], body[p:q], body[r:]):
        out[k : k + part.shape[0]] = part
        k += part.shape[0]
    return out


@njit(cache=True)
def _insert_bounds(seq, m, s, before):
    """Where stop ``s`` may go in the partial sequence ``seq[:m]``: after every stop it must follow and
    before every stop that must follow it. Returns (first, last) insertion slots (after seq[p])."""
    lo, hi = 0, m - 2
    for q in range(1, m - 1):
        t = seq[q]
        if before[s - 1] >> (t - 1) & 1:
            lo = max(lo, q)
        if before[t - 1] >> (s - 1) & 1:
            hi = min(hi, q - 1)
    return lo, hi


@njit(cache=True)
def _ruin_recreate(c, seq, before):
    """A kick that keeps the precedences: a random fifth of the stops taken out, then each put back at
    its cheapest feasible place, a stop only once those it must follow are back."""
    n = seq.shape[0] - 2
    k = max(2, n // 5)
    out_mask = np.zeros(n + 2, dtype=np.bool_)
    for v in np.random.choice(n, k, replace=False):
        out_mask[v + 1] = True
    part = np.empty_like(seq)
    m = 0
    for q in range(seq.shape[0]):
        if not out_mask[seq[q]]:
            part[m] = seq[q]
            m += 1
    left = np.flatnonzero(out_mask)
    np.random.shuffle(left)
    placed = np.zeros(left.shape[0], dtype=np.bool_)
    for _ in range(left.shape[0]):
        for i in range(left.shape[0]):
            s = left[i]
            if placed[i]:
                continue
            waiting = False
            for j in range(left.shape[0]):
                if not placed[j] and j != i and before[s - 1] >> (left[j] - 1) & 1:
                    waiting = True
            if waiting:
                continue
            lo, hi = _insert_bounds(part, m, s, before)
            best_p, best_d = lo, np.inf
            for p in range(lo, hi + 1):
                d = c[part[p], s] + c[s, part[p + 1]] - c[part[p], part[p + 1]]
                if d < best_d:
                    best_p, best_d = p, d
            part[best_p + 2 : m + 1] = part[best_p + 1 : m].copy()
            part[best_p + 1] = s
            m += 1
            placed[i] = True
            break
    return part


@njit(cache=True)
def _rounds(c, best, before, precedence, rounds, seed):
    """``rounds`` kicks from the best sequence so far, a ruin and recreate and a double bridge in turn
    (one that breaks a precedence skipped), each descended; returns the best."""
    np.random.seed(seed)
    best_cost = _cost(c, best)
    for r in range(rounds):
        if r % 2 == 0:
            trial = _ruin_recreate(c, best, before)
        else:
            trial = _kick(best)
            if precedence and not _feasible(trial, before):
                continue
        _descend(c, trial, before, precedence)
        tc = _cost(c, trial)
        if tc < best_cost - _EPS:
            best, best_cost = trial, tc
    return best


def search_order(c: np.ndarray, start: list[int], before: np.ndarray, time_limit_s: float, seed: int = 0) -> list[int]:
    """The order of stops 1 … n from ``start`` (a feasible order) improved by descent and, while
    ``time_limit_s`` [s] lasts, by kicks and descents (rounds of 50, each round its own seed), or until
    ``STALE_ROUNDS`` rounds in a row find nothing better."""
    t0 = time.perf_counter()
    c = np.ascontiguousarray(np.where(np.isfinite(c), c, 1e18), dtype=np.float64)  # no route: never worth it
    before = np.ascontiguousarray(before, dtype=np.int64)
    precedence = bool(before.any())
    seq = np.array([0, *start, c.shape[0] - 1], dtype=np.int64)
    _descend(c, seq, before, precedence)
    k, stale, cost = 0, 0, _cost(c, seq)
    while (
        len(start) >= 4
        and time_limit_s > 0
        and stale < STALE_ROUNDS
        and (k == 0 or time.perf_counter() - t0 < time_limit_s)
    ):
        seq = _rounds(c, seq, before, precedence, 50, seed + k)
        k += 1
        new = _cost(c, seq)
        stale = 0 if new < cost - _EPS else stale + 1
        cost = new
    return [int(v) for v in seq[1:-1]]
