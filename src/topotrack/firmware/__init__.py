"""The real ASURO: firmware generated from a plan, built for its ATmega8, run on a simulated chip.

- :mod:`.tables` — the plan and the controller's parameters in the integers the chip holds, and the
  plan as quantised (the reference the firmware is checked against);
- :mod:`.sources`, :mod:`.project` — the generated C, the project folder, the avr-gcc build and its
  flash and RAM use;
- :mod:`.host` — the same controller built for the host and stepped from Python (ctypes), to check
  it against the simulator's;
- :mod:`.hil` — the built firmware on a simulated ATmega8 (libsimavr) in the loop with the robot model;
- :mod:`.sensor_check` — the firmware that reports the sensors over the IR link, and the reading of its log.

The C sources are package data (``data/firmware``): ``tt_controller.c`` (the controller, for both
builds), ``asuro.c`` (the hardware layer, shaped like AsuroLib's API), ``main.c``, ``sensor_check.c``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..missions import MISSION_SIM
from ..planning.routes import plan_route
from .project import build, write_project
from .tables import FirmwarePlan, firmware_plan

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..missions.options import MissionOptions
    from ..robot import RobotProfile

__all__ = ["FIRMWARE_SIM", "FirmwarePlan", "firmware_plan", "generate", "build", "write_project"]

#: How the firmware drives, where it differs from the missions' :data:`~topotrack.missions.MISSION_SIM`:
#: the dynamic robot (the real one), rotations in place by the encoders (the thesis), no slow approach
#: and no lost-line search (the thesis' lost-line stop). Each of the three is an option of the
#: firmware (about 0.4 KB of flash each); without them the 7 KB hold a 350-segment plan (factory
#: B → K on dense points) with room to spare.
FIRMWARE_SIM = replace(MISSION_SIM, mode="dynamic").with_controller(
    close_rotations=False, approach_speed_m_s=None, recovery=False
)


def generate(
    m: TopoMap,
    start: str,
    goal: str,
    options: MissionOptions,
    profile: RobotProfile,
    out: Path,
    manifest: dict[str, Any] | None = None,
    force: bool = False,
) -> FirmwarePlan:
    """Plan START → GOAL on ``m`` (the shortest route, as ``topotrack run`` without the route memory)
    and write the firmware project that drives it into ``out`` (``force``: over files that are not ours)."""

    fp = firmware_plan(m, plan_route(m, start, goal, tie_break=options.tie_break), options, profile)
    write_project(
        fp,
        out,
        (manifest or {})
        | {
            "map": m.name,
            "start": start,
            "goal": goal,
            "route": list(fp.route.nodes),
            "segments": len(fp.plan.segments),
        },
        force=force,
    )
    return fp
