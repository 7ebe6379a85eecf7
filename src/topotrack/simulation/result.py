"""The result of a simulated batch: per-robot metrics and (optionally) time series."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..export import write_simulation
from .kernel.layout import REC_NAMES

# Imported inside the functions that use them: the optional extras topotrack[dataframe] (pandas),
# topotrack[sweep] (pyarrow) only where used.

__all__ = ["SimResult"]


@dataclass(frozen=True)
class SimResult:
    """What a batch of N robots did.

    Attributes (arrays of length N unless noted):
        max_error_m: largest |lateral offset| of the axle from the track.
        rms_error_m: eq. 4.1, Δx = sqrt(Σ e_i² / (n (n − 1))) over every step.
        sum_sq_error_m2, n_samples: Σ e_i² and n, to combine eq. 4.1 over several runs.
        left_track: max error above half the line width (the thesis' "left the track").
        outcome: ``"done"``, ``"obstructed"``, ``"lost"``, ``"timeout"`` or ``"stalled"`` (commanded
            to move but not moving, e.g. wheels in the dead band).
        completed: done and within 5 cm of the end of the path.
        time_s, distance_m: time until the run ended, distance the centre travelled.
        goal_distance_m: distance from the final position to the end of the path.
        final_pose, estimated_final_pose: (N, 3) true and dead-reckoned x, y, θ.
        stop_progress_m: progress along the path where the run ended.
        left_at_m, left_at_s: progress and time where the error first exceeded half the line
            width (NaN if it never did).
        turn_error_rad: per robot, the end-heading error [rad] of each rotation in place it ended:
            its true heading less the track's where its sensors were (left positive).
        series: (N, K, len(REC_NAMES)) recorded columns (K = 0 without recording); rows past
            ``n_records[i]`` are unused.
        params: the per-robot inputs (seed, gain, weights, faults) for reporting.
    """

    max_error_m: np.ndarray
    rms_error_m: np.ndarray
    sum_sq_error_m2: np.ndarray
    n_samples: np.ndarray
    left_track: np.ndarray
    outcome: np.ndarray
    completed: np.ndarray
    time_s: np.ndarray
    distance_m: np.ndarray
    goal_distance_m: np.ndarray
    final_pose: np.ndarray
    estimated_final_pose: np.ndarray
    stop_progress_m: np.ndarray
    left_at_m: np.ndarray
    left_at_s: np.ndarray
    series: np.ndarray
    n_records: np.ndarray
    turn_error_rad: list[np.ndarray] = field(default_factory=list)
    params: dict[str, np.ndarray] = field(default_factory=dict)
    wall_s: float = 0.0

    def __len__(self) -> int:
        return len(self.max_error_m)

    def columns(self, i: int = 0) -> dict[str, np.ndarray]:
        """Robot ``i``'s recorded time series by column name (see ``kernel.layout.REC_NAMES``)."""
        n = int(self.n_records[i])
        return {name: self.series[i, :n, k] for k, name in enumerate(REC_NAMES)}

    def to_dataframe(self, i: int | None = None) -> Any:
        """A pandas DataFrame: robot ``i``'s time series, or with ``i=None`` one row of metrics per robot."""
        try:
            import pandas as pd
        except ImportError as err:  # optional dependency
            raise ImportError("to_dataframe needs pandas: pip install pandas") from err
        if i is not None:
            return pd.DataFrame(self.columns(i))
        return pd.DataFrame(self.metrics() | {k: v for k, v in self.params.items()})

    def to_mcap(self, path: Any, m: Any = None, plan: Any = None, metadata: dict[str, Any] | None = None) -> Any:
        """Write every robot's recorded run as an MCAP file for Foxglove (``pip install 'topotrack[mcap]'``),
        over map ``m`` and the ``plan`` driven when given. Returns the path written."""

        return write_simulation(path, self, m, plan, metadata)

    @property
    def eq41_error_m(self) -> np.ndarray:
        """Eq. 4.1 per robot (the field ``rms_error_m`` holds it: its first name, kept): the thesis'
        "quadratic error", a standard error that shrinks as the run grows, not a root mean square."""
        return self.rms_error_m

    def metrics(self) -> dict[str, np.ndarray]:
        """The per-robot metrics as named arrays."""
        return {
            "max_error_m": self.max_error_m,
            "rms_error_m": self.rms_error_m,
            "left_track": self.left_track,
            "outcome": self.outcome,
            "completed": self.completed,
            "time_s": self.time_s,
            "distance_m": self.distance_m,
            "goal_distance_m": self.goal_distance_m,
            "left_at_m": self.left_at_m,
            "left_at_s": self.left_at_s,
        }

    def summary(self, i: int = 0) -> dict[str, Any]:
        """Robot ``i``'s metrics as plain Python values."""
        return {k: (v[i].item() if hasattr(v[i], "item") else v[i]) for k, v in self.metrics().items()}
