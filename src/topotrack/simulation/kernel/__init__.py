"""The compiled batch kernel: numba functions over floats in SI units, one module per component.

=================  =====================================================================
``rng``            per-robot random streams (splitmix64; normals by the ziggurat)
``geometry``       the driven track as a polyline; where a point lies along it
``motion``         the exact arc of a step (eq. 2.6–2.13)
``line_sensors``   the phototransistors' readings of the line and the node marks
``bumpers``        the front bump switches
``perception``     line offset ΔS (Table 4.1), state free / obstructed / lost, node marks
``schemas``        follow-goal, follow-line (eq. 3.15–3.16), weighted sum (eq. 3.17–3.19)
``motor``          the PMDC motor and gearbox, integrated exactly
``speed_control``  the PI wheel-speed loops on encoder speed
``faults``         wheel noise, bias, slip, a stuck wheel (section 4.6)
``odometry``       encoder ticks, travelled distance (eq. 3.14), dead reckoning
``recording``      the recorded time series
``actuation``      the wheels (kinematic or dynamic) and faults, the arc, the encoders
``start``          a run's parameters and scene by name, its robots at rest
``step``           the time loop: one call per phase, a batch up to a step
``state``          a robot's state by name: the phases' named tuples and its record between calls
``plant``          the robot without its controller, for the firmware in the loop
``layout``         the parameter and result records, by field name
=================  =====================================================================

Importing this package points numba's on-disk cache at a directory keyed by a hash of these
sources (:mod:`topotrack.numba_cache`), so an edit to any module recompiles every function that calls it.
"""

from pathlib import Path

from ...numba_cache import keyed_cache

with keyed_cache(Path(__file__).parent) as CACHE_DIR:
    from . import (
        actuation,
        bumpers,
        faults,
        geometry,
        line_sensors,
        motion,
        motor,
        odometry,
        perception,
        plant,
        recording,
        rng,
        schemas,
        speed_control,
        start,
        state,
        step,
    )
    from .geometry import FOLD, STRAIGHT, TURN_AHEAD, locate, path_geometry, segment_flags
    from .line_sensors import coverage_table
    from .rng import mix_seeds, standard_normals
    from .step import run_batch

__all__ = [
    "run_batch",
    "coverage_table",
    "path_geometry",
    "segment_flags",
    "locate",
    "mix_seeds",
    "standard_normals",
    "TURN_AHEAD",
    "STRAIGHT",
    "FOLD",
    "CACHE_DIR",
    "bumpers",
    "faults",
    "geometry",
    "line_sensors",
    "motion",
    "motor",
    "odometry",
    "perception",
    "plant",
    "recording",
    "rng",
    "schemas",
    "speed_control",
    "start",
    "state",
    "step",
    "actuation",
]
