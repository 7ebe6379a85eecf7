"""The compiled twin of :mod:`topotrack.planning.dijkstra`: the same functions, compiled by numba.

``register_jitable`` lets numba compile the engine's helpers where :func:`route` and :func:`tree`
call them, so the compiled twin is the interpreted engine's own source, not a copy. The one
difference is storage: ``_filled`` gives numpy arrays here, lists when interpreted.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.extending import overload, register_jitable

from . import dijkstra as _engine

__all__ = ["route", "tree"]


@overload(_engine._filled)
def _filled_array(n, value):
    return lambda n, value: np.full(n, value)


for _helper in (
    _engine._less,
    _engine._swap,
    _engine._push,
    _engine._pop,
    _engine._scan_pop,
    _engine._improves,
    _engine.dijkstra,
):
    register_jitable(_helper)
route = njit(cache=True)(_engine.route)
tree = njit(cache=True)(_engine.tree)
