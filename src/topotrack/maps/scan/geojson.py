"""The GeoJSON layout :func:`~topotrack.maps.geojson.dumps_geojson` writes: one feature a line, the Point
features first (ids 0, 1, ...), then each edge's forward LineString feature, followed by its backward
one over the reversed points where the edge is two-way, with the ids, costs and weights the writer
gives them (so that reading them as Nav2 graphs reads them needs no interpretation).

Both readers resume as those of :mod:`.toml` do (:data:`~.lex.DONE`, :data:`~.lex.FULL`, :data:`~.lex.BAD`).
"""

from __future__ import annotations

from numba import njit

from .lex import (
    BAD,
    DONE,
    FULL,
    borrowed,
    integer,
    match,
    number,
    number_end,
    same_bytes,
    same_number,
    string,
    value_of,
)

__all__ = ["nodes", "edges"]


@njit(cache=True)
def _line_end(b, p, lits):
    """Past a feature line: ``,\\n`` before another feature, or the collection's close, then the end of the
    text: (position or -1, at the close)."""
    q = match(b, p, lits, 7)
    if q >= 0:
        return q, False
    q = match(b, p, lits, 8)
    if 0 <= q < b.size and b[q] == 10:
        q += 1
    return (q, True) if q == b.size else (-1, False)


@njit(cache=True)
def nodes(b, p, n, name_s, name_e, xy, at, pow10, lits):
    """Point feature lines from ``p``, the n-th with id n, named by ``metadata.name`` or else by its id:
    (count, position, at the close, status); DONE where the next line is not a Point feature."""
    b, name_s, name_e = borrowed(b), borrowed(name_s), borrowed(name_e)
    xy, at, pow10, lits = borrowed(xy), borrowed(at), borrowed(pow10), borrowed(lits)
    x0 = match(b, p, lits, 0)
    while x0 >= 0:
        if n >= name_s.size:
            return n, p, False, FULL
        xe, x = number(b, x0, pow10)
        y0 = match(b, xe, lits, 1)
        ye, y = number(b, y0, pow10)
        i0 = match(b, ye, lits, 2)
        ie, fid = integer(b, i0)
        f = match(b, ie, lits, 3)
        s, e = i0, ie  # no metadata name: the node is named by its id
        t = match(b, f, lits, 4)
        if t < 0:
            m = match(b, f, lits, 5)
            e2 = string(b, m)
            s, e = m + 1, e2 - 1
            t = match(b, e2, lits, 6)
        end, last = _line_end(b, t, lits)
        if end < 0 or fid != n:
            return n, p, False, BAD
        name_s[n], name_e[n], xy[n, 0], xy[n, 1], at[n, 0], at[n, 1] = s, e, x, y, x0, y0
        p, n = end, n + 1
        if last:
            return n, p, True, DONE
        x0 = match(b, p, lits, 0)
    return n, p, False, DONE


@njit(cache=True)
def _edge_line(b, p, k, pts, pts_at, lits, pow10):
    """A LineString feature line, its points written from row ``k``: (end or -1, points end or -1 where
    ``pts`` is full, id, startid, endid, cost at, name start, name end, backward, forward_weight at,
    backward_weight at (-1: null), at the close, forward_weight, backward_weight)."""
    q = match(b, p, lits, 9)
    while q >= 0:
        if k >= pts.shape[0]:
            return -1, -1, 0, 0, 0, 0, 0, 0, False, 0, 0, False, 0.0, 0.0
        x0 = match(b, q, lits, 10)  # "["
        xe, x = number(b, x0, pow10)
        y0 = match(b, xe, lits, 1)
        ye, y = number(b, y0, pow10)
        pts[k, 0], pts[k, 1], pts_at[k, 0], pts_at[k, 1] = x, y, x0, y0
        k += 1
        q = match(b, ye, lits, 11)  # "]"
        nxt = match(b, q, lits, 1)
        if nxt < 0:
            break
        q = nxt
    i0 = match(b, q, lits, 2)
    ie, fid = integer(b, i0)
    a0 = match(b, ie, lits, 12)
    ae, a = integer(b, a0)
    z0 = match(b, ae, lits, 13)
    ze, z = integer(b, z0)
    c0 = match(b, ze, lits, 14)
    m = match(b, number_end(b, c0), lits, 5)  # the cost: the same text as its weight, checked by the caller
    me = string(b, m)
    d, backward = match(b, me, lits, 15), False
    if d < 0:
        d, backward = match(b, me, lits, 16), True
    fw = bw = 0.0  # the values of a way back are its forward feature's, as the caller checks
    fe = number_end(b, d)
    if not backward and fe >= 0:
        fw = value_of(b, d, fe, pow10)
    w0 = match(b, fe, lits, 17)
    we, w_at = match(b, w0, lits, 18), -1  # null: a one-way edge
    if we < 0:
        we, w_at = number_end(b, w0), w0
        if not backward and we >= 0:
            bw = value_of(b, w0, we, pow10)
    end, last = _line_end(b, match(b, we, lits, 19), lits)
    if ie < 0 or ae < 0 or ze < 0:
        end = -1
    return end, k, fid, a, z, c0, m + 1, me - 1, backward, d, w_at, last, fw, bw


