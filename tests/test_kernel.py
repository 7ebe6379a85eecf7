"""The compiled kernel's numerical shortcuts, each against the exact computation it replaces."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from topotrack.simulation import kernel as K
from topotrack.simulation.engine import seed_states


def test_ziggurat_normals_are_standard_normal_in_the_bulk_and_the_tails():
    x = K.standard_normals(np.uint64(20261214), 2_000_000)
    assert abs(x.mean()) < 5 / math.sqrt(len(x))
    assert abs(x.var() - 1.0) < 5 * math.sqrt(2 / len(x))
    assert stats.kstest(x, "norm").pvalue > 1e-3
    # the rare branches: the wedges (all layers) and the tail past r = 3.654
    for c in (1.0, 2.0, 3.0, K.rng.ZIG_R, 4.0):
        expected = 2 * stats.norm.sf(c) * len(x)
        assert abs((np.abs(x) > c).sum() - expected) < 5 * math.sqrt(expected), c
    # streams from different seeds are independent
    y = K.standard_normals(np.uint64(20261215), 200_000)
    assert abs(np.corrcoef(x[:200_000], y)[0, 1]) < 5 / math.sqrt(200_000)


def test_seed_states_are_distinct_and_bad_seeds_are_refused():
    s = seed_states(range(100_000))
    assert s.dtype == np.uint64 and len(np.unique(s)) == 100_000
    assert seed_states([2**64 - 1]).shape == (1,)
    assert np.array_equal(seed_states(np.arange(5, dtype=np.uint32)), seed_states([0, 1, 2, 3, 4]))
    for bad in ([-1], [1.5], [True], [2**64]):
        with pytest.raises(ValueError, match="seeds must be whole numbers"):
            seed_states(bad)


@settings(max_examples=25, deadline=None)
@given(half_width=st.floats(0.002, 0.03), sigma=st.floats(0.0005, 0.005))
def test_coverage_table_matches_erf(half_width, sigma):
    table, p0, inv_step = K.coverage_table(half_width, 2 * half_width, sigma)
    a = 1 / (sigma * math.sqrt(2))
    for stripe, w in enumerate((half_width, 2 * half_width)):
        for p in np.linspace(-(w + 8 * sigma), w + 8 * sigma, 3001):
            exact = 0.5 * (math.erf((w - p) * a) - math.erf((-w - p) * a))
            assert abs(K.line_sensors.coverage(table, stripe, p0, inv_step, p) - exact) < 2e-9


def test_delta_s_table_is_the_calibration_polynomial_at_every_whole_reading_difference():
    poly = np.array([1e-7, -2e-5, 3e-4, 0.001])
    table = K.perception.delta_s_table(poly, 3, -40.5, 60.0)
    for dm in range(-255, 256):
        assert table[dm + 255] == -K.perception.polyval(poly, 3, min(max(float(dm), -40.5), 60.0))


def test_cosine_and_sine_carried_by_rotation_stay_exact():
    th, c, s = 0.3, math.cos(0.3), math.sin(0.3)
    x = y = 0.0
    rng = np.random.default_rng(0)
    for _ in range(1024):  # the kernel recomputes them every 1024 steps
        vl, vr = rng.uniform(-0.3, 0.3, 2)
        xe, ye, the = K.motion.arc(x, y, th, vl, vr, 0.001, 0.1)
        x, y, th, c, s = K.motion.arc_pose(K.state.Pose(x, y, th, c, s), vl, vr, 0.001, 0.1)
        assert abs(x - xe) < 1e-15 and abs(y - ye) < 1e-15 and th == the
    assert abs(c - math.cos(th)) < 1e-13 and abs(s - math.sin(th)) < 1e-13


class _Path:
    """A polyline and its arc lengths, as a TrackPath has them."""

    def __init__(self, xy):
        self.xy = np.asarray(xy, dtype=float)
        self.s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self.xy, axis=0).T))])


def _polyline():
    """A straight, a 90° corner, a straight, a gentle arc: 2 mm points, as TrackPath makes them."""
    a = [(0.0, y) for y in np.arange(0.0, 0.4, 0.002)]
    b = [(x, 0.4) for x in np.arange(0.0, 0.3, 0.002)]
    th = np.linspace(0, 1.2, 300)
    c = [(0.3 + 0.25 * math.sin(t), 0.4 + 0.25 * (1 - math.cos(t))) for t in th]
    return _Path(a + b + c)


_PATH = _polyline()
_GEO = K.path_geometry(_PATH.xy, _PATH.s)
_FLAGS = K.segment_flags(_PATH.xy)


@settings(max_examples=300, deadline=None)
@given(k=st.integers(0, len(_PATH.s) - 2), dx=st.floats(-0.03, 0.03), dy=st.floats(-0.03, 0.03))
def test_locate_shortcut_on_straights_agrees_with_the_walk(k, dx, dy):
    x, y = _PATH.xy[k, 0] + dx, _PATH.xy[k, 1] + dy
    fast = K.locate(_GEO, _FLAGS, k, x, y, 200, 1.0, 0.0)
    walk = K.locate(_GEO, _FLAGS & np.uint8(K.TURN_AHEAD), k, x, y, 200, 1.0, 0.0)
    assert fast[0] == walk[0]
    assert fast[1] == pytest.approx(walk[1], abs=1e-12)
    assert fast[2] == pytest.approx(walk[2], abs=1e-12)


def test_segment_flags_mark_straights_and_corners():
    flags = _FLAGS
    assert flags[50] & K.STRAIGHT and not flags[50] & K.TURN_AHEAD  # inside the first straight
    assert flags[195] & K.TURN_AHEAD and not flags[195] & K.STRAIGHT  # just before the corner
    assert not flags[450] & K.STRAIGHT  # on the arc


def _fold():
    """A dead end driven out and back: 40 cm in along a gentle arc, and back a few microns to one side
    (as a reversed edge's resampled spline lies beside the first) — 2 mm points, the fold at 200."""
    t = np.arange(0.0, 0.4 + 1e-9, 0.002)
    out = [(x, 0.3 * x * x) for x in t]
    back = [(x, 0.3 * x * x - 2e-5 * (0.4 - x)) for x in t[::-1][1:]]
    return _Path(out + back)


_FOLD = _fold()
_FOLD_GEO = K.path_geometry(_FOLD.xy, _FOLD.s)
_FOLD_FLAGS = K.segment_flags(_FOLD.xy)


@settings(max_examples=200, deadline=None)
@given(
    k=st.integers(160, 240),
    dx=st.floats(-0.004, 0.004),
    dy=st.floats(-0.004, 0.004),
    turn=st.floats(-1.2, 1.2),
    back=st.booleans(),
)
def test_locate_at_a_fold_takes_the_stretch_the_robot_faces(k, dx, dy, turn, back):
    assert _FOLD_FLAGS[k] & K.FOLD and not _FOLD_FLAGS[100] & K.FOLD
    x, y = _FOLD.xy[k, 0] + dx, _FOLD.xy[k, 1] + dy
    j = min(k, 199)
    h = math.atan2(_FOLD.xy[j + 1, 1] - _FOLD.xy[j, 1], _FOLD.xy[j + 1, 0] - _FOLD.xy[j, 0]) + turn
    h += math.pi if back else 0.0
    seg, s, off = K.locate(_FOLD_GEO, _FOLD_FLAGS, k, x, y, 200, math.cos(h), math.sin(h))
    assert (seg >= 200) == back  # facing out: the way in; facing back: the way out, whatever k the walk had
    # the match is as near as the nearest segment of either stretch (they lie microns apart)
    nearest = min(math.sqrt(K.geometry.seg_dist2(_FOLD_GEO, i, x, y)[0]) for i in range(len(_FOLD.s) - 1))
    assert abs(off) <= nearest + 1e-4
