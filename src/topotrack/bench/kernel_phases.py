"""What a step of the kernel costs, phase by phase: ``topotrack bench``'s table of ns per phase.

Robots of the bench's batch (the straight track, kinematic mode, odometry schedule, light faults) are
advanced 1 s into their run; then, on one thread, they are stepped on by the time loop's own step
(``kernel.step``), and each phase is called over and over on their states, each call's inputs
made to wait for the previous call's result (they are the state's plus 0 × that result). A step's
phases wait for each other in the same way — the sensors see where the last step left the robot,
the controller what they saw, the wheels what it commanded — so a phase's time here is what it adds
to a step, and the phases' times add up to about the step's.
"""

from __future__ import annotations

import math
import time

from numba import njit

from ..maps import load_map
from ..maps.track import TrackPath
from ..planning.routes import plan_route
from ..planning.trajectory import plan_trajectory
from ..planning.waypoints import route_waypoints
from ..simulation import SimConfig
from ..simulation.engine import World
from ..simulation.kernel import state
from ..simulation.kernel.actuation import act
from ..simulation.kernel.start import Logs, params, scene, variant
from ..simulation.kernel.step import _step, control, perceive, score

__all__ = ["PHASES", "phase_costs"]

#: the whole step and its phases, in the loop's order
PHASES = ("step", "perceive", "control", "act", "score")


# Not cached on disk: these loops inline the kernel's phases, and numba's cache checks only this
# file (numba issue 1833), so a cached copy would go on timing the kernel as it was.
@njit(forceinline=True)
def _nudged(rb, eps):
    """``rb`` with ``eps`` added to its pose, the axle's place, the readings and the wheel travels."""
    p, q, s, w = rb.pose, rb.place, rb.senses, rb.wheels
    return state.Robot(
        state.Pose(p.x_m + eps, p.y_m + eps, p.theta_rad + eps, p.cos_theta, p.sin_theta),
        rb.est,
        state.Place(
            q.k_axle,
            q.progress_m + eps,
            q.error_m + eps,
            q.k_sensors,
            q.sensor_error_m + eps,
            q.next_mark,
            q.junction,
            q.next_obstacle,
        ),
        state.Senses(
            s.stream,
            s.read_left + eps,
            s.read_right + eps,
            s.floor,
            s.off_line_steps,
            s.on_mark,
            s.was_mark,
            s.switches,
            s.state,
        ),
        state.Wheels(
            w.enc_left_m + eps,
            w.enc_right_m + eps,
            w.tick_left,
            w.tick_right,
            w.still_left,
            w.still_right,
            w.noise_hold,
            w.noise_left_m_s,
            w.noise_right_m_s,
            w.cmd_left_m_s + eps,
            w.cmd_right_m_s + eps,
            w.ground_left_m_s,
            w.ground_right_m_s,
            w.distance_m,
        ),
        rb.drive,
        rb.ctl,
        rb.run,
    )


@njit(nogil=True)
def _phase_loop(which, sp, rp, path, plan, tables, st, logs, steps):
    """Every robot ``steps`` steps on from its state ``st`` (``which`` 0), or phase ``which`` (1 … 4,
    ``PHASES``) called ``steps`` times on its state, one call after another; returns what the last
    calls computed, so that none is left out."""
    obstacles, ds_values, cov_table, parts = tables
    hists, out, rec, turns = logs
    acc = 0.0
    for i in range(rp.shape[0]):
        pr = params(sp[0], rp[i], parts)
        sc = scene(path, plan, obstacles[i], ds_values, cov_table)
        lg = Logs(out[i], rec[i], turns[i], hists[i])
        rb = state.load(st[i])
        for _ in range(steps):
            if which == 0:
                rb = _step(pr, sc, lg, rb)
                continue
            rb_x = _nudged(rb, 0.0 * acc)
            if which == 1:
                acc = perceive(pr, sc, rb_x.pose, rb_x.place, rb_x.senses)[1].read_left
            elif which == 2:
                acc = control(pr, sc, lg, rb_x)[1]
            elif which == 3:
                acc = act(pr, sc, lg, rb_x, (rb.ctl.delta_s_m, (0.8, 0.2))).pose.x_m
            else:
                acc = score(pr, sc, rb_x.pose, rb_x.place, rb_x.run)[0].error_m
        acc += rb.pose.x_m
    return acc


def phase_costs(n: int = 1000, steps: int = 500, repeat: int = 5) -> dict[str, float]:
    """ns per robot-step of the step and of each phase (``PHASES``; the best of ``repeat`` timings of ``n``
    robots ``steps`` steps on)."""

    m = load_map("straight")
    r = plan_route(m, "S", "E")
    plan = plan_trajectory(route_waypoints(m, r, precision="high"), start_heading=math.pi / 2)
    world = World(
        plan,
        TrackPath.from_route(m, r),
        seeds=range(n),
        faults="light",
        config=SimConfig(mode="kinematic", schedule="odometry", record_every_s=None),
    )
    world.advance(1.0)
    p, w = world._p, world
    args = (
        p.sp,
        p.rp,
        p.path,
        p.plan,
        (w._obstacles, p.ds_table, p.cov_table, variant(p.sp)),
        w._st.copy(),
        (w._hists.copy(), w._out.copy(), w._rec, w._turns.copy()),
    )
    best = {}
    for which in range(len(PHASES)):
        _phase_loop(which, *args[:5], args[5].copy(), args[6], 1)
        t = math.inf
        for _ in range(repeat):
            st = args[5].copy()
            t0 = time.perf_counter()
            _phase_loop(which, *args[:5], st, args[6], steps)
            t = min(t, time.perf_counter() - t0)
        best[which] = t / (steps * n) * 1e9
    return {name: best[k] for k, name in enumerate(PHASES)}
