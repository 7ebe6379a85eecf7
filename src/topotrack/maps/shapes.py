"""Maps generated from a few numbers, for experiments and tests."""

from __future__ import annotations

import math

from .io import build_map
from .model import TopoMap

__all__ = ["corner_map"]


def corner_map(turn_deg: float, leg_m: float = 1.0) -> TopoMap:
    """Two straight legs of ``leg_m`` meeting at node B with a turn of ``turn_deg`` (left)."""
    a = math.radians(turn_deg)
    bx, by = leg_m, 0.0
    cx, cy = bx + leg_m * math.cos(a), by + leg_m * math.sin(a)

    def line(x0, y0, x1, y1, n=5):
        return [(x0 + (x1 - x0) * k / (n - 1), y0 + (y1 - y0) * k / (n - 1)) for k in range(n)]

    w = leg_m / 0.3  # eq. 3.1-like weight, unused here
    return build_map(
        f"corner-{turn_deg:g}",
        [("A", 0.0, 0.0), ("B", bx, by), ("C", cx, cy)],
        [("T1", "A", "B", w, w, line(0.0, 0.0, bx, by)), ("T2", "B", "C", w, w, line(bx, by, cx, cy))],
    )
