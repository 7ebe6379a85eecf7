import pytest

from topotrack.errors import ProfileError
from topotrack.robot import builtin_profiles, load_profile


def test_asuro_has_the_thesis_values_and_the_kit_figures():
    p = load_profile("asuro")
    assert (p.wheel_radius_m, p.wheel_base_m, p.max_speed_m_s, p.dead_band_m_s, p.line_width_m) == (
        0.0225,
        0.10,
        0.30,
        0.05,
        0.02,
    )
    assert p.published["wheel_diameter_m"] == 0.038
    assert p.published["wheel_base_m"] == 0.105
    assert p.published["gear_ratio"] == 25
    assert p.published["encoder_ticks_per_turn"] == [40, 60]
    assert p.published["cpu"] == "ATmega8" and p.published["cpu_clock_hz"] == 8_000_000
    assert "asuro" in builtin_profiles()


def _write(tmp_path, text):
    f = tmp_path / "bot.toml"
    f.write_text(text)
    return f


GOOD = """
[profile]
name = "bot"
[geometry]
wheel_radius_m = 0.03
wheel_base_m = 0.12
line_width_m = 0.019
[motion]
max_speed_m_s = 0.5
dead_band_m_s = 0.0
"""


def test_a_user_profile_is_a_file(tmp_path):
    p = load_profile(_write(tmp_path, GOOD))
    assert p.name == "bot" and p.wheel_base_m == 0.12


@pytest.mark.parametrize(
    "change, message",
    [
        (("wheel_base_m = 0.12", "wheel_base_m = -0.12"), "wheel_base_m must be a positive number"),
        (("wheel_base_m = 0.12", "wheel_base_m = nan"), "wheel_base_m must be a positive number"),
        (("wheel_base_m = 0.12", 'wheel_base_m = "wide"'), "wheel_base_m must be a number"),
        (("wheel_base_m = 0.12", "wheel_bse_m = 0.12"), "unknown key 'wheel_bse_m'"),
        (("dead_band_m_s = 0.0", "dead_band_m_s = 0.6"), "dead_band_m_s must be in [0, max_speed_m_s)"),
        (("[motion]", "[motor]"), "unknown section [motor]"),
        (('name = "bot"', "name = "), "not valid TOML"),
    ],
)
def test_bad_profiles_name_the_file_and_key(tmp_path, change, message):
    f = _write(tmp_path, GOOD.replace(*change))
    with pytest.raises(ProfileError) as err:
        load_profile(f)
    assert message in str(err.value)
    assert str(f) in str(err.value)


def test_unknown_builtin_profile():
    with pytest.raises(ProfileError, match="'asur' is not a built-in robot profile"):
        load_profile("asur")


def test_built_in_profiles_are_read_once_files_every_time(tmp_path):
    from topotrack.robot import load_profile, profile_text

    assert load_profile("asuro") is load_profile("asuro")
    f = tmp_path / "mine.toml"
    f.write_text(profile_text("asuro"))
    first = load_profile(f)
    f.write_text(profile_text("asuro").replace("max_speed_m_s = 0.30", "max_speed_m_s = 0.25"))
    assert load_profile(f).max_speed_m_s == 0.25 and first.max_speed_m_s == 0.30


def _table_4_1_readings(half_spacing, sigma, floor_diff, contrast_l, contrast_r, half_width=0.01):
    """ΔM = left − right reading over Table 4.1's ΔS with a Gaussian spot over the line (the kernel's model)."""
    import math

    import numpy as np

    from topotrack.execution.calibration import TABLE_4_1_DS_M

    a = 1 / (sigma * math.sqrt(2))

    def cov(q):
        return 0.5 * (math.erf((half_width - q) * a) - math.erf((-half_width - q) * a))

    return np.array(
        [floor_diff - contrast_l * cov(s + half_spacing) + contrast_r * cov(s - half_spacing) for s in TABLE_4_1_DS_M]
    )


def test_asuro_line_sensors_are_the_least_squares_fit_to_table_4_1():
    """asuro.toml says its sensor values are fitted to Table 4.1 to 1.4 units rms: check both claims."""
    import numpy as np
    from scipy.optimize import least_squares

    from topotrack.execution.calibration import TABLE_4_1_DM

    ls = load_profile("asuro").line_sensors
    x0 = [ls.half_spacing_m, ls.spot_sigma_m, ls.floor_left - ls.floor_right, ls.contrast_left, ls.contrast_right]
    rms = float(np.sqrt(np.mean((_table_4_1_readings(*x0) - TABLE_4_1_DM) ** 2)))
    assert 1.35 < rms < 1.45
    best = least_squares(lambda x: _table_4_1_readings(*x) - TABLE_4_1_DM, x0, x_scale=[1e-3, 1e-3, 1, 10, 10])
    assert float(np.sqrt(np.mean(best.fun**2))) > 0.98 * rms  # a refit gains almost nothing: it is the fit


def test_a_profile_without_what_the_simulator_needs_is_refused_naming_the_section(tmp_path):
    from dataclasses import replace

    from topotrack.maps import load_map
    from topotrack.maps.track import TrackPath
    from topotrack.planning.routes import plan_route
    from topotrack.planning.trajectory import plan_trajectory
    from topotrack.planning.waypoints import route_waypoints
    from topotrack.simulation import simulate

    m = load_map("straight")
    route = plan_route(m, "S", "E")
    plan = plan_trajectory(route_waypoints(m, route), start_heading=1.5707963267948966)
    for section in ("line_sensors", "bumpers", "encoders"):
        bare = replace(load_profile("asuro"), **{section: None})
        with pytest.raises(ProfileError, match=rf"has no \[{section}\] section"):
            simulate(plan, TrackPath.from_route(m, route), profile=bare)


def test_the_diffbot_template_is_another_robot_that_follows_the_line():
    from dataclasses import replace

    import topotrack as tt

    assert "diffbot" in builtin_profiles()
    bot, asuro = load_profile("diffbot"), load_profile("asuro")
    assert (bot.wheel_radius_m, bot.wheel_base_m) != (asuro.wheel_radius_m, asuro.wheel_base_m)
    assert bot.line_sensors == asuro.line_sensors  # the fitted sensor model, so Table 4.1's calibration holds
    opts = tt.MissionOptions(faults="light", sim=replace(tt.MissionOptions().sim, mode="dynamic", record_every_s=None))
    runs = tt.run_transport(tt.load_map("office"), "J", "A5", seeds=range(2), options=opts, profile=bot)
    assert all(r.reached and r.max_error_m < 0.01 for r in runs)
