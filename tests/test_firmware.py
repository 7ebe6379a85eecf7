"""The ASURO firmware: the plan in integers, the controller's host build against the simulator's, the
avr-gcc build within the ATmega8's 7 KB / 1 KB, and the firmware on a simulated chip in the loop."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from topotrack.errors import FirmwareError
from topotrack.firmware import FIRMWARE_SIM, firmware_plan
from topotrack.firmware.hil import simavr_available
from topotrack.firmware.host import host_compiler
from topotrack.firmware.project import FLASH_LIMIT_BYTES, RAM_LIMIT_BYTES, TOOLCHAIN_HINT, require_tools
from topotrack.firmware.tables import TRAVEL_PER_TICK, quantise_plan
from topotrack.maps import load_map
from topotrack.missions import MissionOptions, tour_route
from topotrack.missions.legs import leg_seed
from topotrack.planning.routes import plan_route
from topotrack.planning.trajectory import plan_trajectory
from topotrack.robot import load_profile
from topotrack.simulation import simulate

pytestmark = pytest.mark.slow  # avr-gcc, the host build and simavr

TOPOTRACK = [str(Path(sys.executable).parent / "topotrack")]  # the installed command, as a user runs it
HAS_AVR = all(shutil.which(t) for t in ("avr-gcc", "avr-objcopy", "avr-size", "avr-nm", "make"))
HAS_SIMAVR = simavr_available()
needs_avr = pytest.mark.skipif(
    not HAS_AVR, reason=f"the AVR toolchain is not installed ({TOOLCHAIN_HINT}; .ci/run installs it)"
)
needs_simavr = pytest.mark.skipif(
    not HAS_SIMAVR,
    reason="simavr is not installed (apt-get install simavr libsimavr-dev libelf-dev; .ci/run installs it)",
)
needs_cc = pytest.mark.skipif(host_compiler() is None, reason="no host C compiler (cc) for the controller's host build")

#: every thesis transport (experiments.drives.TRANSPORT_CASES), the tour as the inspection tour
TRANSPORTS = [
    ("office", "M'", "B"),
    ("office", "J", "A5"),
    ("piping", "L", "C"),
    ("piping", "I", "T"),
    ("factory", "B", "K"),
    ("factory", "B", "H"),
    ("factory", "B", "E"),
    ("factory", "tour", ""),
]
TOUR = "B,C,M,J,K,L,M,G,H,I,M,D,E,F,M,A,B".split(",")
FULL = FIRMWARE_SIM.with_controller(close_rotations=True, approach_speed_m_s=0.1, recovery=True)


def _plan(map_name: str, a: str, b: str, sim=FIRMWARE_SIM):
    if a == "tour":
        sim = FULL  # the 67 m tour, as the inspection missions drive it (the host build has no 7 KB limit)
    m = load_map(map_name)
    route = tour_route(m, TOUR) if a == "tour" else plan_route(m, a, b)
    opts = MissionOptions(sim=sim, faults="light")
    return firmware_plan(m, route, opts, load_profile()), opts


def test_quantised_plan_ends_off_the_tick_grid_and_splits_long_segments():
    tick = 2 * math.pi * 0.0225 / 40
    plan = plan_trajectory([(0.0, 0.0), (20.0, 0.0), (20.0, 0.5)], start_heading=0.0)
    q, dq, ql, qr = quantise_plan(plan, tick)
    assert len(q.segments) > len(plan.segments)  # the 20 m straight did not fit one table entry
    assert dq.max() <= 65535
    ends = np.cumsum(q.arrays()["wheel_travel_m"]) / tick * TRAVEL_PER_TICK
    np.testing.assert_allclose(ends - np.floor(ends), 0.5, atol=1e-6)  # half a sixteenth past the grid
    np.testing.assert_array_equal(np.floor(ends).astype(np.int64), np.cumsum(dq.astype(np.int64)))
    assert abs(q.duration_s - plan.duration_s) < 0.01
    rot = [k for k, s in enumerate(q.segments) if s.kind == "rotate"]
    assert rot and all(ql[k] == -qr[k] for k in rot)  # rotations stay exact rotations


def test_speed_table_packs_two_signed_12_bit_numbers():
    fp, _ = _plan("office", "J", "A5")
    packed = fp.tables["tt_seg_v"].astype(np.int64).reshape(-1, 3)
    left = packed[:, 0] | (packed[:, 1] & 0x0F) << 8
    right = packed[:, 1] >> 4 | packed[:, 2] << 4
    decode = lambda v: np.where(v & 0x800, v - 4096, v)  # noqa: E731 - tt_controller.c speed_lsb()
    speeds = fp.plan.arrays()
    np.testing.assert_allclose(decode(left) * 2e-4, speeds["v_left"], atol=1e-12)
    np.testing.assert_allclose(decode(right) * 2e-4, speeds["v_right"], atol=1e-12)


def test_harness_voltages_read_back_exactly():
    from topotrack.firmware.hil import AVCC_MV, line_millivolts, switch_millivolts

    adc = lambda mv: mv * 1023 // AVCC_MV  # noqa: E731 - simavr's conversion (avr_adc.c)
    assert all(adc(line_millivolts(r)) >> 2 == r for r in range(256))
    for mask in range(64):  # asuro.c PollSwitch(), in its 16-bit integer arithmetic
        v = adc(switch_millivolts(mask))
        got = 0 if v < 8 else 63 if v >= 1023 else (63 * v + (1024 - v) // 2) // (1024 - v)
        assert got == mask


def test_firmware_refuses_what_it_cannot_drive():
    m = load_map("piping")
    route = plan_route(m, "L", "C")
    for sim, what in (
        (replace(FIRMWARE_SIM, mode="kinematic"), "dynamic mode"),
        (FIRMWARE_SIM.with_controller(line_law="pid"), "p line law"),
        (replace(FIRMWARE_SIM, schedule="time"), "odometry schedule"),
    ):
        with pytest.raises(FirmwareError, match=what):
            firmware_plan(m, route, MissionOptions(sim=sim), load_profile())


def test_missing_toolchain_is_named(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(FirmwareError, match="avr-gcc.*apt-get install gcc-avr"):
        require_tools("make", "avr-gcc")


@needs_cc
@pytest.mark.parametrize("case", TRANSPORTS, ids=[f"{m}-{a}{b}" for m, a, b in TRANSPORTS])
def test_host_build_commands_the_wheels_as_the_simulator(case):
    """The firmware's controller, built for the host and fed the simulator's recorded sensor sequence
    every millisecond, sets the same PWM duties (within one step) and wheel speeds (within 1e-6 m/s)."""
    from topotrack.firmware.host import crosscheck

    fp, opts = _plan(*case)
    cfg = replace(opts.sim_config(), record_every_s=0.001)
    res = simulate(
        fp.plan,
        fp.path,
        seeds=[leg_seed(3, 0)],
        k_r=opts.k_r,
        weights=opts.weights,
        faults=opts.faults,
        config=cfg,
        profile=fp.profile,
        start_pose=fp.start_pose,
        delta_s_table=fp.delta_s_table,
    )
    # the tour as one plan loses the line at its fourth pass of M in some seeds, simulator and firmware
    # alike (the inspection missions split it at M); the traces are compared all the same
    assert res.outcome[0] == "done" or case[1] == "tour"
    x = crosscheck(fp, res)
    assert x.steps > 10_000
    assert x.max_duty_diff <= 1 and x.first_mismatch == -1
    assert x.max_command_diff_m_s < 1e-6
    assert x.state_mismatches == 0


@needs_cc
@pytest.mark.parametrize("case", [("office", "J", "A5"), ("piping", "L", "C")], ids=["office-JA5", "piping-LC"])
def test_host_build_with_every_option_and_an_obstacle(case):
    """Rotations closed on the line, the slow approach, the lost-line search — and a bump switch."""
    from topotrack.firmware.host import crosscheck

    fp, opts = _plan(*case, sim=FULL)
    cfg = replace(opts.sim_config(), record_every_s=0.001)
    outcomes = []
    for faults, obstacles in (("severe", ()), ("light", (fp.path.length_m * 0.6,))):
        res = simulate(
            fp.plan,
            fp.path,
            seeds=[leg_seed(1, 0)],
            k_r=opts.k_r,
            weights=opts.weights,
            faults=faults,
            config=cfg,
            profile=fp.profile,
            start_pose=fp.start_pose,
            obstacles_s=obstacles,
            delta_s_table=fp.delta_s_table,
        )
        x = crosscheck(fp, res)
        assert x.max_duty_diff <= 1 and x.max_command_diff_m_s < 1e-6 and x.state_mismatches == 0
        outcomes.append(res.outcome[0])
    assert outcomes[1] == "obstructed"


@needs_avr
@pytest.mark.parametrize("case", [("piping", "L", "C"), ("factory", "B", "K")], ids=["piping-LC", "factory-BK"])
def test_firmware_builds_within_the_atmega8(case, tmp_path):
    out = tmp_path / "fw"
    res = subprocess.run(
        [*TOPOTRACK, "firmware", *case, "--out", str(out), "--build", "--json"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert {"hex", "flash_bytes", "ram_bytes"} <= set(info)
    assert Path(info["hex"]).read_text().startswith(":")  # Intel hex
    assert 0 < info["flash_bytes"] <= FLASH_LIMIT_BYTES and 0 < info["ram_bytes"] <= RAM_LIMIT_BYTES
    again = subprocess.run(["make", "-C", str(out), "--question", "topotrack.hex"], capture_output=True)
    assert again.returncode == 0  # the project's own Makefile agrees it is built


@needs_avr
def test_firmware_too_big_says_so(tmp_path):
    res = subprocess.run(
        [
            *TOPOTRACK,
            "firmware",
            "factory",
            "B",
            "H",
            "--out",
            str(tmp_path / "fw"),
            "--build",
            "--recovery",
            "--close-rotations",
            "--approach",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 1 and res.stdout == ""
    assert "does not fit the ATmega8" in res.stderr and "flash" in res.stderr and "Traceback" not in res.stderr


def test_firmware_cli_refuses_kinematic_mode(tmp_path):
    res = subprocess.run(
        [*TOPOTRACK, "firmware", "piping", "L", "C", "--out", str(tmp_path / "fw"), "--mode", "kinematic"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "dynamic" in res.stderr and "Traceback" not in res.stderr


@needs_simavr
def test_hardware_in_the_loop_reaches_the_goal_on_the_line(tmp_path):
    """The built firmware on a simulated ATmega8 closes the loop: piping L→C, light faults."""
    res = subprocess.run(
        [
            *TOPOTRACK,
            "firmware",
            "piping",
            "L",
            "C",
            "--out",
            str(tmp_path / "fw"),
            "--simulate",
            "--mode",
            "dynamic",
            "--faults",
            "light",
            "--seed",
            "2",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)  # exactly one object on stdout
    assert {"reached", "outcome", "route", "time_s", "max_error_m", "rms_error_m", "turn_errors_deg"} <= set(d)
    assert d["reached"] and d["outcome"] == "done" and d["route"][0] == "L" and d["route"][-1] == "C"
    assert d["max_error_m"] < 0.01
    fw = d["firmware"]
    assert fw["overruns"] == 0 and fw["max_step_cycles"] < 8000 and fw["steps"] > 30_000


@needs_simavr
def test_hardware_in_the_loop_stops_at_an_obstacle(tmp_path):
    m = load_map("piping")
    first = plan_route(m, "L", "C").edges[0].id
    res = subprocess.run(
        [
            *TOPOTRACK,
            "firmware",
            "piping",
            "L",
            "C",
            "--out",
            str(tmp_path / "fw"),
            "--simulate",
            "--obstacle",
            f"{first}@0.6",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert not d["reached"] and d["outcome"] == "obstructed" and d["blocked"] == [first]


def test_plant_is_the_simulators_robot():
    """The hardware-in-the-loop plant, driven with the duties the simulator's controller set, moves and
    senses exactly as the simulator's robot did (same random stream, same kernel functions)."""
    from topotrack.simulation.kernel import plant
    from topotrack.simulation.prepare import obstacle_rows, prepare

    fp, opts = _plan("office", "M'", "B")
    cfg = replace(opts.sim_config(), record_every_s=0.001)
    seed = leg_seed(5, 0)
    args = dict(
        seeds=[seed],
        k_r=opts.k_r,
        weights=opts.weights,
        faults=opts.faults,
        config=cfg,
        profile=fp.profile,
        start_pose=fp.start_pose,
        delta_s_table=fp.delta_s_table,
    )
    res = simulate(fp.plan, fp.path, **args)
    cols = res.columns(0)
    pr = prepare(fp.plan, fp.path, **args)
    tables = (obstacle_rows([[]]), pr.ds_table, pr.cov_table)
    st = plant.new_state(pr.rp, pr.streams, tuple(pr.k_init[0]), pr.path)
    robot = st[0]
    rows = len(cols["t_s"]) - 1
    for k in range(rows):
        plant.sense(pr.sp, pr.rp, pr.path, pr.plan, tables, st)
        assert (robot["reading_left"], robot["reading_right"]) == (cols["reading_left"][k], cols["reading_right"][k])
        assert (robot["tick_left"], robot["tick_right"]) == (cols["ticks_left"][k], cols["ticks_right"][k])
        assert robot["x_m"] == cols["x_m"][k] and robot["y_m"] == cols["y_m"][k]  # the same phases: bit for bit
        plant.move(pr.sp, pr.rp, pr.path, pr.plan, tables, st, cols["duty_left"][k + 1], cols["duty_right"][k + 1])
    assert rows > 20_000


