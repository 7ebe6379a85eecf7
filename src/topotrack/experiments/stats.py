"""Statistics over seeds and the way numbers are written in the report."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["summary_stats", "mm", "spread_mm", "pct", "ranges"]


def summary_stats(v: Sequence[float] | np.ndarray) -> dict[str, float]:
    a = np.asarray(v, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {
            "mean": math.nan,
            "std": math.nan,
            "p10": math.nan,
            "median": math.nan,
            "p90": math.nan,
            "min": math.nan,
            "max": math.nan,
            "n": 0,
        }
    return {
        "mean": float(a.mean()),
        "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
        "p10": float(np.percentile(a, 10)),
        "median": float(np.median(a)),
        "p90": float(np.percentile(a, 90)),
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def mm(x: float) -> str:
    return f"{x * 1000:.1f} mm" if math.isfinite(x) else "n/a"


def spread_mm(s: dict[str, float]) -> str:
    """'median 4.1 mm (p10–p90 3.0–5.2)'."""
    if not s["n"]:
        return "n/a"
    if s["n"] == 1 or s["p10"] == s["p90"]:
        return mm(s["median"])
    return f"{s['median'] * 1000:.1f} mm (p10–p90 {s['p10'] * 1000:.1f}–{s['p90'] * 1000:.1f})"


def pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def ranges(values: list[float]) -> str:
    """[3, 4, 5, 8] → '3–5, 8' (integer runs)."""
    vs = sorted(values)
    parts, start = [], 0
    for k in range(1, len(vs) + 1):
        if k == len(vs) or vs[k] != vs[k - 1] + 1:
            parts.append(f"{vs[start]:g}" if k - 1 == start else f"{vs[start]:g}–{vs[k - 1]:g}")
            start = k
    return ", ".join(parts)
