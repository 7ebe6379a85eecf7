"""The look every figure of ``topotrack reproduce`` shares: its colours, its saving and its seed bands."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["LIGHT", "SEVERE", "STRAIGHT", "CURVE", "RUN_COLOURS", "save", "band"]

LIGHT, SEVERE = "#1f77b4", "#d62728"
STRAIGHT, CURVE = "#1f77b4", "#d62728"
RUN_COLOURS = ("#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b")


def save(fig: Figure, out: Path, name: str, caption: str) -> tuple[str, str]:
    fig.savefig(out / name, dpi=110)
    return name, caption


def band(ax, x, per: dict[str, Any], metric: str, colour: str, style: str, label: str) -> None:
    keys = [f"{v:g}" for v in x]
    med = np.array([per[k][metric]["mean"] for k in keys])
    lo = np.array([per[k][metric]["p10"] for k in keys])
    hi = np.array([per[k][metric]["p90"] for k in keys])
    ax.plot(x, med, style, color=colour, lw=1.6, marker="o", ms=3, label=label)
    ax.fill_between(x, lo, hi, color=colour, alpha=0.15, lw=0)
