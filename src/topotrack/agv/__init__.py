"""Simulated VDA 5050 vehicles: :class:`~.vehicle.Vehicle` (orders, instant actions, the state it reports;
no network), :mod:`.reports` (the messages it sends) and :mod:`.link` (MQTT, the loop) — ``topotrack agv``."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from ..missions.options import MissionOptions
from ..robot import load_profile
from .vehicle import Vehicle

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = ["Vehicle", "make_vehicles"]


def make_vehicles(
    m: TopoMap,
    homes: list[str],
    *,
    manufacturer: str = "topotrack",
    serial_prefix: str = "asuro-",
    version: str = "2.1",
    mode: str = "kinematic",
    faults: str = "none",
    seed: int = 0,
    profile=None,
) -> list[Vehicle]:
    """One vehicle per home node, serials ``<prefix>1``, ``<prefix>2``, …, driving as the missions do."""
    from ..fleet.driving import Driver

    profile = profile or load_profile()
    options = MissionOptions()
    config = replace(options.sim_config(), mode=mode, record_every_s=None)
    driver = Driver(m, options, profile, config, nu=True)
    return [
        Vehicle(
            m,
            driver,
            h,
            serial=f"{serial_prefix}{k + 1}",
            manufacturer=manufacturer,
            version=version,
            seed=seed + k,
            faults=faults,
        )
        for k, h in enumerate(homes)
    ]
