"""Every setting reaches the kernel, and every field of the kernel's records is written and read.

A new ``SimConfig``, ``FaultModel`` or robot profile field that the packing forgets would be a setting
that silently does nothing; a record field nobody writes is a zero the kernel reads as a value; one nobody reads is
dead weight that still has to be kept in order. (Issue #26, item 3: this is its check; the single
declaration it asks for is still to come.)
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from topotrack.execution.calibration import default_calibration
from topotrack.execution.controller import ControllerConfig
from topotrack.execution.weights import SchemaWeights
from topotrack.robot import load_profile
from topotrack.simulation import packing
from topotrack.simulation.kernel import layout
from topotrack.simulation.params import FaultModel, SimConfig

_CHOICES = {
    "mode": layout.MODES,
    "schedule": layout.SCHEDULES,
    "offset_source": layout.OFFSET_SOURCES,
    "line_law": layout.LINE_LAWS,
    "stuck": ("none", "left", "right"),
}
_KERNEL = Path(layout.__file__).parent


def _other(obj, name: str):
    """A valid value of field ``name`` of ``obj`` other than its own."""
    value = getattr(obj, name)
    if name in _CHOICES:
        options = _CHOICES[name]
        return options[(options.index(value) + 1) % len(options)]
    if isinstance(value, bool):
        return not value
    if name == "dt_s":
        return 0.002
    if value is None:
        return 0.37
    return value * 1.7 + 0.013


def _records(cfg: SimConfig, fault: FaultModel) -> tuple[np.ndarray, np.ndarray]:
    profile = load_profile()
    sp = packing.shared_record(profile, cfg, 10.0, default_calibration())
    rp = packing.robot_records(np.zeros((1, 3)), np.array([10.0]), [SchemaWeights()], [fault], cfg)
    return sp, rp


def _differs(a: np.ndarray, b: np.ndarray) -> list[str]:
    return [n for n in a.dtype.names if not np.array_equal(a[n], b[n], equal_nan=True)]


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(SimConfig) if f.name != "controller"])
def test_every_sim_config_field_reaches_the_kernel_records(field):
    base = SimConfig()
    changed = dataclasses.replace(base, **{field: _other(base, field)})
    (sp0, rp0), (sp1, rp1) = _records(base, FaultModel()), _records(changed, FaultModel())
    assert _differs(sp0, sp1) + _differs(rp0, rp1), f"SimConfig.{field} changes nothing the kernel reads"


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(ControllerConfig)])
def test_every_controller_field_reaches_the_kernel_records(field):
    base = SimConfig()
    changed = base.with_controller(**{field: _other(base.controller, field)})
    (sp0, rp0), (sp1, rp1) = _records(base, FaultModel()), _records(changed, FaultModel())
    assert _differs(sp0, sp1) + _differs(rp0, rp1), f"ControllerConfig.{field} changes nothing the kernel reads"


def test_a_sim_config_is_its_own_settings_and_the_controllers():
    """The controller's settings are declared once, in ControllerConfig; SimConfig holds them as one field."""
    sim = {f.name for f in dataclasses.fields(SimConfig)}
    ctl = {f.name for f in dataclasses.fields(ControllerConfig)}
    assert "controller" in sim and not sim & ctl


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(FaultModel)])
def test_every_fault_model_field_reaches_the_robot_record(field):
    base = FaultModel(stuck_after_s=1.0)
    changed = dataclasses.replace(base, **{field: _other(base, field)})
    cfg = SimConfig()
    assert _differs(_records(cfg, base)[1], _records(cfg, changed)[1]), f"FaultModel.{field} reaches no record"


def _reader_sources() -> str:
    """The kernel's modules, and the two that read the shared record in Python: the set-up (``prepare``) and
    the firmware tables take the line calibration's degree and ΔM range from it to build the ΔS table (the
    kernel itself only reads the table)."""
    import topotrack.firmware.tables as tables
    import topotrack.simulation.prepare as prepare

    paths = [p for p in sorted(_KERNEL.glob("*.py")) if p.name not in ("layout.py", "state.py")]
    return "\n".join(p.read_text() for p in [*paths, Path(prepare.__file__), Path(tables.__file__)])


@pytest.mark.parametrize("record", ["SHARED", "ROBOT"])
def test_every_record_field_is_written_by_the_packing_and_read_by_the_kernel(record):
    dtype = getattr(layout, record)
    packed = Path(packing.__file__).read_text()
    kernel = _reader_sources()
    written = set(re.findall(r'\[\s*"(\w+)"\s*\]', packed)) | set(packing._WEIGHT_FIELDS) | set(packing._FAULT_FIELDS)
    written |= set(packing._CONTROLLER_AS_IS)
    written |= {f"motor_{m}" for m in re.findall(r'"(a\d\d|b\d\d)"', packed)}
    read = set(re.findall(r'"(\w+)"', kernel))
    assert not [n for n in dtype.names if n not in written], "written by no packing code"
    assert not [n for n in dtype.names if n not in read], "read by no code"


#: profile fields the simulator does not read, and why
_PROFILE_NOT_SIMULATED = {
    "name": "text",
    "description": "text",
    "source": "text",
    "published": "the printed values, kept for reference",
    "line_calibration": "the ΔM→ΔS fit: it reaches the kernel as the ΔS table (tests of the calibration)",
    "body": "the outline other robots touch: read by the fleet's contacts and junction zones (tests/test_fleet.py)",
}


def _profile_fields(profile, prefix=""):
    for f in dataclasses.fields(profile):
        v = getattr(profile, f.name)
        if dataclasses.is_dataclass(v):
            yield from _profile_fields(v, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", v


def _nudged(profile, dotted: str, factor: float):
    """The profile with field ``dotted`` (``motors.gear_ratio``) changed: a number times ``factor``."""
    head, _, rest = dotted.partition(".")
    if rest:
        return dataclasses.replace(profile, **{head: _nudged(getattr(profile, head), rest, factor)})
    v = getattr(profile, head)
    new = (not v) if isinstance(v, bool) else v + 1 if isinstance(v, int) else v * factor if v else 0.01
    return dataclasses.replace(profile, **{head: new})


def _profile_records(profile) -> tuple[np.ndarray, np.ndarray]:
    cfg = SimConfig(mode="dynamic")
    sp = packing.shared_record(profile, cfg, 10.0, default_calibration())
    return sp, packing.sensor_coverage(profile)[0]


@pytest.mark.parametrize(
    "field", [name for name, _ in _profile_fields(load_profile()) if name.split(".")[0] not in _PROFILE_NOT_SIMULATED]
)
def test_every_robot_profile_field_reaches_the_kernel(field):
    base = load_profile()
    sp0, cov0 = _profile_records(base)
    for factor in (1.05, 2.0):  # (times the kernel counts in steps change only past a rounding)
        sp1, cov1 = _profile_records(_nudged(base, field, factor))
        if _differs(sp0, sp1) or not np.array_equal(cov0, cov1):
            return
    raise AssertionError(f"the profile's {field} changes nothing simulated")
