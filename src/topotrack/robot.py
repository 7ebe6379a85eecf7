"""Robot profiles: the physical parameters of a differential-drive robot, from a TOML file.

A profile is data, not code: a user adds a robot by writing a file shaped like the
built-in ``asuro`` profile (``topotrack/data/robots/asuro.toml``) and passing its path.

>>> asuro = load_profile("asuro")
>>> asuro.wheel_base_m, asuro.max_speed_m_s
(0.1, 0.3)
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProfileError
from .names import is_bare, not_builtin

__all__ = [
    "RobotProfile",
    "LineSensors",
    "Encoders",
    "Bumpers",
    "Body",
    "Motors",
    "SpeedControl",
    "LineCalibration",
    "LineCalibrationData",
    "load_profile",
    "builtin_profiles",
    "profile_text",
    "DEFAULT_PROFILE",
]


@dataclass(frozen=True)
class LineSensors:
    """The two line phototransistors (see ``asuro.toml`` for sources). Readings 0…255."""

    forward_m: float
    half_spacing_m: float
    spot_sigma_m: float
    floor_left: float
    floor_right: float
    contrast_left: float
    contrast_right: float
    mark_contrast_ratio: float
    mark_width_m: float
    mark_length_m: float
    noise_std: float


@dataclass(frozen=True)
class Encoders:
    """Wheel encoders: ``ticks_per_turn`` of the wheel."""

    ticks_per_turn: int


@dataclass(frozen=True)
class Motors:
    """PMDC motor, driver and gearbox of each wheel (SI units; duty 0…``duty_max``)."""

    supply_v: float
    resistance_ohm: float
    inductance_h: float
    back_emf_v_s_per_rad: float
    torque_n_m_per_a: float
    rotor_inertia_kg_m2: float
    viscous_n_m_s_per_rad: float
    coulomb_n_m: float
    gear_ratio: float
    gear_efficiency: float
    robot_mass_kg: float
    duty_max: int


@dataclass(frozen=True)
class SpeedControl:
    """The wheel-speed loops ("dual PID") on encoder feedback."""

    period_s: float
    window_s: float
    kp_duty_s_per_m: float
    ki_duty_per_m: float
    kd_duty_s2_per_m: float
    feedforward: bool


@dataclass(frozen=True)
class LineCalibration:
    """A fitted ΔM → ΔS polynomial (thesis Table 4.1; ``topotrack calibrate``, a profile's
    ``[line_calibration]``, ``execution.calibration.fit_line_calibration``): ΔS = poly(ΔM), ΔM clamped
    to the measured range [``dm_min``, ``dm_max``].

    Attributes:
        coefficients: polynomial coefficients, highest power first (ΔS in metres).
        degree: polynomial degree (chosen by leave-one-out cross-validation by default).
        dm_min, dm_max: the range of ΔM the fit saw.
        rms_residual_m: rms of the fit's residuals [m].
        cv_rms_m: leave-one-out cross-validation rms per degree tried [m], keyed by degree (a fit's
            record; empty when read from a profile).
        source: where the measurements came from (a profile's note).
    """

    coefficients: tuple[float, ...]
    degree: int
    dm_min: float
    dm_max: float
    rms_residual_m: float
    cv_rms_m: dict[int, float] = field(default_factory=dict, hash=False, compare=False)
    source: str = ""

    def offset_m(self, dm):
        """ΔS [m] (robot left of the line positive) for a reading difference ΔM (a number or an array)."""

        v = np.polyval(self.coefficients, np.clip(dm, self.dm_min, self.dm_max))
        return float(v) if np.ndim(v) == 0 else v


#: the name this class had while profiles and fits kept two of them
LineCalibrationData = LineCalibration


@dataclass(frozen=True)
class Bumpers:
    """The front bump switches: ``switches`` side by side over ``width_m`` across the front,
    ``lead_m`` ahead of the wheel axle [m]."""

    lead_m: float
    width_m: float
    switches: int


@dataclass(frozen=True)
class Body:
    """The robot's outline for contacts with other robots: a disc of ``radius_m`` [m] about the
    middle of the wheel axle that holds the whole robot (two robots touch when their axles are
    closer than the sum of their radii)."""

    radius_m: float


_SECTIONS = {
    "line_sensors": LineSensors,
    "encoders": Encoders,
    "motors": Motors,
    "speed_control": SpeedControl,
    "bumpers": Bumpers,
    "body": Body,
}


@dataclass(frozen=True)
class RobotProfile:
    """Parameters of a differential-drive line follower (SI units).

    Attributes:
        name: profile name.
        wheel_radius_m: driving wheel radius r [m].
        wheel_base_m: distance between the wheels l [m].
        line_width_m: width of the painted line w [m].
        max_speed_m_s: highest wheel speed [m/s].
        dead_band_m_s: wheel speed below which the motors do not turn [m/s].
        description: free text.
        source: where the values come from.
        published: the maker's published figures, kept for reference only.
    """

    name: str
    wheel_radius_m: float
    wheel_base_m: float
    line_width_m: float
    max_speed_m_s: float
    dead_band_m_s: float
    description: str = ""
    source: str = ""
    published: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    line_sensors: LineSensors | None = None
    encoders: Encoders | None = None
    motors: Motors | None = None
    speed_control: SpeedControl | None = None
    bumpers: Bumpers | None = None
    body: Body | None = None
    line_calibration: LineCalibration | None = None

    def require(self, section: str) -> Any:
        """The optional section ``section`` (e.g. ``"motors"``), or ``ProfileError`` if the profile lacks it."""
        value = getattr(self, section)
        if value is None:
            raise ProfileError(f"profile {self.name!r} has no [{section}] section, which the simulator needs")
        return value

    def __post_init__(self) -> None:
        for attr in ("wheel_radius_m", "wheel_base_m", "line_width_m", "max_speed_m_s"):
            value = getattr(self, attr)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ProfileError(f"profile {self.name!r}: {attr} must be a positive number [got {value!r}]")
        if not (math.isfinite(self.dead_band_m_s) and 0 <= self.dead_band_m_s < self.max_speed_m_s):
            raise ProfileError(
                f"profile {self.name!r}: dead_band_m_s must be in [0, max_speed_m_s) [got {self.dead_band_m_s!r}]"
            )


_SCHEMA: dict[str, tuple[str, ...]] = {
    "profile": ("name", "description", "source"),
    "geometry": ("wheel_radius_m", "wheel_base_m", "line_width_m"),
    "motion": ("max_speed_m_s", "dead_band_m_s"),
}
_OPTIONAL_SECTIONS = ("published", "line_calibration", *_SECTIONS)


def builtin_profiles() -> list[str]:
    """Names of the profiles shipped with topotrack."""
    folder = resources.files("topotrack") / "data" / "robots"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def _read(name_or_path: str | Path) -> tuple[str, dict[str, Any]]:
    path = Path(name_or_path)
    if not is_bare(name_or_path):  # topotrack.names: a bare word is a built-in, anything else a path
        source = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as err:
            raise ProfileError(f"{source}: cannot read robot profile: {err.strerror or err}") from err
    else:
        known = builtin_profiles()
        if str(name_or_path) not in known:
            raise ProfileError(
                not_builtin(
                    "robot profile",
                    str(name_or_path),
                    known,
                    "; pass the path of a .toml profile file to use another robot",
                )
            )
        source = f"built-in profile {name_or_path}"
        text = (resources.files("topotrack") / "data" / "robots" / f"{name_or_path}.toml").read_text("utf-8")
    try:
        return source, tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ProfileError(f"{source}: not valid TOML: {err}") from err
    except RecursionError:
        raise ProfileError(f"{source}: nested too deeply to read") from None
    except ValueError as err:  # Python reads no integer of over 4 300 digits
        raise ProfileError(f"{source}: holds a number too long to read ({str(err)[:60]}...)") from None


def _section(source: str, name: str, table: Any, cls: type) -> Any:

    fields = {f.name: f.type for f in dataclasses.fields(cls)}
    if not isinstance(table, dict):
        raise ProfileError(f"{source}: [{name}] must be a table")
    for key in table:
        if key not in fields:
            raise ProfileError(f"{source}: [{name}] has unknown key {key!r} (known: {', '.join(fields)})")
    out: dict[str, Any] = {}
    for key, typ in fields.items():
        if key not in table:
            raise ProfileError(f"{source}: [{name}] is missing {key!r}")
        v = table[key]
        if typ == "bool":
            if not isinstance(v, bool):
                raise ProfileError(f"{source}: [{name}] {key} must be true or false [got {v!r}]")
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ProfileError(f"{source}: [{name}] {key} must be a non-negative number [got {v!r}]")
        elif typ == "int":
            if v != int(v) or v <= 0:
                raise ProfileError(f"{source}: [{name}] {key} must be a positive whole number [got {v!r}]")
            v = int(v)
        else:
            v = float(v)
        out[key] = v
    return cls(**out)


def _calibration(source: str, t: Any) -> LineCalibration:
    where = f"{source}: [line_calibration]"
    if not isinstance(t, dict):
        raise ProfileError(f"{where} must be a table")
    known = ("degree", "coefficients", "dm_min", "dm_max", "rms_residual_m", "source")
    for key in t:
        if key not in known:
            raise ProfileError(f"{where} has unknown key {key!r} (known: {', '.join(known)})")
    coeffs = t.get("coefficients")
    degree = t.get("degree")
    if not isinstance(degree, int) or isinstance(degree, bool) or degree < 1:
        raise ProfileError(f"{where} degree must be a whole number ≥ 1 [got {degree!r}]")
    if not (
        isinstance(coeffs, list)
        and len(coeffs) == degree + 1
        and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in coeffs)
    ):
        raise ProfileError(f"{where} coefficients must be {degree + 1} finite numbers [got {coeffs!r}]")
    vals = {}
    for key in ("dm_min", "dm_max", "rms_residual_m"):
        v = t.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ProfileError(f"{where} {key} must be a finite number [got {v!r}]")
        vals[key] = float(v)
    if vals["dm_min"] >= vals["dm_max"]:
        raise ProfileError(f"{where} dm_min must be below dm_max")
    return LineCalibration(
        tuple(float(c) for c in coeffs),
        degree,
        vals["dm_min"],
        vals["dm_max"],
        vals["rms_residual_m"],
        source=str(t.get("source", "")),
    )


def profile_text(name_or_path: str | Path) -> str:
    """The TOML text of a profile (built-in name or file)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path.read_text(encoding="utf-8")
    load_profile(name_or_path)  # a clear error for an unknown name
    return (resources.files("topotrack") / "data" / "robots" / f"{name_or_path}.toml").read_text("utf-8")


#: the robot every simulation and plan uses unless told otherwise
DEFAULT_PROFILE = "asuro"

_BUILTIN_LOADED: dict[str, RobotProfile] = {}


def load_profile(name_or_path: str | Path = DEFAULT_PROFILE) -> RobotProfile:
    """Load a robot profile by built-in name (``"asuro"``) or from a TOML file path.

    A built-in profile is read once per process (profiles are immutable); files are read on
    every call.

    Raises:
        ProfileError: the file is missing or unreadable, a section or key is unknown or
            missing, or a value is out of range; the message names the file and the key.
    """
    key = str(name_or_path)
    bare = is_bare(name_or_path)
    if bare and key in _BUILTIN_LOADED:
        return _BUILTIN_LOADED[key]
    profile = _load_profile(name_or_path)
    if bare:
        _BUILTIN_LOADED[key] = profile
    return profile


def _load_profile(name_or_path: str | Path) -> RobotProfile:
    source, data = _read(name_or_path)
    values: dict[str, Any] = {}
    for section in data:
        if section not in _SCHEMA and section not in _OPTIONAL_SECTIONS:
            raise ProfileError(
                f"{source}: unknown section [{section}] (known: {', '.join([*_SCHEMA, *_OPTIONAL_SECTIONS])})"
            )
    for section, keys in _SCHEMA.items():
        table = data.get(section)
        if not isinstance(table, dict):
            raise ProfileError(f"{source}: missing section [{section}]")
        for key in table:
            if key not in keys:
                raise ProfileError(f"{source}: [{section}] has unknown key {key!r} (known: {', '.join(keys)})")
        for key in keys:
            if key in table:
                values[key] = table[key]
            elif section != "profile" or key == "name":
                raise ProfileError(f"{source}: [{section}] is missing {key!r}")
    for key in ("wheel_radius_m", "wheel_base_m", "line_width_m", "max_speed_m_s", "dead_band_m_s"):
        v = values[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ProfileError(f"{source}: {key} must be a number [got {v!r}]")
        values[key] = float(v)
    sections: dict[str, Any] = {}
    for name, cls in _SECTIONS.items():
        if name in data:
            sections[name] = _section(source, name, data[name], cls)
    if "line_calibration" in data:
        sections["line_calibration"] = _calibration(source, data["line_calibration"])
    try:
        return RobotProfile(**values, published=dict(data.get("published", {})), **sections)
    except ProfileError as err:
        raise ProfileError(f"{source}: {err}") from err
