"""The one-arc trajectory planner — the thesis' plan sequencer (section 3.4, annex F.2, annex G).

From the pose (x, y, θ) to the next waypoint B the robot drives the one circular arc that is
tangent to its heading and passes through B. With φ the angle from the heading to the chord
AB (left positive) and c = |AB|:

- turn γ = 2φ, signed radius R = c / (2 sin φ) (eq. 3.4–3.6), centre-path length |γR|;
- travel Δd = |γR| (eq. 3.9), or, when |R| < l/2, the outer wheel's |γ|(|R| + l/2) (eq. 3.10 —
  printed with a signed R, which would make tight right turns shorter than left ones);
- speed V_m = 0.2|R| + 0.05 m/s limited to 0.05…0.30 m/s (eq. 3.11; straight: the maximum),
  Δt = Δd / V_m, ω = γ/Δt, V_R = ω(R + l/2), V_L = ω(R − l/2) (eq. 3.12–3.13);
- no wheel faster than the robot's maximum: both wheels are scaled down together (the arc is
  kept, the segment takes longer);
- φ = 0 is an exact straight line (V_L = V_R, ``radius_m = None``).

The arc is admissible while |φ| ≤ 45° (the thesis' limit, Fig. 3.15); beyond it the robot first
rotates in place (R = 0) to face B and then drives straight. Waypoints marked ``rotate``
(see :mod:`topotrack.planning.waypoints`) get the same rotation on arrival; an optional final
heading is reached by a last rotation. The heading after a segment is θ + γ.

>>> plan = plan_trajectory([(0.0, 0.0), (1.0, 1.0)], start_heading=0.0)
>>> s = plan.segments[0]
>>> s.kind, round(s.radius_m, 12), round(s.turn_rad, 12), round(s.v_left, 4), round(s.v_right, 4)
('arc', 1.0, 1.570796326795, 0.2375, 0.2625)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..kinematics import diff_drive_step, integrate_wheel_speeds, wrap_angle
from ..robot import load_profile

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

if TYPE_CHECKING:
    from ..robot import RobotProfile
    from .waypoints import Waypoints

__all__ = ["SPEED_LAWS", "TrajectoryParams", "Segment", "TrajectoryPlan", "plan_trajectory"]

Pose = tuple[float, float, float]
_STRAIGHT_PHI = 1e-12  # |φ| below this is a straight line (miss at B ≤ c·1e-12)


_wrap = wrap_angle


@dataclass(frozen=True)
class TrajectoryParams:
    """Speed law and limits of the planner (SI units; defaults are the thesis' eq. 3.11).

    Attributes:
        speed_gain_per_s: k in V_m = k|R| + V_0 [1/s].
        speed_offset_m_s: V_0 [m/s].
        min_speed_m_s, max_speed_m_s: V_m is limited to this range [m/s]; ``max_speed_m_s``
            ``None`` takes the robot's maximum.
        rotation_speed_m_s: wheel speed of a rotation in place [m/s] (eq. 3.11 at R = 0).
        max_phi_deg: largest admissible angle φ between heading and chord [deg].
    """

    speed_gain_per_s: float = 0.2
    speed_offset_m_s: float = 0.05
    min_speed_m_s: float = 0.05
    max_speed_m_s: float | None = None
    rotation_speed_m_s: float = 0.05
    max_phi_deg: float = 45.0

    def __post_init__(self) -> None:
        for name in ("speed_gain_per_s", "speed_offset_m_s", "min_speed_m_s", "rotation_speed_m_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"TrajectoryParams.{name} must be a non-negative number [got {v!r}]")
        if not 0 < self.max_phi_deg <= 90:
            raise ValueError(f"TrajectoryParams.max_phi_deg must be in (0, 90] [got {self.max_phi_deg!r}]")
        if self.rotation_speed_m_s <= 0:
            raise ValueError("TrajectoryParams.rotation_speed_m_s must be positive")

    @classmethod
    def for_speed_law(cls, name: str, **overrides: float) -> TrajectoryParams:
        """The parameters of one of :data:`SPEED_LAWS` (``"text"``: the defaults), with ``overrides``.

        >>> TrajectoryParams.for_speed_law("code").speed_gain_per_s
        0.3
        """
        if name not in SPEED_LAWS:
            raise ValueError(f"unknown speed law {name!r}; choose one of {', '.join(SPEED_LAWS)}")
        return cls(**(SPEED_LAWS[name] | overrides))


#: The thesis' two speed laws V_m = k|R| + V_0: eq. 3.11 of the text (the defaults), and annex
#: F.2's code, ``Vn = 0.3*abs(R) + 1e-2`` capped at 0.3 m/s and no other floor, so a rotation in
#: place (R = 0) turns its wheels at 0.01 m/s.
SPEED_LAWS: dict[str, dict[str, float]] = {
    "text": {},
    "code": {"speed_gain_per_s": 0.3, "speed_offset_m_s": 0.01, "min_speed_m_s": 0.01, "rotation_speed_m_s": 0.01},
}


@dataclass(frozen=True)
class Segment:
    """One piece of constant wheel speeds.

    Attributes:
        kind: ``"arc"``, ``"straight"`` or ``"rotate"`` (in place).
        start_pose, end_pose: (x [m], y [m], θ [rad]); θ is not wrapped, so turns add up.
        radius_m: signed radius R [m] (left positive); ``None`` for a straight, 0 for a rotation.
        turn_rad: γ [rad].
        length_m: length of the path of the robot's centre [m] (0 for a rotation).
        travel_m: the distance Δd the duration is computed from (eq. 3.9/3.10) [m].
        duration_s: Δt [s].
        v_left, v_right: wheel speeds [m/s].
        waypoint: index of the waypoint this segment drives to (or rotates at).
    """

    kind: str
    start_pose: Pose
    end_pose: Pose
    radius_m: float | None
    turn_rad: float
    length_m: float
    travel_m: float
    duration_s: float
    v_left: float
    v_right: float
    waypoint: int


@dataclass(frozen=True)
class TrajectoryPlan:
    """The segments planned for a list of waypoints, with totals."""

    segments: tuple[Segment, ...]
    waypoints: np.ndarray
    start_pose: Pose
    wheel_base_m: float
    params: TrajectoryParams = field(default_factory=TrajectoryParams)
    #: what the simulator builds from the plan on first use (its kernel columns), never part of its value
    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    @property
    def length_m(self) -> float:
        return float(sum(s.length_m for s in self.segments))

    @property
    def duration_s(self) -> float:
        return float(sum(s.duration_s for s in self.segments))

    def arrays(self) -> dict[str, np.ndarray]:
        """Segment columns as arrays: ``v_left``, ``v_right``, ``duration_s``, ``t_start_s``, ``wheel_travel_m``."""
        vl = np.array([s.v_left for s in self.segments], dtype=float)
        vr = np.array([s.v_right for s in self.segments], dtype=float)
        dur = np.array([s.duration_s for s in self.segments], dtype=float)
        return {
            "v_left": vl,
            "v_right": vr,
            "duration_s": dur,
            "t_start_s": np.concatenate([[0.0], np.cumsum(dur)[:-1]]) if len(dur) else dur,
            "wheel_travel_m": (np.abs(vl) + np.abs(vr)) * dur,
        }

    def integrate(self) -> np.ndarray:
        """Poses at the end of every segment by exact integration of its wheel speeds, (n + 1, 3)."""
        a = self.arrays()
        return integrate_wheel_speeds(self.start_pose, a["v_left"], a["v_right"], a["duration_s"], self.wheel_base_m)

    def sample(self, dt_s: float = 0.05) -> np.ndarray:
        """The planned path of the robot's centre every ``dt_s`` [s], shape (n, 3): x, y, θ."""

        out = [self.start_pose]
        for s in self.segments:
            n = max(1, int(math.ceil(s.duration_s / dt_s)))
            x, y, th = s.start_pose
            h = s.duration_s / n
            for _ in range(n):
                x, y, th = diff_drive_step(x, y, th, s.v_left, s.v_right, h, self.wheel_base_m)
                out.append((x, y, th))
        return np.array(out)

    def to_dict(self) -> dict:
        """The ``topotrack trajectory --json`` object."""
        return {
            "wheel_base_m": self.wheel_base_m,
            "start_pose": list(self.start_pose),
            "waypoints": self.waypoints.tolist(),
            "segments": [
                {
                    "v_left": s.v_left,
                    "v_right": s.v_right,
                    "duration_s": s.duration_s,
                    "radius_m": s.radius_m,
                    "end_pose": list(s.end_pose),
                    "kind": s.kind,
                }
                for s in self.segments
            ],
            "length_m": self.length_m,
            "duration_s": self.duration_s,
        }


class _Planner:
    def __init__(self, wheel_base: float, max_wheel: float, params: TrajectoryParams):
        self.l = wheel_base
        self.v_max = params.max_speed_m_s if params.max_speed_m_s is not None else max_wheel
        self.max_wheel = max_wheel
        self.p = params

    def _finish(self, kind, pose, end, radius, gamma, length, travel, v_m, wl, wr, k) -> Segment:
        # wl, wr: wheel speeds per unit of V_m; scale so that the faster wheel stays within the maximum
        vl, vr = wl * v_m, wr * v_m
        peak = max(abs(vl), abs(vr))
        if peak > self.max_wheel:
            scale = self.max_wheel / peak
            vl, vr, v_m = vl * scale, vr * scale, v_m * scale
        return Segment(kind, pose, end, radius, gamma, length, travel, travel / v_m, vl, vr, k)

    def rotate(self, pose: Pose, gamma: float, k: int) -> Segment:
        x, y, th = pose
        travel = abs(gamma) * self.l / 2
        s = 1.0 if gamma > 0 else -1.0
        return self._finish(
            "rotate", pose, (x, y, th + gamma), 0.0, gamma, 0.0, travel, self.p.rotation_speed_m_s, -s, s, k
        )

    def to_point(self, pose: Pose, b: tuple[float, float], k: int) -> list[Segment]:
        x, y, th = pose
        dx, dy = b[0] - x, b[1] - y
        c = math.hypot(dx, dy)
        phi = _wrap(math.atan2(dy, dx) - th)
        out: list[Segment] = []
        if abs(phi) > math.radians(self.p.max_phi_deg):
            rot = self.rotate(pose, phi, k)
            out.append(rot)
            pose, phi = rot.end_pose, 0.0
            x, y, th = pose
        if abs(phi) < _STRAIGHT_PHI:
            v_m = min(self.v_max, self.max_wheel)
            out.append(self._finish("straight", pose, (b[0], b[1], th), None, 0.0, c, c, v_m, 1.0, 1.0, k))
            return out
        gamma = 2.0 * phi
        radius = c / (2.0 * math.sin(phi))
        length = abs(gamma * radius)
        travel = abs(gamma) * (abs(radius) + self.l / 2) if abs(radius) < self.l / 2 else length
        v_m = min(
            max(self.p.speed_gain_per_s * abs(radius) + self.p.speed_offset_m_s, self.p.min_speed_m_s), self.v_max
        )
        # ω = γ/Δt = γ·V_m/Δd; V_R = ω(R + l/2), V_L = ω(R − l/2)
        w_per_v = gamma / travel
        out.append(
            self._finish(
                "arc",
                pose,
                (b[0], b[1], th + gamma),
                radius,
                gamma,
                length,
                travel,
                v_m,
                w_per_v * (radius - self.l / 2),
                w_per_v * (radius + self.l / 2),
                k,
            )
        )
        return out


def plan_trajectory(
    waypoints: Waypoints | Sequence[Sequence[float]] | np.ndarray,
    *,
    start_heading: float | None = None,
    final_heading: float | None = None,
    profile: RobotProfile | None = None,
    params: TrajectoryParams | None = None,
) -> TrajectoryPlan:
    """Plan one arc per waypoint (see the module docstring).

    Parameters:
        waypoints: a :class:`~topotrack.planning.waypoints.Waypoints` (its ``rotate`` marks are
            honoured) or an (n, 2) sequence of points [m]; the robot starts on the first.
        start_heading: initial heading θ [rad]; default: facing the second waypoint.
        final_heading: heading to turn to in place at the last waypoint [rad], if given.
        profile: the robot (wheel base, maximum wheel speed); default ``asuro``.
        params: speed law and limits.

    Raises:
        ValueError: fewer than one waypoint, or a non-finite coordinate or heading.
    """
    from .waypoints import Waypoints

    if profile is None:
        profile = load_profile()
    params = params or TrajectoryParams()
    if isinstance(waypoints, Waypoints):
        pts, rotate = np.asarray(waypoints.xy, dtype=float), waypoints.rotate
    else:
        pts = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        rotate = (False,) * len(pts)
    if len(pts) == 0:
        raise ValueError("plan_trajectory needs at least one waypoint")
    if not np.all(np.isfinite(pts)):
        raise ValueError("waypoints must be finite [m]")
    for name, h in (("start_heading", start_heading), ("final_heading", final_heading)):
        if h is not None and not math.isfinite(h):
            raise ValueError(f"{name} must be finite [rad] [got {h!r}]")
    planner = _Planner(profile.wheel_base_m, profile.max_speed_m_s, params)
    if start_heading is None:
        nxt = next((p for p in pts[1:] if (p != pts[0]).any()), None)
        start_heading = 0.0 if nxt is None else math.atan2(nxt[1] - pts[0][1], nxt[0] - pts[0][0])
    pose: Pose = (float(pts[0][0]), float(pts[0][1]), float(start_heading))
    segments: list[Segment] = []
    for k in range(1, len(pts)):
        b = (float(pts[k][0]), float(pts[k][1]))
        if b == pose[:2]:
            continue  # a repeated waypoint: nothing to drive
        if rotate[k - 1]:
            phi = _wrap(math.atan2(b[1] - pose[1], b[0] - pose[0]) - pose[2])
            if phi != 0.0:
                seg = planner.rotate(pose, phi, k - 1)
                segments.append(seg)
                pose = seg.end_pose
        for seg in planner.to_point(pose, b, k):
            segments.append(seg)
            pose = seg.end_pose
    if final_heading is not None:
        turn = _wrap(final_heading - pose[2])
        if turn != 0.0:
            segments.append(planner.rotate(pose, turn, len(pts) - 1))
    start = (float(pts[0][0]), float(pts[0][1]), float(start_heading))
    return TrajectoryPlan(tuple(segments), pts.copy(), start, profile.wheel_base_m, params)
