"""The web app's JSON API as plain functions of a request: ``handle(method, path, query, body)`` →
``(status, payload)``. Every request is validated here; errors are ``{"error": "..."}`` with 400 for a
bad request and 404 for an unknown map or path. The HTTP plumbing is :mod:`topotrack.web.server`.

- ``GET /api/maps`` → ``[{"name", "nodes", "edges"}, ...]``
- ``GET /api/maps/<name>`` → the map as its GeoJSON export
- ``GET /api/maps/<name>/track`` → the painted track of every edge, for drawing
- ``GET /api/plan?map=&start=&goal=[&avoid=T5,T9]`` → the ``topotrack plan --json --no-memory`` object
- ``POST /api/run`` ``{"map", "start", "goal", "faults", "mode", "seed", "k_r", "weights", "obstacles",
  "avoid"}`` (``avoid``: the blocked edges, which the route and every re-plan go around)
  → the ``topotrack run --json`` object plus ``trace`` (``t``, ``x``, ``y``, ``theta``,
  ``lateral_error_m``, ``state``, every 50 ms of simulated time) and ``events``
- ``POST /api/fleet`` ``{"map", "robots", "minutes", "traffic", "nu", "seed", "faults"}`` → the
  ``topotrack fleet --json`` object plus ``replay`` (every robot's ``x``, ``y`` and ``state`` every
  0.5 s of the shift; at most 8 robots and 30 minutes: a page waits for it)
- ``POST /api/validate`` ``{"name", "text"}`` → ``{"problems": [{"severity", "item", "message"}], "ok"}``
"""

from __future__ import annotations

import json
import threading
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any
from urllib.parse import unquote

from ..errors import MapWarning, TopotrackError, shown
from ..execution.weights import SchemaWeights
from ..fleet.jobs import generate_jobs
from ..fleet.options import JOBS_PER_ROBOT_HOUR, FleetOptions
from ..fleet.traffic import POLICIES
from ..maps.io import builtin_maps, check_map_text, load_map
from ..missions import MissionOptions
from ..missions.options import option_problem
from ..planning.routes import plan_route
from ..robot import load_profile
from ..simulation.params import FAULTS, MODES

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["MapRegistry", "handle", "loads_strict", "MAX_BODY_BYTES", "MAX_JSON_DEPTH"]

#: The largest request body accepted [bytes] (a map file dropped on the page).
MAX_BODY_BYTES = 5_000_000
#: The deepest nesting of lists and objects a request body may have (the API's bodies need 3).
MAX_JSON_DEPTH = 32
#: Trace sampling of /api/run [s] (the page's replay and plot).
TRACE_EVERY_S = 0.05
#: One simulation at a time: the server is threaded, and numba's default threading layer is not
#: safe to enter from two threads at once.
_SIMULATING = threading.Lock()
_RUN_KEYS = ("map", "start", "goal", "faults", "mode", "seed", "k_r", "weights", "obstacles", "avoid")
_FLEET_KEYS = ("map", "robots", "minutes", "traffic", "nu", "seed", "faults")
#: the largest fleet run the page may ask for: robots, minutes of shift
FLEET_MAX = (8, 30.0)


def _unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) != len(pairs):
        seen: set[str] = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))  # type: ignore[func-returns-value]
        raise ValueError(f"key {shown(twice)} given twice")
    return d


def _depth_ok(raw: bytes) -> bool:
    """Whether the nesting of ``raw`` JSON stays within MAX_JSON_DEPTH (brackets outside strings)."""
    depth, in_string, escaped = 0, False, False
    for b in raw:
        if in_string:
            if escaped:
                escaped = False
            elif b == 0x5C:
                escaped = True
            elif b == 0x22:
                in_string = False
        elif b == 0x22:
            in_string = True
        elif b in (0x5B, 0x7B):
            depth += 1
            if depth > MAX_JSON_DEPTH:
                return False
        elif b in (0x5D, 0x7D):
            depth -= 1
    return True


def loads_strict(raw: bytes) -> Any:
    """A request body as JSON, refusing (ValueError) a key given twice in one object, nesting over
    :data:`MAX_JSON_DEPTH`, NaN or Infinity, and integers over 4 300 digits."""
    if len(raw) > 1000 and not _depth_ok(raw):
        raise ValueError(f"nested more than {MAX_JSON_DEPTH} deep")

    def constant(name: str) -> Any:
        raise ValueError(f"{name} is not a JSON number")

    try:
        return json.loads(raw, object_pairs_hook=_unique, parse_constant=constant)
    except RecursionError:
        raise ValueError(f"nested more than {MAX_JSON_DEPTH} deep") from None
    except UnicodeDecodeError:
        raise ValueError("not UTF-8 text") from None


class BadRequest(Exception):
    def __init__(self, message: str, status: int = 400):
        super().__init__(message)
        self.status = status


