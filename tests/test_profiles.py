import pytest

from topotrack.errors import ProfileError
from topotrack.robot import builtin_profiles, load_profile


def test_asuro_has_the_thesis_values_and_the_kit_figures():
    p = load_profile("asuro")
    assert (p.wheel_radius_m, p.wheel_base_m, p.max_speed_m_s, p.dead_band_m_s, p.line_width_m) == (
        0.0225, 0.10, 0.30, 0.05, 0.02)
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
        (("wheel_base_m = 0.12", "wheel_base_m = \"wide\""), "wheel_base_m must be a number"),
        (("wheel_base_m = 0.12", "wheel_bse_m = 0.12"), "unknown key 'wheel_bse_m'"),
        (("dead_band_m_s = 0.0", "dead_band_m_s = 0.6"), "dead_band_m_s must be in [0, max_speed_m_s)"),
        (("[motion]", "[motor]"), "unknown section [motor]"),
        (("name = \"bot\"", "name = "), "not valid TOML"),
    ],
)
def test_bad_profiles_name_the_file_and_key(tmp_path, change, message):
    f = _write(tmp_path, GOOD.replace(*change))
    with pytest.raises(ProfileError) as err:
        load_profile(f)
    assert message in str(err.value)
    assert str(f) in str(err.value)


def test_unknown_builtin_profile():
    with pytest.raises(ProfileError, match="no built-in robot profile 'asur'"):
        load_profile("asur")


def test_built_in_profiles_are_read_once_files_every_time(tmp_path):
    from topotrack.robot import load_profile, profile_text

    assert load_profile("asuro") is load_profile("asuro")
    f = tmp_path / "mine.toml"
    f.write_text(profile_text("asuro"))
    first = load_profile(f)
    f.write_text(profile_text("asuro").replace("max_speed_m_s = 0.30", "max_speed_m_s = 0.25"))
    assert load_profile(f).max_speed_m_s == 0.25 and first.max_speed_m_s == 0.30
