"""``topotrack calibrate``: fit the line sensors' ΔM → ΔS polynomial from a user's measurements (a Table 4.1
CSV, or the log of the sensor-check firmware)."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import ProfileError
from ..robot import DEFAULT_PROFILE
from .common import check_output, err_console, out_console, print_json, reports_errors

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

#: ΔM is the difference of two 8-bit readings; ΔS [mm] beyond this is farther than any line sensor sees
#: (Table 4.1 spans ±10 mm): larger values are typos or other units, and overflow the fit's powers
_LIMITS = {"delta_m": 255.0, "delta_s_mm": 1000.0}


def read_calibration_csv(path: Path) -> tuple[list[float], list[float]]:
    """Columns ``delta_s_mm`` and ``delta_m`` (Table 4.1: ΔS in mm, robot left of the line positive; ΔM = left − right),
    |ΔM| ≤ 255 (two 8-bit readings) and |ΔS| ≤ 1000 mm."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ProfileError(f"{path}: cannot read: {err.strerror or err}") from err
    rows = list(csv.DictReader(text.splitlines()))
    if not rows or not {"delta_s_mm", "delta_m"} <= set(rows[0]):
        raise ProfileError(f"{path}: needs a header with columns delta_s_mm,delta_m (Table 4.1's ΔS [mm] and ΔM)")
    ds, dm = [], []
    for k, row in enumerate(rows, start=2):
        for key, out in (("delta_s_mm", ds), ("delta_m", dm)):
            try:
                v = float(row[key])
            except (TypeError, ValueError):
                raise ProfileError(f"{path}: line {k}: {key} is not a number [got {row.get(key)!r}]") from None
            if not math.isfinite(v):
                raise ProfileError(f"{path}: line {k}: {key} must be finite [got {v!r}]")
            if abs(v) > _LIMITS[key]:
                what = "a difference of two 8-bit readings" if key == "delta_m" else "an offset a line sensor can see"
                raise ProfileError(f"{path}: line {k}: {key} {v:g} is not {what} (|{key}| ≤ {_LIMITS[key]:g})")
            out.append(v)
    return ds, dm


def _warn_not_monotone(file: Path, ds_mm: Any, dm: Any) -> None:
    """Warn where ΔM, in order of ΔS, turns back by more than a twentieth of its range: a sensor
    moved across a line gives a monotone curve (Table 4.1), so this is a mistyped or zig-zag table."""
    import numpy as np

    order = np.argsort(ds_mm, kind="stable")
    steps = np.diff(dm[order])
    span = float(np.ptp(dm)) if len(dm) else 0.0
    big = steps[np.abs(steps) > span / 20]
    if span > 0 and (big > 0).any() and (big < 0).any():
        err_console.print(
            f"warning: {file}: ΔM is not monotone in ΔS (it turns back by more than 5 % of its "
            "range): rows out of order, mistyped, or a zig-zag table"
        )


def _write_profile(target: Path, text: str) -> None:
    """Write the profile through a temporary file that must load first: a failure leaves ``target`` as it was."""
    from ..outputs import atomic_file
    from ..robot import load_profile

    try:
        with atomic_file(target) as tmp:
            tmp.write_text(text, encoding="utf-8")
            load_profile(tmp)  # what we write must load
    except OSError as err:
        raise ProfileError(f"{target}: cannot write: {err.strerror or err}") from err


def _is_sensor_log(path: Path) -> bool:
    try:
        head = path.read_text(encoding="utf-8", errors="replace")[:4096]
    except OSError:
        return False  # read_calibration_csv names the problem
    return any(line.startswith(("# topotrack sensor check", "S ")) for line in head.splitlines()[:5])


def read_sensor_log(path: Path, offsets: str | None) -> tuple[list[float], list[float], Any]:
    """ΔS [mm] (the ``--offsets``, one per press of a bump switch, in order) and ΔM (left − right, the
    press's mean) from a sensor-check log; and the log (for its odometry levels)."""
    from ..firmware.sensor_check import line_samples, parse_sensor_log

    if offsets is None:
        raise typer.BadParameter(
            f"{path} is a sensor-check log: give the offset of each switch press, e.g. "
            "--offsets -10,-8,-6,-4,-2,0,2,4,6,8,10 (mm, robot left of the line positive)",
            param_hint="--offsets",
        )
    try:
        ds = [float(v) for v in offsets.split(",") if v.strip()]
    except ValueError:
        raise typer.BadParameter(f"{offsets!r} is not numbers separated by commas", param_hint="--offsets") from None
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as err:
        raise ProfileError(f"{path}: cannot read: {err.strerror or err}") from err
    log = parse_sensor_log(text, str(path))
    ds, dm = line_samples(log, ds, f"{path} with --offsets")
    if log.skipped:
        err_console.print(f"warning: {path}: {log.skipped} line(s) not read (garbled or cut off by the IR link)")
    return ds, dm, log