class MapRegistry:
    """The maps the app offers: the built-in ones and the files given on the command line, by name."""

    def __init__(self, files: list[str | Path] = ()):

        self._maps: dict[str, Any] = {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MapWarning)
            for name in builtin_maps():
                self._maps[name] = load_map(name)
            for f in files:
                m = load_map(f)
                self._maps[self._free_name(m.name, Path(f).name)] = m

    def _free_name(self, name: str, file: str) -> str:
        """The name a file's map is offered under: its own, or — taken by a built-in or another file (Nav2's
        tools name every graph "graph") — with its file's name, then a number."""
        if name not in self._maps:
            return name
        label, k = f"{name} ({file})", 2
        while label in self._maps:
            label, k = f"{name} ({file}) {k}", k + 1
        return label

    def names(self) -> list[str]:
        return list(self._maps)

    def get(self, name: Any):
        if not isinstance(name, str) or name not in self._maps:
            raise BadRequest(f"unknown map {shown(name)}; the maps are {', '.join(map(shown, self._maps))}", 404)
        return self._maps[name]


def _node(m, v: Any, key: str) -> str:
    if not isinstance(v, str) or not v:
        raise BadRequest(f"{key}: a node name is needed")
    if v not in {n.name for n in m.nodes}:
        raise BadRequest(f"{key}: node {shown(v)} is not on map {shown(m.name)}")
    return v


def _plan(reg: MapRegistry, q: dict[str, str]) -> dict[str, Any]:

    m = reg.get(q.get("map"))
    avoid = [a for a in q.get("avoid", "").split(",") if a]
    return plan_route(m, _node(m, q.get("start"), "start"), _node(m, q.get("goal"), "goal"), blocked=avoid).to_dict()


def _run_options(body: dict[str, Any]):

    d = MissionOptions()
    mode = body.get("mode", d.sim.mode)
    if not isinstance(mode, str) or mode not in MODES:  # SimConfig's choices
        raise BadRequest(f"mode: one of {', '.join(MODES)} [got {shown(mode)}]")
    got = {
        "faults": body.get("faults", str(d.faults)),
        "k_r": body.get("k_r", d.k_r),
        "weights": body.get("weights", [d.weights.free.goal, d.weights.free.line]),
    }
    for key, value in got.items():  # the mission options' own rules, as the command line and campaigns apply them
        problem = option_problem(key, value)
        if problem:
            raise BadRequest(f"{key}: {problem} [got {shown(value)}]")
    w = got["weights"]
    return replace(
        d,
        faults=got["faults"],
        k_r=float(got["k_r"]),
        weights=SchemaWeights.free_path(float(w[0]), float(w[1])),
        sim=replace(d.sim, mode=mode, record_every_s=TRACE_EVERY_S),
    )


def _run(reg: MapRegistry, body: Any) -> dict[str, Any]:
    from ..missions import parse_obstacles, run_transport

    if not isinstance(body, dict):
        raise BadRequest("a JSON object is needed")
    unknown = [k for k in body if k not in _RUN_KEYS]
    if unknown:
        raise BadRequest(f"unknown key(s) {', '.join(map(shown, unknown[:5]))}; the keys are {', '.join(_RUN_KEYS)}")
    m = reg.get(body.get("map"))
    start, goal = _node(m, body.get("start"), "start"), _node(m, body.get("goal"), "goal")
    seed = _whole(body, "seed", 0, 0, 2**64 - 1)
    obstacles = body.get("obstacles", [])
    if not isinstance(obstacles, list) or not all(isinstance(o, str) for o in obstacles) or len(obstacles) > 50:
        raise BadRequest('obstacles: a list of "EDGE@FRACTION" strings')
    avoid = body.get("avoid", [])
    if not isinstance(avoid, list) or not all(isinstance(a, str) for a in avoid) or len(avoid) > 1000:
        raise BadRequest("avoid: a list of edge ids (the blocked edges) [got " + shown(avoid) + "]")
    for a in avoid:
        m.edge(a)  # UnknownEdgeError (400) with close names
    opts, obstacle_s = _run_options(body), parse_obstacles(m, obstacles)
    with _SIMULATING:
        (r,) = run_transport(m, start, goal, seeds=[seed], obstacles=obstacle_s, options=opts, avoid=avoid)
    from ..export.frames import joined_columns

    t, c = joined_columns(r.legs)
    trace = (
        {
            "t": t.tolist(),
            "x": c["x_m"].tolist(),
            "y": c["y_m"].tolist(),
            "theta": c["theta_rad"].tolist(),
            "lateral_error_m": c["lateral_error_m"].tolist(),
            "state": c["state"].astype(int).tolist(),
        }
        if len(t)
        else {k: [] for k in ("t", "x", "y", "theta", "lateral_error_m", "state")}
    )

    prof = load_profile()
    ls = prof.require("line_sensors")
    robot = {
        "name": prof.name,
        "wheel_base_m": prof.wheel_base_m,
        "sensor_lead_m": ls.forward_m,
        "sensor_half_spacing_m": ls.half_spacing_m,
        "line_half_width_m": prof.line_width_m / 2,
        "body_radius_m": prof.require("body").radius_m,
    }
    return r.to_dict() | {"trace": trace, "events": r.events, "robot": robot}