@njit(cache=True)
def _way_back(b, j, fid, fid_next, a, z, s, e, c_at, f_at, bw_at, k, k2, names, rows, w_at, offsets, pts_at):
    """The backward feature just read (its points at rows k..k2) is edge ``j``'s way back, all as its
    forward feature said: the next id, the ends swapped, the same name and weights, the cost its backward
    weight, the points reversed."""
    ok = (
        fid == fid_next
        and a == rows[j, 1]
        and z == rows[j, 0]
        and w_at[j, 1] >= 0
        and same_bytes(b, s, e, names[j, 0], names[j, 1])
        and same_number(b, f_at, w_at[j, 0])
        and same_number(b, bw_at, w_at[j, 1])
        and same_number(b, c_at, w_at[j, 1])
        and k2 - k == k - offsets[j]
    )
    for i in range(k2 - k if ok else 0):
        back = k - 1 - i
        if not (
            same_number(b, pts_at[k + i, 0], pts_at[back, 0]) and same_number(b, pts_at[k + i, 1], pts_at[back, 1])
        ):
            return False
    return ok


@njit(cache=True)
def edges(b, p, n_nodes, m, k, fid_next, pending, names, rows, w, w_at, one_way, offsets, pts, pts_at, pow10, lits):
    """Edge feature lines from ``p`` to the close: (edges, points, position, next id, a way back may
    follow, status). ``names`` and ``rows`` (E, 2) hold each edge's name span and its start and end node
    rows, ``w`` its weights (NaN where not exact) and ``w_at`` their positions (-1: none backward),
    ``offsets`` its first point."""
    b, names, rows, w, w_at = borrowed(b), borrowed(names), borrowed(rows), borrowed(w), borrowed(w_at)
    one_way = borrowed(one_way)
    offsets, pts, pts_at = borrowed(offsets), borrowed(pts), borrowed(pts_at)
    pow10, lits = borrowed(pow10), borrowed(lits)
    last = False
    while not last:
        if m + 1 >= names.shape[0]:
            return m, k, p, fid_next, pending, FULL
        end, k2, fid, a, z, c_at, s, e, backward, f_at, bw_at, last, fw, bw = _edge_line(
            b, p, k, pts, pts_at, lits, pow10
        )
        if k2 < 0:
            return m, k, p, fid_next, pending, FULL
        if end < 0:
            return m, k, p, fid_next, pending, BAD
        if backward:
            if not (
                pending
                and _way_back(
                    b, m - 1, fid, fid_next, a, z, s, e, c_at, f_at, bw_at, k, k2, names, rows, w_at, offsets, pts_at
                )
            ):
                return m, k, p, fid_next, pending, BAD
            one_way[m - 1], pending = False, False
        else:
            if fid != fid_next or a >= n_nodes or z >= n_nodes or not same_number(b, c_at, f_at):
                return m, k, p, fid_next, pending, BAD
            names[m, 0], names[m, 1], rows[m, 0], rows[m, 1] = s, e, a, z
            w_at[m, 0], w_at[m, 1], w[m, 0], w[m, 1], one_way[m] = f_at, bw_at, fw, bw, True
            offsets[m], offsets[m + 1] = k, k2
            k, m, pending = k2, m + 1, bw_at >= 0
        fid_next += 1
        p = end
    return m, k, p, fid_next, pending, DONE
