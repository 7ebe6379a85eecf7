"""The other lines at the nodes a path passes: what the line sensors see at a junction.

A path is the painted track along one route; at a junction the floor has more lines than that
(the factory's M has eight). The robot's sensors see them all, so the simulator draws, around
every node of the path, the first few centimetres of every edge that meets the node other than
the two the path drives there, as short chords, from the edge of the node's mark outwards. At
the path's ends the line stops unless another edge carries it on, and then that edge is one of
these lines.

>>> from topotrack.maps import load_map
>>> from topotrack.maps.track import TrackPath
>>> from topotrack.planning.routes import plan_route
>>> m = load_map("factory")
>>> path = TrackPath.from_route(m, plan_route(m, "C", "M"))
>>> chords, first = path.junctions
>>> path.nodes, [int(first[j + 1] - first[j]) // CHORDS_PER_EDGE for j in range(len(path.nodes))]
(('C', 'M'), [1, 7])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .model import TopoMap

__all__ = ["junction_lines", "JUNCTION_RADIUS_M", "JUNCTION_INNER_M", "CHORDS_PER_EDGE"]

#: how far from a node [m] its other lines are drawn: beyond the sensors' reach while the robot
#: turns there (3 cm ahead of the axle) and while it crosses the junction
JUNCTION_RADIUS_M = 0.08
#: the lines begin this far [m] from the node: inside, the node's grey mark covers them (thesis 3.2;
#: the profiles' marks are 4 cm wide), so the mark stays visible at a junction
JUNCTION_INNER_M = 0.02
#: chords per drawn piece of edge: one, 6 cm long — a track curving at radius R departs from its
#: chord by L²/(8R), 0.15 mm for the factory's 3 m curves, against a 20 mm line; and the sensors
#: check every chord of a junction at every step near it
CHORDS_PER_EDGE = 1


def junction_lines(
    topomap: TopoMap, net: Any, nodes: Sequence[str], driven: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Chords (x0, y0, x1, y1) [m] of the lines beside a path at each of its ``nodes``, and where each
    node's chords start (``first[j]`` … ``first[j + 1]``; ``len(nodes) + 1`` entries). ``driven``
    are the path's edge ids in order (``driven[j]`` from ``nodes[j]`` to ``nodes[j + 1]``), ``net``
    the map's :class:`~topotrack.maps.track.TrackNetwork`."""
    chords: list[np.ndarray] = []
    first = [0]
    for j, name in enumerate(nodes):
        own = set(driven[max(j - 1, 0) : j + 1])
        for e in topomap.edges:
            if e.id in own or name not in (e.start, e.end):
                continue
            tr = net[e.id]
            reach = min(JUNCTION_RADIUS_M, tr.length_m)
            if reach <= JUNCTION_INNER_M:
                continue
            s = np.linspace(JUNCTION_INNER_M, reach, CHORDS_PER_EDGE + 1)
            # from the end (or ends: a loop) of the edge that meets the node
            for at in [s] * (e.start == name) + [tr.length_m - s] * (e.end == name):
                pts = np.array([tr.point_at(float(v)) for v in at])
                chords.append(np.column_stack([pts[:-1], pts[1:]]))
        first.append(sum(len(c) for c in chords))
    out = np.concatenate(chords) if chords else np.zeros((0, 4))
    return np.ascontiguousarray(out, dtype=float), np.asarray(first, dtype=np.int64)