def test_the_project_tells_its_owner_how_to_build_flash_and_place_it(tmp_path):
    from topotrack.firmware import FIRMWARE_SIM, generate
    from topotrack.maps import load_map
    from topotrack.missions import MissionOptions
    from topotrack.robot import load_profile

    fp = generate(load_map("desk"), "A", "C", MissionOptions(sim=FIRMWARE_SIM), load_profile(), tmp_path / "fw")
    text = (tmp_path / "fw" / "README.md").read_text()
    for needed in (
        "avrdude",
        "boot loader",
        "flash tool",
        "gcc-avr",
        "green",
        "yellow",
        "red",
        "--close-rotations",
        "--approach",
        "--recovery",
        "--print",
        "20 mm wide",
    ):
        assert needed in text, needed
    assert f"x = {fp.start_pose[0]:.3f} m" in text and "A → M → C" in text


@needs_avr
@needs_simavr
def test_the_sensor_check_sends_what_the_sensors_read_and_calibrate_fits_it(tmp_path):
    """The owner's calibration, end to end: the sensor-check firmware on the simulated chip, the robot moved
    across the line to Table 4.1's offsets with a bump switch pressed at each, the IR link's log read by
    `topotrack calibrate`: the samples are the readings' differences and the fit is the table's."""
    from topotrack.execution.calibration import TABLE_4_1_DM, TABLE_4_1_DS_M, fit_line_calibration
    from topotrack.firmware.sensor_check import calibration_session, parse_sensor_log, simulate_sensor_check

    out = tmp_path / "check"
    p = subprocess.run(
        [*TOPOTRACK, "firmware", "--sensor-check", "--out", str(out), "--build", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    built = json.loads(p.stdout)
    assert built["flash_bytes"] < FLASH_LIMIT_BYTES and (out / "README.md").exists()
    dm = np.round(TABLE_4_1_DM).astype(int)
    inputs, ms = calibration_session(dm.tolist())
    text = simulate_sensor_check(out / "topotrack.elf", inputs, ms, out / "hil")
    log = parse_sensor_log(text)
    assert log.skipped == 0 and text.startswith("# topotrack sensor check 1")
    assert log.column("ticks_left").max() >= 40 and set(log.column("switches")) == {0, 4}
    (tmp_path / "sensors.log").write_text("\x00\x7fgarbled by the IR link\n" + text)
    offsets = ",".join(f"{v * 1000:g}" for v in TABLE_4_1_DS_M)
    p = subprocess.run(
        [
            *TOPOTRACK,
            "calibrate",
            str(tmp_path / "sensors.log"),
            "--offsets",
            offsets,
            "--json",
            "--out",
            str(tmp_path / "mine.toml"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert [s["delta_m"] for s in res["samples"]] == dm.tolist() and "1 line(s) not read" in p.stderr
    assert res["coefficients"] == pytest.approx(list(fit_line_calibration(TABLE_4_1_DS_M, dm).coefficients))
    assert all("warning" not in line for line in res["odometry"]) and load_profile(tmp_path / "mine.toml")
    p = subprocess.run(
        [*TOPOTRACK, "calibrate", str(tmp_path / "sensors.log"), "--offsets", "1,2,3"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 1 and "21 press(es)" in p.stderr and "3 offset(s)" in p.stderr
