"""Contacts between robots: every time two robots' outlines touch, from their recorded tracks.

Each robot's track is its recorded pose while it drove and its pose while it stood (waiting,
parked): (t, x, y) samples on the shift's clock. The tracks are read on one time grid; two
robots touch while their axles are closer than the sum of their outline radii (the profile's
``[body]``), and each time they come into touch is one **collision** (a contact that lasts is
counted once). Nothing is hidden: a run without traffic control drives robots through each other
(the kernel does not push one robot off another) and every meeting is counted.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Contact", "contacts"]

#: the time grid the tracks are compared on [s]: 3 cm of relative travel at two robots' top speeds
GRID_S = 0.05
_CHUNK = 200_000  # grid points compared at once (memory: chunk × robots × 16 bytes)


@dataclass(frozen=True)
class Contact:
    """Robots ``a`` and ``b`` came into touch at ``t_s`` [s], their axles' midpoint at ``x_m``, ``y_m``."""

    t_s: float
    a: int
    b: int
    x_m: float
    y_m: float

    def to_dict(self) -> dict:
        return {
            "t_s": round(self.t_s, 3),
            "robots": [self.a, self.b],
            "x_m": round(self.x_m, 4),
            "y_m": round(self.y_m, 4),
        }


def contacts(tracks: Sequence[np.ndarray], radii_m: Sequence[float], end_s: float) -> list[Contact]:
    """The contacts among robots whose ``tracks`` are (n, ≥ 3) arrays of (t [s], x, y [m], …) with t rising
    (a robot stands still before its first sample and after its last), over [0, ``end_s``].

    >>> a = np.array([[0.0, 0.0, 0.0], [10.0, 1.0, 0.0]])      # drives along x
    >>> b = np.array([[0.0, 1.0, 0.0], [10.0, 0.0, 0.0]])      # the other way, head-on
    >>> [(round(c.t_s, 1), c.a, c.b) for c in contacts([a, b], [0.08, 0.08], 10.0)]
    [(4.2, 0, 1)]
    """
    k = len(tracks)
    out: list[Contact] = []
    if k < 2:
        return out
    reach = np.add.outer(np.asarray(radii_m, float), np.asarray(radii_m, float))
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    touching = np.zeros(len(pairs), dtype=bool)
    grid_all = np.arange(0.0, end_s + GRID_S / 2, GRID_S)
    for lo in range(0, len(grid_all), _CHUNK):
        grid = grid_all[lo : lo + _CHUNK]
        xs = np.array([np.interp(grid, tr[:, 0], tr[:, 1]) for tr in tracks])
        ys = np.array([np.interp(grid, tr[:, 0], tr[:, 2]) for tr in tracks])
        for p, (i, j) in enumerate(pairs):
            near = np.hypot(xs[i] - xs[j], ys[i] - ys[j]) < reach[i, j]
            was = np.concatenate([[touching[p]], near[:-1]])
            for q in np.flatnonzero(near & ~was):
                out.append(
                    Contact(float(grid[q]), i, j, float((xs[i, q] + xs[j, q]) / 2), float((ys[i, q] + ys[j, q]) / 2))
                )
            touching[p] = near[-1]
    return sorted(out, key=lambda c: (c.t_s, c.a, c.b))
