"""Which rotations in place can end on the line: the sensors must tell the outgoing line from the others.

The two sensors, ``lead`` ahead of the axle and ``half_spacing`` either side, see a line of half
width ``w`` over an angle α = atan((w + half_spacing) / lead) either side of it as the robot turns
on the spot (28° for the ASURO profile: sensors 3 cm ahead, a 2 cm line). Two lines of a junction
closer than 2α merge into one dark patch there — the factory's M has lines 27° apart — and no
reading of the two sensors says which is which; nor can a line be told from one that lies
within the rotation's window beyond it. The map says where every line at the node lies, so the
robot knows in advance where closing on the line cannot work, and there it rotates by its
encoders alone, as the thesis' robot does everywhere (``ControllerConfig.close_rotations``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..kinematics import wrap_angle

if TYPE_CHECKING:
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile

__all__ = ["closable_rotations", "line_half_angle"]

#: a node within this distance [m] of a rotation's pose is the node it turns at
_AT_NODE_M = 0.02
#: the lines' directions are taken this far [m] from the node (past its mark)
_PROBE_M = 0.05


def line_half_angle(profile: RobotProfile) -> float:
    """α [rad]: half the angle over which the sensors, turning on the spot, see a line."""
    ls = profile.require("line_sensors")
    return math.atan2(profile.line_width_m / 2 + ls.half_spacing_m, ls.forward_m)


_wrap = wrap_angle


def _lines_at(path: TrackPath, j: int) -> list[float]:
    """Directions [rad] from node ``j`` of every line there other than the path's outgoing one."""
    x, y = path.point_at(float(path.node_s[j]))
    out = []
    if j > 0:  # the line the robot came along, behind it
        bx, by = path.point_at(float(path.node_s[j]) - _PROBE_M)
        out.append(math.atan2(by - y, bx - x))
    chords, first = path.junctions
    for q in range(int(first[j]), int(first[j + 1])):
        cx, cy = chords[q, 2], chords[q, 3]
        out.append(math.atan2(cy - y, cx - x))
    return out


def closable_rotations(plan: TrajectoryPlan, path: TrackPath, profile: RobotProfile, window_rad: float) -> np.ndarray:
    """Per planned segment: a rotation in place whose outgoing line stands clear of every other line
    at its node — by 2α, and by α beyond the window (:func:`line_half_angle`). Rotations away from a
    node, and every other segment, are False."""
    alpha = line_half_angle(profile)
    need = max(2 * alpha, alpha + window_rad)
    nodes_xy = np.array([path.point_at(float(s)) for s in path.node_s]).reshape(-1, 2)
    node_s = np.asarray(path.node_s, dtype=float)
    out = np.zeros(len(plan.segments), dtype=np.bool_)
    along = 0.0  # the plan's length so far [m], close to the path's arc length
    for k, sg in enumerate(plan.segments):
        if sg.kind == "rotate" and len(nodes_xy):
            near = np.hypot(nodes_xy[:, 0] - sg.start_pose[0], nodes_xy[:, 1] - sg.start_pose[1]) <= _AT_NODE_M
            if near.any():
                # of the node's passes (a tour meets the factory's M four times), the one the plan is at
                cand = np.flatnonzero(near)
                j = int(cand[np.argmin(np.abs(node_s[cand] - along))])
                out[k] = all(abs(_wrap(a - sg.end_pose[2])) >= need for a in _lines_at(path, j))
        along += sg.length_m or 0.0
    return out
