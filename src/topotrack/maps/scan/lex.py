"""The scanner's pieces: literals, strings, numbers, and the tables and buffers built from their spans.

Every function takes the file as a ``uint8`` array ``b`` and a position; a piece that is not there
gives -1 as its end, and every later piece given -1 gives -1 again, so a line is read as a chain of
calls and tested once at its end.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = [
    "DONE",
    "FULL",
    "BAD",
    "POW10",
    "borrowed",
    "literals",
    "match",
    "string",
    "number",
    "number_end",
    "value_of",
    "integer",
    "same_bytes",
    "same_number",
    "name_table",
    "lookup",
    "gather",
    "span_ends",
    "numbers_at",
]


@intrinsic
def borrowed(typingctx, arr):
    """The array ``arr`` without its reference count: for the scanners' own entry points to hand their
    arrays to the small functions they call millions of times. Each such call would otherwise count a
    reference to each array it is given, in and out (two atomic operations, about 13 ns: more than the
    work of a call); the caller holds the arrays for as long as the view is used."""

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, args[0])
        view = context.make_array(sig.return_type)(context, builder)
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        for field in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(view, field, getattr(src, field))
        return view._getvalue()

    return arr(arr), codegen


#: what a resumable layout reader says: at the end of its part; out of room in its arrays (make them larger and
#: call again from where it stopped); the text leaves the layout
DONE, FULL, BAD = 0, 1, -1

#: 10**0 ... 10**22, each exact in a float (5**22 < 2**53)
POW10 = np.array([10.0**k for k in range(23)])
_POW5 = np.array([5**k for k in range(23)], dtype=np.uint64)
_LOW32 = np.uint64(0xFFFFFFFF)
_U32 = np.uint64(32)


def literals(*texts: str) -> np.ndarray:
    """The literals a layout matches, as one array for :func:`match`: row j is text j's length, then its bytes
    (one array, not a tuple of them: each call would count a reference to every array of a tuple)."""
    raw = [t.encode() for t in texts]
    out = np.zeros((len(raw), 1 + max(map(len, raw))), dtype=np.uint8)
    for j, r in enumerate(raw):
        if len(r) > 255:
            raise ValueError(f"literal {j} is longer than 255 bytes")
        out[j, 0], out[j, 1 : 1 + len(r)] = len(r), np.frombuffer(r, dtype=np.uint8)
    return out


@njit(cache=True)
def match(b, p, lits, j):
    """The position after literal ``j`` of ``lits`` (:func:`literals`) if it is at ``p``, else -1 (compared
    without an early exit, which the compiler turns into a few vector instructions)."""
    n = np.int64(lits[j, 0])
    if p < 0 or p + n > b.size:
        return -1
    d = np.uint8(0)
    for k in range(n):
        d |= b[p + k] ^ lits[j, k + 1]
    return p + n if d == 0 else -1


@njit(cache=True)
def string(b, p):
    """The end (past the closing quote) of a string at ``p`` without escapes or control characters, else -1."""
    if p < 0 or p >= b.size or b[p] != 34:
        return -1
    q = p + 1
    while q < b.size:
        c = b[q]
        if c == 34:
            return q + 1
        if c == 92 or c < 32 or c == 127:
            return -1
        q += 1
    return -1


@njit(cache=True)
def _digits(b, p):
    q = p
    while q < b.size and 48 <= b[q] <= 57:
        q += 1
    return q


@njit(cache=True)
def number_end(b, p):
    """The end of a float literal at ``p`` — ``-?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?`` with a fraction
    or an exponent, as JSON and TOML write floats — or -1 if there is none."""
    if p < 0 or p >= b.size:
        return -1
    start = p + (b[p] == 45)
    q = _digits(b, start)
    if q == start or (b[start] == 48 and q - start > 1):
        return -1
    is_float = False
    if q < b.size and b[q] == 46:
        f0 = q + 1
        q = _digits(b, f0)
        if q == f0:
            return -1
        is_float = True
    if q < b.size and (b[q] == 101 or b[q] == 69):
        q += 1
        q += q < b.size and (b[q] == 43 or b[q] == 45)
        e0 = q
        q = _digits(b, e0)
        if q == e0:
            return -1
        is_float = True
    return q if is_float else -1


@njit(cache=True)
def value_of(b, p, end, pow10):
    """The value of the float literal ``b[p:end]`` (read by :func:`number_end`); NaN where it is not exact by
    the fast paths: at most 15 significant digits and a power of ten up to 22 (one exact product or
    division: Clinger's), or at most 18 digits over a power of ten up to 22 (:func:`_quotient`)."""
    neg = b[p] == 45
    mant, sig, scale, frac, e, eneg = 0, 0, 0, False, 0, False
    q = p + neg
    while q < end:
        c = b[q]
        if c == 46:
            frac = True
        elif c == 101 or c == 69:
            break
        else:
            d = c - 48
            if sig > 0 or d != 0:
                sig += 1
                mant = mant * 10 + d if sig <= 18 else mant
            scale -= frac
        q += 1
    if q < end:  # the exponent
        q += 1
        eneg = b[q] == 45
        q += b[q] == 45 or b[q] == 43
        if end - q > 6:
            return np.nan if sig else (-0.0 if neg else 0.0)
        while q < end:
            e, q = e * 10 + (b[q] - 48), q + 1
    scale = scale - e if eneg else scale + e
    if sig == 0:
        return -0.0 if neg else 0.0
    if sig > 18 or scale < -22 or scale > 22 or (sig > 15 and scale >= 0):
        return np.nan
    if sig <= 15:
        v = float(mant) * pow10[scale] if scale >= 0 else float(mant) / pow10[-scale]
    else:
        v = _quotient(mant, -scale, pow10)
    return -v if neg else v


@njit(cache=True)
def number(b, p, pow10):
    """A float literal at ``p`` (:func:`number_end`): (end, value), end -1 if there is none; the value NaN
    where it is to be parsed from the text (:func:`value_of`)."""
    end = number_end(b, p)
    if end < 0:
        return -1, 0.0
    return end, value_of(b, p, end, pow10)


@njit(cache=True)
def _product(a, c):
    """The 128-bit product of two unsigned 64-bit integers, as (high, low) words."""
    a0, a1, c0, c1 = a & _LOW32, a >> _U32, c & _LOW32, c >> _U32
    p00, p01, p10 = a0 * c0, a0 * c1, a1 * c0
    mid = (p00 >> _U32) + (p01 & _LOW32) + (p10 & _LOW32)
    return a1 * c1 + (p01 >> _U32) + (p10 >> _U32) + (mid >> _U32), (mid << _U32) | (p00 & _LOW32)


@njit(cache=True)
def _shifted(hi, lo, s):
    """(hi, lo) << s for 0 <= s < 128 (the caller keeps the result within 128 bits)."""
    if s == 0:
        return hi, lo
    if s >= 64:
        return lo << np.uint64(s - 64), np.uint64(0)
    return (hi << np.uint64(s)) | (lo >> np.uint64(64 - s)), lo << np.uint64(s)


@njit(cache=True)
def _compare(a_hi, a_lo, b_hi, b_lo):
    if a_hi != b_hi:
        return -1 if a_hi < b_hi else 1
    if a_lo != b_lo:
        return -1 if a_lo < b_lo else 1
    return 0


@njit(cache=True)
def _quotient(w, k, pow10):
    """The float nearest to ``w`` / 10**k (``w`` < 10**18, 1 <= k <= 22), or NaN where it is a tie: a first
    guess by floats (within about one unit in the last place), then checked and moved in exact integer
    arithmetic. ``w`` / 10**k rounds to m·2**E (2**52 <= m < 2**53) exactly when it lies strictly between
    the midpoints to its neighbours: (4m - 2)·5**k < w·2**(2 - E - k) < (4m + 2)·5**k, where at the
    bottom of a binade (m = 2**52, the neighbour below half as far) the lower side is (4m - 1)·5**k; each
    side within 128 bits."""
    x = float(w) / pow10[k]
    uw, five = np.uint64(w), _POW5[k]
    f, e = math.frexp(x)
    m, exp2 = np.uint64(f * 9007199254740992.0), e - 53  # x = m·2**exp2
    bottom, top = np.uint64(4503599627370496), np.uint64(9007199254740992)  # 2**52, 2**53
    for _ in range(4):
        s = 2 - exp2 - k
        a_hi, a_lo = _shifted(np.uint64(0), uw, max(s, 0))
        low = np.uint64(4) * m - (np.uint64(1) if m == bottom else np.uint64(2))
        below_hi, below_lo = _shifted(*_product(low, five), max(-s, 0))
        above_hi, above_lo = _shifted(*_product(np.uint64(4) * m + np.uint64(2), five), max(-s, 0))
        lo, hi = _compare(a_hi, a_lo, below_hi, below_lo), _compare(a_hi, a_lo, above_hi, above_lo)
        if lo > 0 and hi < 0:
            return math.ldexp(float(m), exp2)
        if lo == 0 or hi == 0:
            return np.nan
        if lo < 0:
            m -= np.uint64(1)
            if m < bottom:
                m, exp2 = top - np.uint64(1), exp2 - 1
        else:
            m += np.uint64(1)
            if m >= top:
                m, exp2 = bottom, exp2 + 1
    return np.nan


@njit(cache=True)
def integer(b, p):
    """A non-negative integer literal at ``p`` of at most 15 digits: (end, value), end -1 if none."""
    if p < 0:
        return -1, 0
    q = _digits(b, p)
    if q == p or q - p > 15 or (b[p] == 48 and q - p > 1):
        return -1, 0
    v = 0
    for k in range(p, q):
        v = v * 10 + (b[k] - 48)
    return q, v


@njit(cache=True)
def same_bytes(b, s1, e1, s2, e2):
    """``b[s1:e1]`` and ``b[s2:e2]`` are the same bytes."""
    if e1 - s1 != e2 - s2:
        return False
    for k in range(e1 - s1):
        if b[s1 + k] != b[s2 + k]:
            return False
    return True


@njit(cache=True)
def same_number(b, p1, p2):
    """The number literals at ``p1`` and ``p2`` are the same text."""
    return same_bytes(b, p1, number_end(b, p1), p2, number_end(b, p2))


@njit(cache=True)
def _fnv(b, s, e):
    h = np.uint64(14695981039346656037)
    for k in range(s, e):
        h = (h ^ np.uint64(b[k])) * np.uint64(1099511628211)
    return h


@njit(cache=True)
def name_table(b, name_s, name_e):
    """An open-addressing table of the names' rows by their bytes (FNV-1a), each name at its first row; and
    whether a name is given twice."""
    b, name_s, name_e = borrowed(b), borrowed(name_s), borrowed(name_e)
    n = name_s.size
    size = 1
    while size < 2 * n + 2:
        size *= 2
    table = np.full(size, -1, dtype=np.int64)
    mask = np.uint64(size - 1)
    twice = False
    for row in range(n):
        slot = _fnv(b, name_s[row], name_e[row]) & mask
        seen = False
        while table[slot] >= 0 and not seen:
            other = table[slot]
            seen = same_bytes(b, name_s[row], name_e[row], name_s[other], name_e[other])
            slot = slot if seen else (slot + np.uint64(1)) & mask
        if seen:
            twice = True
        else:
            table[slot] = row
    return table, twice


@njit(cache=True)
def lookup(b, table, name_s, name_e, s, e):
    """The rows of the names spanned by ``s``, ``e`` in ``table`` (-1 where there is none)."""
    b, table, name_s = borrowed(b), borrowed(table), borrowed(name_s)
    name_e, s, e = borrowed(name_e), borrowed(s), borrowed(e)
    out = np.full(s.size, -1, dtype=np.int64)
    mask = np.uint64(table.size - 1)
    for k in range(s.size):
        slot = _fnv(b, s[k], e[k]) & mask
        while table[slot] >= 0:
            row = table[slot]
            if same_bytes(b, s[k], e[k], name_s[row], name_e[row]):
                out[k] = row
                break
            slot = (slot + np.uint64(1)) & mask
    return out


@njit(cache=True)
def gather(b, s, e, sep):
    """The spans' bytes joined by the byte ``sep`` (one buffer, to decode or parse at once)."""
    total = 0
    for k in range(s.size):
        total += e[k] - s[k] + 1
    out = np.empty(max(total - 1, 0), dtype=np.uint8)
    q = 0
    for k in range(s.size):
        for j in range(s[k], e[k]):
            out[q] = b[j]
            q += 1
        if q < out.size:
            out[q] = sep
            q += 1
    return out


@njit(cache=True)
def span_ends(b, starts):
    """The end of the number literal at each of ``starts``."""
    b, starts = borrowed(b), borrowed(starts)
    out = np.empty(starts.size, dtype=np.int64)
    for k in range(starts.size):
        out[k] = number_end(b, starts[k])
    return out


@njit(cache=True)
def numbers_at(b, at, pow10):
    """The values of the number literals at the positions ``at`` (1-d; NaN where a position is -1 or the
    fast path is not exact)."""
    b, at, pow10 = borrowed(b), borrowed(at), borrowed(pow10)
    out = np.full(at.size, np.nan)
    for k in range(at.size):
        if at[k] >= 0:
            out[k] = number(b, at[k], pow10)[1]
    return out