def _odometry_report(log: Any) -> list[str]:
    """The odometry levels logged, against the firmware's hysteresis thresholds."""
    from ..firmware.sources import ODO_HIGH, ODO_LOW

    lines = []
    for side in ("left", "right"):
        raw, ticks = log.column(f"odo_{side}"), log.column(f"ticks_{side}")
        lo, hi = int(raw.min()), int(raw.max())
        ok = lo < ODO_LOW and hi > ODO_HIGH
        lines.append(
            f"odometry {side}: raw {lo}…{hi}, {int(ticks.max() - ticks.min())} ticks logged"
            + (
                ""
                if ok
                else f" — warning: not across the firmware's thresholds {ODO_LOW}/{ODO_HIGH} "
                "(turn the wheel a full turn by hand; else the sticker or its LED needs a look)"
            )
        )
    return lines


@reports_errors
def calibrate_command(
    file: Annotated[
        Path,
        typer.Argument(
            help="CSV with columns delta_s_mm,delta_m (as Table 4.1), or the log of "
            "topotrack firmware --sensor-check (with --offsets)."
        ),
    ],
    robot: Annotated[str, typer.Option("--robot", help="Profile to start from (name or .toml).")] = DEFAULT_PROFILE,
    degree: Annotated[
        int | None, typer.Option("--degree", help="Polynomial degree (default: by cross-validation).")
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Profile to write (default: ROBOT-calibrated.toml).")
    ] = None,
    offsets: Annotated[
        str | None,
        typer.Option(
            "--offsets", help="A sensor-check log's ΔS [mm] of each bump-switch press, in order, comma separated."
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
) -> None:
    """Fit ΔS = poly(ΔM) to your own sensor measurements and write it into a robot profile."""
    check_output(out, "--out")
    from ..execution.calibration import fit_line_calibration
    from ..robot import load_profile, profile_text

    log = None
    if _is_sensor_log(file):
        ds_mm, dm, log = read_sensor_log(file, offsets)
    elif offsets is not None:
        raise typer.BadParameter(
            f"{file} is not a sensor-check log; a CSV gives its own delta_s_mm", param_hint="--offsets"
        )
    else:
        ds_mm, dm = read_calibration_csv(file)
    import numpy as np

    _warn_not_monotone(file, np.array(ds_mm), np.array(dm))

    cal = fit_line_calibration(np.array(ds_mm) / 1000.0, np.array(dm), degree=degree)
    base = load_profile(robot)
    text = profile_text(robot)
    text = re.sub(r"(?ms)^\[line_calibration\].*?(?=^\[|\Z)", "", text).rstrip() + "\n"
    coeffs = ", ".join(repr(c) for c in cal.coefficients)
    text += (
        f"\n[line_calibration]\n# fitted by `topotrack calibrate {file.name}`: ΔS [m] = poly(ΔM), highest power "
        f"first\ndegree = {cal.degree}\ncoefficients = [{coeffs}]\ndm_min = {cal.dm_min!r}\n"
        f'dm_max = {cal.dm_max!r}\nrms_residual_m = {cal.rms_residual_m!r}\nsource = "{file.name}"\n'
    )
    target = out or Path(f"{base.name}-calibrated.toml")
    _write_profile(target, text)
    residuals = (np.polyval(cal.coefficients, np.array(dm)) - np.array(ds_mm) / 1000.0) * 1000.0
    odometry = _odometry_report(log) if log is not None else []
    if json_out:
        print_json(
            {
                "profile": str(target),
                "degree": cal.degree,
                "coefficients": list(cal.coefficients),
                "rms_residual_mm": cal.rms_residual_m * 1000,
                "cv_rms_mm": {str(k): v * 1000 for k, v in cal.cv_rms_m.items()},
                "residuals_mm": residuals.tolist(),
            }
            | (
                {"samples": [{"delta_s_mm": a, "delta_m": b} for a, b in zip(ds_mm, dm)], "odometry": odometry}
                if log is not None
                else {}
            )
        )
        return
    chosen = "given" if degree is not None else "chosen by leave-one-out cross-validation"
    out_console.print(
        f"{len(dm)} points, degree {cal.degree} ({chosen}), rms residual {cal.rms_residual_m * 1000:.3f} mm"
    )
    for k, v in sorted(cal.cv_rms_m.items()):
        out_console.print(f"  degree {k:2d}: cross-validation rms {v * 1000:.3f} mm")
    out_console.print(f"largest residual {np.abs(residuals).max():.3f} mm")
    for line in odometry:
        out_console.print(line)
    err_console.print(f"profile -> {target}")
