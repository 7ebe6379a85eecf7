"""The TOML layout ``tomli_w`` writes for a map: the ``nodes`` array of inline tables, one a line, and the
``[[edges]]`` blocks, each key a line and each control point four lines.

Both readers resume: they stop with :data:`~.lex.FULL` where the arrays they fill run out (the caller makes
them larger and calls again from the returned position and counts), with :data:`~.lex.DONE` at the end of
their part, and with :data:`~.lex.BAD` where the text leaves the layout.
"""

from __future__ import annotations

from numba import njit

from .lex import BAD, DONE, FULL, borrowed, match, number, string

__all__ = ["nodes", "edges"]


@njit(cache=True)
def nodes(b, p, n, name_s, name_e, xy, at, pow10, lits):
    """Lines ``    { name = "N", x = F, y = F },`` from ``p`` to the line ``]`` (``lits``: the line's
    four literals): (count, position, status). Fills the name spans, ``xy`` (values, NaN where not exact)
    and ``at`` (the numbers' positions)."""
    b, name_s, name_e = borrowed(b), borrowed(name_s), borrowed(name_e)
    xy, at, pow10, lits = borrowed(xy), borrowed(at), borrowed(pow10), borrowed(lits)
    while True:
        if p + 1 < b.size and b[p] == 93 and b[p + 1] == 10:
            return n, p + 2, DONE
        if n >= name_s.size:
            return n, p, FULL
        q = match(b, p, lits, 0)
        e = string(b, q)
        x0 = match(b, e, lits, 1)
        xe, x = number(b, x0, pow10)
        y0 = match(b, xe, lits, 2)
        ye, y = number(b, y0, pow10)
        end = match(b, ye, lits, 3)
        if end < 0:
            return n, p, BAD
        name_s[n], name_e[n], xy[n, 0], xy[n, 1], at[n, 0], at[n, 1] = q + 1, e - 1, x, y, x0, y0
        p, n = end, n + 1


@njit(cache=True)
def _keys(b, p, first, lits, pow10):
    """An edge block's keys up to its points: (position of the first point or -1, id, start and end spans,
    forward weight at, backward weight at or -1 for ``one_way = true``)."""
    i = match(b, p, lits, 0 if first else 1)  # "[[edges]]\nid = " (the next after a blank line)
    e0 = string(b, i)
    s1 = match(b, e0, lits, 2)  # "\nstart = "
    e1 = string(b, s1)
    s2 = match(b, e1, lits, 3)  # "\nend = "
    e2 = string(b, s2)
    f = match(b, e2, lits, 4)  # "\nforward_weight = "
    fe = number(b, f, pow10)[0]
    bw = match(b, fe, lits, 5)  # "\nbackward_weight = "
    if bw >= 0:
        q = match(b, number(b, bw, pow10)[0], lits, 6)  # "\npoints = [\n"
    else:
        q = match(b, fe, lits, 7)  # "\none_way = true\npoints = [\n"
    if e0 < 0 or e1 < 0 or e2 < 0 or f < 0:
        q = -1
    return q, i + 1, e0 - 1, s1 + 1, e1 - 1, s2 + 1, e2 - 1, f, bw


@njit(cache=True)
def edges(b, p, n, k, ids, ends, w, w_at, one_way, offsets, pts, pts_at, pow10, lits):
    """``[[edges]]`` blocks from ``p`` to the end of the text, each ``id``, ``start``, ``end``,
    ``forward_weight``, then ``backward_weight`` or ``one_way = true``, then ``points``: (edges, points,
    position, status). ``ids`` (E, 2) and ``ends`` (E, 4) hold spans; ``offsets`` each edge's first point;
    ``w``/``pts`` the numbers (NaN where not exact) and ``w_at``/``pts_at`` their positions."""
    b, ids, ends, w, w_at = borrowed(b), borrowed(ids), borrowed(ends), borrowed(w), borrowed(w_at)
    one_way, offsets, pts, pts_at = borrowed(one_way), borrowed(offsets), borrowed(pts), borrowed(pts_at)
    pow10, lits = borrowed(pow10), borrowed(lits)
    while p < b.size:
        if n + 1 >= ids.shape[0]:
            return n, k, p, FULL
        q, i0, i1, s0, s1, t0, t1, f, bw = _keys(b, p, n == 0, lits, pow10)
        if q < 0:
            return n, k, p, BAD
        k0 = k
        while q + 1 < b.size and not (b[q] == 93 and b[q + 1] == 10):
            if k >= pts.shape[0]:
                return n, k0, p, FULL
            x0 = match(b, q, lits, 8)  # "    [\n        "
            xe, x = number(b, x0, pow10)
            y0 = match(b, xe, lits, 9)  # ",\n        "
            ye, y = number(b, y0, pow10)
            q = match(b, ye, lits, 10)  # ",\n    ],\n"
            if q < 0:
                return n, k0, p, BAD
            pts[k, 0], pts[k, 1], pts_at[k, 0], pts_at[k, 1] = x, y, x0, y0
            k += 1
        if q + 1 >= b.size:
            return n, k0, p, BAD
        ids[n, 0], ids[n, 1], ends[n, 0], ends[n, 1], ends[n, 2], ends[n, 3] = i0, i1, s0, s1, t0, t1
        w_at[n, 0], w[n, 0] = f, number(b, f, pow10)[1]
        w_at[n, 1], one_way[n] = bw, bw < 0
        w[n, 1] = number(b, bw, pow10)[1] if bw >= 0 else 0.0
        offsets[n], offsets[n + 1] = k0, k
        p, n = q + 2, n + 1  # past "]\n"
    return n, k, p, DONE
