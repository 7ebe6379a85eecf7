"""Fleets: K robots on one map for a shift, carrying jobs under a traffic policy (``topotrack fleet``).

>>> from topotrack.fleet import FleetOptions, generate_jobs, run_fleet
>>> from topotrack.maps import load_map
>>> m = load_map("factory")
>>> r = run_fleet(m, FleetOptions(robots=2, hours=0.05, seed=1), generate_jobs(m, 120.0, 0.05, seed=1))
>>> r.to_dict()["collisions"], r.jobs_done > 0
(0, True)

``FleetOptions``, the jobs and the traffic rules load without the simulator; ``run_fleet`` loads it.
"""

from .jobs import Job, generate_jobs, load_jobs
from .options import FleetOptions, FleetResult
from .traffic import POLICIES, Traffic

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["run_fleet", "FleetOptions", "FleetResult", "Job", "load_jobs", "generate_jobs", "POLICIES", "Traffic"]


def __getattr__(name: str):
    if name == "run_fleet":  # the kernel (numba) is imported only when a shift is run
        from .runner import run_fleet

        return run_fleet
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