def _whole(body: dict[str, Any], key: str, default: int, lo: int, hi: int) -> int:
    v = body.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise BadRequest(f"{key}: a whole number from {lo} to {hi} [got {shown(v)}]")
    return v


def _fleet(reg: MapRegistry, body: Any) -> dict[str, Any]:
    from ..fleet.runner import run_fleet

    if not isinstance(body, dict):
        raise BadRequest("a JSON object is needed")
    unknown = [k for k in body if k not in _FLEET_KEYS]
    if unknown:
        raise BadRequest(f"unknown key(s) {', '.join(map(shown, unknown[:5]))}; the keys are {', '.join(_FLEET_KEYS)}")
    m = reg.get(body.get("map"))
    robots = _whole(body, "robots", 4, 1, FLEET_MAX[0])
    seed = _whole(body, "seed", 0, 0, 2**63 - 1)
    minutes = body.get("minutes", 10)
    if isinstance(minutes, bool) or not isinstance(minutes, (int, float)) or not 0 < minutes <= FLEET_MAX[1]:
        raise BadRequest(f"minutes: a length of shift in (0, {FLEET_MAX[1]:g}] [got {shown(minutes)}]")
    choices = {"traffic": ("reservations", POLICIES), "nu": ("on", ("on", "off")), "faults": ("light", tuple(FAULTS))}
    got = {}
    for key, (default, allowed) in choices.items():
        got[key] = body.get(key, default)
        if got[key] not in allowed:
            raise BadRequest(f"{key}: one of {', '.join(allowed)} [got {shown(got[key])}]")
    o = FleetOptions(
        robots=robots,
        hours=minutes / 60.0,
        seed=seed,
        traffic=got["traffic"],
        nu=got["nu"] == "on",
        faults=got["faults"],
    )
    jobs = generate_jobs(m, JOBS_PER_ROBOT_HOUR * robots, o.hours, seed)
    with _SIMULATING:
        r = run_fleet(m, o, jobs)

    return r.to_dict() | {"replay": r.replay(0.5), "body_radius_m": load_profile().require("body").radius_m}


def _validate(body: Any) -> dict[str, Any]:

    if not isinstance(body, dict) or not isinstance(body.get("text"), str) or not isinstance(body.get("name"), str):
        raise BadRequest('a JSON object {"name": file name, "text": file contents} is needed')
    problems = check_map_text(body["text"], body["name"])
    return {
        "problems": [{"severity": p.severity, "item": p.item, "message": p.message} for p in problems],
        "ok": not any(p.severity == "error" for p in problems),
    }


def handle(reg: MapRegistry, method: str, path: str, query: dict[str, str], body: Any) -> tuple[int, Any]:
    """Answer one API request; never raises for a bad request."""
    parts = [unquote(p) for p in path.strip("/").split("/")]
    try:
        if method == "GET" and parts == ["api", "maps"]:
            return 200, [
                {"name": n, "nodes": len(reg.get(n).nodes), "edges": len(reg.get(n).edges)} for n in reg.names()
            ]
        if method == "GET" and len(parts) == 3 and parts[:2] == ["api", "maps"]:
            from ..maps.geojson import map_to_geojson

            return 200, map_to_geojson(reg.get(parts[2]))
        if method == "GET" and len(parts) == 4 and parts[:2] == ["api", "maps"] and parts[3] == "track":
            from ..maps.track import track_network

            m = reg.get(parts[2])
            tracks = track_network(m)
            return 200, {"edges": {e.id: tracks[e.id].sample(0.05).round(4).tolist() for e in m.edges}}
        if method == "GET" and parts == ["api", "plan"]:
            return 200, _plan(reg, query)
        if method == "POST" and parts == ["api", "run"]:
            return 200, _run(reg, body)
        if method == "POST" and parts == ["api", "fleet"]:
            return 200, _fleet(reg, body)
        if method == "POST" and parts == ["api", "validate"]:
            return 200, _validate(body)
        if parts and parts[0] == "api":
            return 404, {"error": f"no API at {method} {path}"}
        return 404, {"error": f"no page at {path}"}
    except BadRequest as err:
        return err.status, {"error": str(err)}
    except (TopotrackError, ValueError, TypeError, RecursionError) as err:
        # a request the checks above let through is still a bad request, answered, never a dropped connection
        return 400, {"error": str(err)[:2000] or type(err).__name__}
