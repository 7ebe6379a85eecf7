"""A fleet's shift: K robots on one map, carrying jobs, under a traffic policy, advanced in windows.

Every ``window_s`` the runner (1) releases the jobs due and gives each to the idle robot nearest its
pickup by route cost, (2) looks for cycles of waits and, under ``reservations``, breaks each
(:mod:`.resolve`; first, so that a robot breaking a cycle takes a node just freed before the others
ask), (3) lets every robot standing at a node ask the traffic control for the next stretch of its
route — granted, it starts a World driving that stretch; refused, it waits —, (4) advances every
driving robot's World to the window's end and frees what each has left behind. When the shift is
over the robots' tracks are compared for contacts (:mod:`.contacts`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import FleetError
from ..missions.legs import leg_seed
from ..planning.routes import RouteEdge
from ..robot import load_profile
from . import bodies, resolve
from .bodies import Halt
from .contacts import contacts
from .driving import Driver, StretchPlan, check_homes, spread_homes
from .jobs import Job
from .options import FleetOptions, FleetResult, RobotRecord
from .orders import OrderLog
from .traffic import Stretch, Traffic, junction_zones

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..robot import RobotProfile
    from ..simulation.engine import World

__all__ = ["run_fleet", "FleetRobot"]

#: a stretch ends this close to its last node or the robot has failed [m]
_ARRIVED_M = 0.05
#: recorded poses for the contact check [s]
_RECORD_EVERY_S = 0.05
#: the margin between two robots' outlines the junction zones keep [m]
_CLEARANCE_MARGIN_M = 0.02


@dataclass
class FleetRobot:
    """One robot while the shift runs."""

    index: int
    seed: int
    home: str
    node: str
    pose: tuple[float, float, float]
    record: RobotRecord
    arrival: RouteEdge | None = None
    job: Job | None = None
    stage: str | None = None  # "pickup", "drop", "home", "yield", None (parked)
    target: str | None = None
    route: list = field(default_factory=list)  # RouteEdges left to the target
    route_nodes: list = field(default_factory=list)  # the node at the end of each
    world: World | None = None
    plan: StretchPlan | None = None
    stretch: Stretch | None = None
    edges: list = field(default_factory=list)  # the RouteEdges of the stretch it drives
    t0_s: float = 0.0
    wait_start_s: float | None = None
    wait_node: str | None = None
    delay_until_s: float = 0.0
    next_delay_s: float = math.inf
    legs: int = 0
    halt: Halt | None = None  # stopped on an edge by a bump switch
    after_back: Halt | None = None  # backing off to the node behind after a bump
    partial: tuple[str, float] | None = None  # driving the rest of an edge: the node it is driven from, offset [m]
    obstacles: list = field(default_factory=list)  # the others on its line, as its World has them
    track: list = field(default_factory=list)  # (n, 3) arrays: t [s], x, y [m]

    @property
    def in_service(self) -> bool:
        return self.record.outcome == "ok"

    @property
    def stopped(self) -> bool:
        return self.world is None and self.in_service


class Fleet:
    """The state of one shift (see the module docstring); :meth:`run` drives it to the end."""

    def __init__(self, m: TopoMap, options: FleetOptions, jobs: Sequence[Job], profile: RobotProfile) -> None:
        self.m, self.o, self.profile = m, options, profile
        body = profile.require("body")
        self.radius_m = body.radius_m
        cfg = replace(options.driving.sim_config(), mode=options.mode, record_every_s=_RECORD_EVERY_S)
        self.driver = Driver(m, options.driving, profile, cfg, options.nu)
        zones = (
            junction_zones(m, 2 * body.radius_m + _CLEARANCE_MARGIN_M) if options.traffic == "reservations" else None
        )
        self.traffic = Traffic(m, options.traffic, zones)
        self.jobs = sorted(jobs, key=lambda j: j.release_s)
        self.pending: list[Job] = []
        self.released = 0
        self.result = FleetResult(m.name, options, 0, 0)
        self.active_cycles: dict[tuple[int, ...], float] = {}  # cycle standing → since [s]
        self.robots = self._place()
        self.orders: OrderLog | None = None  # the grants as VDA 5050 orders, when asked for
        self.kernel_s = self.traffic_s = self.setup_s = 0.0
        self._held: dict[str, int] = {}

    def _place(self) -> list[FleetRobot]:
        o = self.o
        homes = check_homes(self.m, o.homes, o.robots) if o.homes else spread_homes(self.m, o.robots)
        robots = []
        for i, h in enumerate(homes):
            n = self.m.node(h)
            edges = self.m.edges_at(h)
            if not edges:
                raise FleetError(f"home {h!r} has no line to leave by")
            # placed as if it had come in by its first line: every plan then starts from an arrival
            arrival = RouteEdge(edges[0].id, edges[0].end != h)
            heading = self.driver.arrival_heading(arrival)
            seed = int(np.random.SeedSequence([o.seed, 0xF1EE7, i]).generate_state(1, dtype=np.uint64)[0])
            r = FleetRobot(i, seed, h, h, (n.x, n.y, heading), RobotRecord(i, h), arrival=arrival)
            r.track.append(np.array([[0.0, n.x, n.y, heading]]))
            if o.delays_per_h > 0:
                r.next_delay_s = float(self._delay_rng(i).exponential(3600.0 / o.delays_per_h))
            self.traffic.occupy(i, h)
            robots.append(r)
        self._delay_rngs = {i: self._delay_rng(i) for i in range(len(robots))}
        return robots

    def _delay_rng(self, i: int) -> np.random.Generator:
        return np.random.default_rng(np.random.SeedSequence([self.o.seed, 0xDE1A, i]))

    # -- jobs ------------------------------------------------------------------------------------

    def dispatch(self, t: float) -> None:
        while self.jobs and self.jobs[0].release_s <= t:
            self.pending.append(self.jobs.pop(0))
            self.released += 1
        while self.pending:
            idle = [r for r in self.robots if r.stopped and r.job is None and r.halt is None]  # not one on an edge
            if not idle:
                return
            job = self.pending[0]
            best = min(idle, key=lambda r: (self.driver.cost(r.node, job.pickup), r.index))
            if math.isinf(self.driver.cost(best.node, job.pickup)) or math.isinf(
                self.driver.cost(job.pickup, job.drop)
            ):
                self.pending.pop(0)
                self.result.jobs_undeliverable += 1
                continue
            self.pending.pop(0)
            best.job = job
            self.go(best, "pickup", job.pickup)

    def go(self, r: FleetRobot, stage: str | None, target: str | None, blocked: Sequence[str] = ()) -> bool:
        """Send ``r`` to ``target`` (its route planned now); ``False`` when no route leads there."""
        r.stage, r.target = stage, target
        r.route, r.route_nodes = [], []
        if self.orders is not None:
            self.orders.end_trip(r.index)
        if target is None or target == r.node:
            return True
        found = self.driver.route(r.node, target, blocked)
        if found is None:
            return False
        r.route, r.route_nodes = found
        return True

    def arrived(self, r: FleetRobot) -> None:
        """``r`` stands at its target: the job's next step."""
        if r.stage == "pickup":
            self.go(r, "drop", r.job.drop)
        elif r.stage == "drop":
            r.record.jobs_done += 1
            self.result.jobs_done += 1
            r.job = None
            self.go(r, "home", r.home)
        else:
            self.go(r, None, None)

    # -- standing robots ---------------------------------------------------------------------------

    def ask(self, r: FleetRobot, t: float) -> None:
        """A robot standing at a node: arrived, delayed, granted a stretch, or waiting (on an edge
        after a bump: :func:`.bodies.on_halt`)."""
        if r.halt is not None:
            bodies.on_halt(self, r, t)
            return
        if r.target is not None and r.target == r.node:
            self.arrived(r)
        elif r.target is not None and not r.route:  # it stepped out of the way: on to its target from here
            self.go(r, r.stage, r.target)
        if not r.route:
            self._end_wait(r, t)
            return
        if t < r.delay_until_s:
            return
        if t >= r.next_delay_s:  # a delay falls due at the robot's next stop
            lo, hi = self.o.delay_s
            r.delay_until_s = t + float(self._delay_rngs[r.index].uniform(lo, hi))
            r.next_delay_s = r.delay_until_s + float(
                self._delay_rngs[r.index].exponential(3600.0 / self.o.delays_per_h)
            )
            r.record.delays += 1
            return
        edges, nodes = r.route, r.route_nodes
        if r.job is None:  # on its way home or aside: a node at a time (past junctions), to be sent on at any
            cut = next((i for i, n in enumerate(nodes) if not self.traffic.junction[n]), len(nodes) - 1)
            edges, nodes = edges[: cut + 1], nodes[: cut + 1]
        k = self.traffic.request(r.index, edges, nodes)
        if k == 0:
            if r.wait_start_s is None or r.wait_node != self.traffic.waits.get(r.index):
                self._end_wait(r, t)
                r.wait_start_s, r.wait_node = t, self.traffic.waits.get(r.index)
            return
        self._end_wait(r, t)
        self.start(r, k, t)

    def _end_wait(self, r: FleetRobot, t: float) -> None:
        if r.wait_start_s is not None:
            d = t - r.wait_start_s
            if d > 0:
                self.result.waits.append((r.index, r.node, r.wait_node, r.wait_start_s, d))
                r.record.wait_s += d
            r.wait_start_s = r.wait_node = None

    def start(self, r: FleetRobot, k: int, t: float) -> None:
        edges = r.route[:k]
        if self.orders is not None:
            self.orders.grant(
                r.index, t, r.node, edges, r.route_nodes[:k], r.route[k:], r.route_nodes[k:], r.stage or "aside"
            )
        t1 = time.perf_counter()
        sp = self.driver.stretch(r.node, edges, r.arrival)
        r.plan, r.edges = sp, list(edges)
        r.stretch = Stretch(tuple([r.node, *r.route_nodes[:k]]), tuple(e.id for e in edges), sp.node_s)
        r.world = self.driver.world(sp, self.leg_seed(r), r.pose, self.o.faults_of(r.index))
        r.obstacles = []
        self.setup_s += time.perf_counter() - t1
        r.t0_s = t
        r.legs += 1
        r.route, r.route_nodes = r.route[k:], r.route_nodes[k:]

    @staticmethod
    def leg_seed(r: FleetRobot) -> int:
        """The random stream's seed of ``r``'s next World."""
        return leg_seed(r.seed, r.legs)

    # -- driving robots ----------------------------------------------------------------------------

    def drive(self, r: FleetRobot, until_s: float) -> None:
        """Advance ``r``'s World to ``until_s`` on the shift's clock; free what it has passed."""
        w = r.world
        t0 = time.perf_counter()
        w.advance(until_s - r.t0_s)
        self.kernel_s += time.perf_counter() - t0
        s_now = float(w.column("progress_m")[0])
        self.traffic.driven(r.index, r.stretch, s_now, r.plan.edge_lengths_m)
        if w.done:
            self._finish(r, w.result(), s_stop_m=s_now, t=until_s)

    def _finish(
        self, r: FleetRobot, res, until_local_s: float = math.inf, s_stop_m: float = 0.0, t: float = 0.0
    ) -> None:
        c = res.columns(0)
        tr = np.column_stack([c["t_s"], c["x_m"], c["y_m"], c["theta_rad"]])
        tr = tr[tr[:, 0] <= until_local_s]
        end = np.array([[min(float(res.time_s[0]), until_local_s), *res.final_pose[0]]])
        if math.isfinite(until_local_s):
            end = tr[-1:] if len(tr) else end
            r.record.distance_m += float(np.hypot(*np.diff(tr[:, 1:], axis=0).T).sum()) if len(tr) > 1 else 0.0
        else:
            r.record.distance_m += float(res.distance_m[0])
        start = np.array([[0.0, *r.pose]])
        piece = np.concatenate([start, tr, end])
        piece[:, 0] += r.t0_s
        r.track.append(piece[np.concatenate([[True], np.diff(piece[:, 0]) > 0])])
        r.world = None
        if math.isfinite(until_local_s):
            return
        r.pose = tuple(float(v) for v in res.final_pose[0])  # type: ignore[assignment]
        outcome = str(res.outcome[0])
        if outcome == "obstructed":  # only robots stand on a fleet's lines: one is in the way
            bodies.halted(self, r, s_stop_m, t)
            return
        if outcome != "done" or float(res.goal_distance_m[0]) > _ARRIVED_M:
            r.record.outcome = outcome if outcome != "done" else "off goal"
            return  # out of service where it stopped: it keeps what it holds (it stands there)
        r.node, r.arrival, r.partial = r.stretch.nodes[-1], r.edges[-1], None
        if r.after_back is not None:  # backed off after a bump: on from here, around that edge
            self.traffic.release_all(r.index, keep=[r.node])
            blocked = r.after_back.edge.id
            r.after_back = None
            self.go(r, r.stage, r.target, blocked=[blocked])

    @staticmethod
    def state_of(r: FleetRobot, t: float) -> int:
        """``r``'s state in the window starting at ``t`` (an index of ``ROBOT_STATES``)."""
        if not r.in_service:
            return 4
        if r.world is not None:
            return 1
        if r.halt is not None:
            return 5
        if t < r.delay_until_s:
            return 3
        return 2 if r.wait_start_s is not None else 0

    # -- the shift ---------------------------------------------------------------------------------

    def run(self, progress: Callable[[float], None] | None = None) -> FleetResult:
        t_wall = time.perf_counter()
        end_s = self.o.hours * 3600.0
        dt = self.o.window_s
        steps = int(math.ceil(end_s / dt - 1e-9))
        states = self.result.states = np.zeros((steps, len(self.robots)), dtype=np.int8)
        for k in range(steps):
            t = k * dt
            t1 = time.perf_counter()
            self.dispatch(t)
            resolve.cycles(self, t)  # first: a robot breaking a cycle takes what was freed before others ask
            for r in self.robots:
                if r.stopped:
                    self.ask(r, t)
            states[k] = [self.state_of(r, t) for r in self.robots]
            if self.traffic.holder != self._held:
                self._held = dict(self.traffic.holder)
                self.result.holds.append((t, self._held))
            self.traffic_s += time.perf_counter() - t1
            until = min(end_s, (k + 1) * dt)
            bodies.set_obstacles(self)
            for r in self.robots:
                if r.world is not None:
                    self.drive(r, until)
            if progress is not None and k % 400 == 0:
                progress(k / steps)
        self._close(end_s)
        self.result.wall_s = time.perf_counter() - t_wall
        return self.result

    def _close(self, end_s: float) -> None:
        res = self.result
        for r in self.robots:
            self._end_wait(r, end_s)
            if r.world is not None:
                w = r.world
                w.advance(math.inf)
                self._finish(r, w.result(), end_s - r.t0_s)
            last = r.track[-1][-1]
            r.track.append(np.array([[end_s, *last[1:]]]))
        res.tracks = [_merged(r.track) for r in self.robots]
        t0 = time.perf_counter()
        res.collisions = contacts(res.tracks, [self.radius_m] * len(self.robots), end_s)
        res.events += [
            (c.t_s, "WARNING", f"collision: robots {c.a} and {c.b} touch at ({c.x_m:.2f}, {c.y_m:.2f})")
            for c in res.collisions
        ]
        res.events.sort(key=lambda e: e[0])
        res.contacts_s = time.perf_counter() - t0
        res.per_robot = [r.record for r in self.robots]
        res.jobs_released = self.released
        for since in self.active_cycles.values():
            if end_s - since > self.o.max_wait_s:
                res.deadlocks_unresolved += 1
            else:
                res.deadlocks_open_at_end += 1
        res.kernel_s, res.setup_s = self.kernel_s, self.setup_s
        res.traffic_s = self.traffic_s - self.setup_s  # the stretches planned while asking are set-up


def _merged(pieces: list[np.ndarray]) -> np.ndarray:
    tr = np.concatenate(pieces)
    keep = np.concatenate([[True], np.diff(tr[:, 0]) > 0])
    return tr[keep]


def run_fleet(
    m: TopoMap,
    options: FleetOptions,
    jobs: Sequence[Job],
    profile: RobotProfile | None = None,
    progress: Callable[[float], None] | None = None,
    orders: OrderLog | None = None,
) -> FleetResult:
    """Run a shift of ``options.robots`` robots on ``m`` carrying ``jobs`` (:mod:`.jobs`) under
    ``options.traffic``; returns the :class:`~.options.FleetResult`. ``orders``: every grant of the traffic
    control is also recorded there as a VDA 5050 order or update (:mod:`.orders`)."""
    fleet = Fleet(m, options, jobs, profile or load_profile())
    fleet.orders = orders
    return fleet.run(progress)
