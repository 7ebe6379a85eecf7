"""A world of robots advanced in windows: bit for bit the run made in one call, its state, its obstacles."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topotrack.errors import SimulationError
from topotrack.maps import load_map
from topotrack.maps.track import TrackPath
from topotrack.missions import MISSION_SIM
from topotrack.planning.routes import plan_route, start_heading
from topotrack.planning.trajectory import plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.simulation import FaultModel, SimConfig, simulate
from topotrack.simulation.engine import World


def _factory(start: str = "B", goal: str = "K"):
    m = load_map("factory")
    r = plan_route(m, start, goal)
    return plan_trajectory(
        route_waypoints(m, r, precision="dense"), start_heading=start_heading(m, r)
    ), TrackPath.from_route(m, r)


#: the batches cut into windows: both modes and schedules, faults, an obstacle, recovery, a time limit
#: that ends some runs by timeout; recordings of every step in one of them
CASES = {
    "kinematic-time": dict(
        config=SimConfig(record_every_s=0.01, max_time_s=8.0),
        faults=["none", "light", "severe", FaultModel(stuck="left", stuck_after_s=2.0)],
    ),
    "dynamic-odometry": dict(
        config=dataclasses.replace(MISSION_SIM, mode="dynamic", record_every_s=0.001, max_time_s=6.0),
        faults=["light", "severe", FaultModel(slip_left=0.05, bias_left_m_s=0.003), "none"],
        obstacles_s=[1.2],
    ),
}


def _kw(name: str) -> dict:
    return dict(seeds=[3, 4, 5, 6], **CASES[name])


def _same(a, b) -> None:
    """Every field of two ``SimResult``s equal, bit for bit (NaN where NaN), the wall time aside."""
    for f in dataclasses.fields(a):
        if f.name == "wall_s":
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "params":
            assert x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x), f.name
        elif f.name == "turn_error_rad":
            assert len(x) == len(y) and all(np.array_equal(p, q, equal_nan=True) for p, q in zip(x, y)), f.name
        else:
            x, y = np.asarray(x), np.asarray(y)
            assert x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f.name


@pytest.fixture(scope="module")
def factory():
    return _factory()


@pytest.fixture(scope="module")
def straight():
    m = load_map("straight")
    r = plan_route(m, "S", "E")
    return plan_trajectory(route_waypoints(m, r), start_heading=math.pi / 2), TrackPath.from_route(m, r)


@pytest.fixture(scope="module")
def whole(factory):
    return {name: simulate(*factory, **_kw(name)) for name in CASES}


@pytest.mark.parametrize("name", list(CASES))
def test_windows_of_one_step_give_the_run_of_one_call(factory, whole, name):
    w = World(*factory, **_kw(name))
    dt = CASES[name]["config"].dt_s
    k = 0
    while not w.done:
        k += 1
        w.advance(k * dt)
    assert k > 3000  # (one call per step: every step starts from the stored state)
    _same(w.result(), whole[name])


@pytest.mark.parametrize("name", list(CASES))
def test_windows_of_37_ms_give_the_run_of_one_call(factory, whole, name):
    w = World(*factory, **_kw(name))
    while not w.done:
        w.advance(w.t_s + 0.037)
    _same(w.result(), whole[name])


@settings(max_examples=6, deadline=None)
@given(cuts=st.lists(st.floats(0.0, 10.0, allow_nan=False), min_size=1, max_size=12))
def test_windows_of_any_sizes_give_the_run_of_one_call(factory, whole, cuts):
    name = "dynamic-odometry"
    w = World(*factory, **_kw(name))
    for t in sorted(cuts):
        w.advance(t)
    w.advance(math.inf)
    _same(w.result(), whole[name])


def test_the_state_between_windows(straight):
    w = World(*straight, seeds=[1, 2])
    assert w.t_s == 0.0 and not w.done
    s = w.advance(1.0).state
    assert s["t_s"].tolist() == pytest.approx([1.0, 1.0]) and w.t_s == pytest.approx(1.0)
    assert s["outcome"].tolist() == ["running", "running"] and s["state"].tolist() == ["free", "free"]
    assert (s["progress_m"] > 0.2).all() and (np.abs(s["lateral_error_m"]) < 0.01).all()
    assert np.hypot(s["x_m"] - s["x_est_m"], s["y_m"] - s["y_est_m"]).max() < 0.02
    w.advance(math.inf)
    done = w.state
    assert done["outcome"].tolist() == ["done", "done"] and w.done
    assert done["t_s"].tolist() == w.result().time_s.tolist()


def test_an_obstacle_set_between_windows_stops_only_the_robots_it_is_set_for(straight):
    plan, path = straight
    w = World(plan, path, seeds=[1, 2])
    s = w.advance(2.0).state
    ahead = float(s["progress_m"][0]) + 0.3
    w.set_obstacles([ahead], robots=0)
    res = w.advance(math.inf).result()
    assert res.outcome.tolist() == ["obstructed", "done"]
    assert res.stop_progress_m[0] == pytest.approx(ahead - 0.02 - 0.06, abs=0.003)
    # set before the first window: the run simulate makes with those obstacles
    w = World(plan, path, seeds=[1, 2])
    w.set_obstacles([ahead])
    _same(w.advance(math.inf).result(), simulate(plan, path, seeds=[1, 2], obstacles_s=[ahead]))
    # and taken away again: the robot drives on
    w = World(plan, path, seeds=[1], obstacles_s=[ahead])
    w.advance(1.0).set_obstacles([])
    assert w.advance(math.inf).result().outcome.tolist() == ["done"]


def test_a_world_refuses_what_it_cannot_do(factory):
    w = World(*factory, seeds=[1, 2], config=SimConfig(max_time_s=2.0))
    w.advance(1.0)
    with pytest.raises(SimulationError, match="still running"):
        w.result()
    for bad in (0.5, math.nan):
        with pytest.raises(SimulationError, match="not before"):
            w.advance(bad)
    with pytest.raises(SimulationError, match="no robot 2"):
        w.set_obstacles([1.0], robots=2)
    with pytest.raises(SimulationError, match="finite"):
        w.set_obstacles([math.nan])
    assert w.t_s == pytest.approx(1.0)  # nothing changed
    assert w.advance(1.0).t_s == pytest.approx(1.0)  # the same time again: nothing to do
    assert w.advance(math.inf).result().outcome.tolist() == ["timeout", "timeout"]


def test_robots_set_down_apart_run_as_they_do_alone(straight):
    """A batch whose robots start at different poses (each set up from its own start record) runs each
    robot as a batch of one does."""
    plan, path = straight
    x, y, th = plan.start_pose
    poses = [(x + 0.003, y, th), (x, y, th + 0.05), (x + 0.003, y, th)]
    both = simulate(plan, path, seeds=[1, 2, 3], start_pose=poses)
    for i, pose in enumerate(poses):
        alone = simulate(plan, path, seeds=[i + 1], start_pose=pose)
        assert np.array_equal(both.final_pose[i], alone.final_pose[0]) and both.time_s[i] == alone.time_s[0]
        assert np.array_equal(both.series[i], alone.series[0])
