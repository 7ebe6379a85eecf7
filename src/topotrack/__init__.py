"""topotrack — plan and simulate line-following differential-drive robots on topological maps.

The names a user needs are here, loaded on first use (``import topotrack`` stays light: the compiled
simulator and its numba load only when a simulation is asked for)::

    import topotrack as tt

    m = tt.load_map("factory")
    route = tt.plan_route(m, "B", "K")               # Dijkstra over the directed weights
    runs = tt.run_transport(m, "B", "K", seeds=range(4), options=tt.MissionOptions(faults="light"))
    print(route.nodes, [r.outcome for r in runs], max(r.max_error_m for r in runs))

``examples/01_…`` to ``04_…`` go further (a tour, a batch of gains, a World advanced in windows).
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("topotrack")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

#: name → the module that defines it (one home each; imported on first use)
_EXPORTS = {
    "load_map": "maps.io",
    "save_map": "maps.io",
    "build_map": "maps.io",
    "TopoMap": "maps.model",
    "TrackPath": "maps.track",
    "plan_route": "planning.routes",
    "start_heading": "planning.routes",
    "plan_via": "planning.multistop",
    "route_waypoints": "planning.waypoints",
    "plan_trajectory": "planning.trajectory",
    "TrajectoryParams": "planning.trajectory",
    "simulate": "simulation.engine",
    "World": "simulation.engine",
    "SimConfig": "simulation.params",
    "ControllerConfig": "execution.controller",
    "FaultModel": "simulation.params",
    "MissionOptions": "missions.options",
    "run_transport": "missions.transport",
    "run_inspection": "missions.inspection",
    "tour_route": "missions.inspection",
    "load_profile": "robot",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value  # looked up once
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
