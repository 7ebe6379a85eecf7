"""The optional compiled TOML parser (rtoml, the `fast` extra) reads every map as the standard library does."""

import tomllib
from importlib import resources

import pytest

from topotrack.maps.io import builtin_maps
from topotrack.maps.parse import _RTOML as RTOML
from topotrack.maps.parse import _toml

SNIPPETS = [
    "a = inf",
    "a = -inf",
    "a = nan",
    "a = 1_000",
    "a = 0x1f",
    "a = 1e999",
    "a = 1" + "0" * 400,
    "a = 1\na = 2",
    "[t]\n[t]",
    "a = [1, 'x']",
    'a = "\\u00e9"',
    "a = 5e-324",
    "a = -0.0",
    "a = 1979-05-27",
    "[[e]]\nid = 'T1'\n[[e]]\nid = 'T2'",
    "a = { b = 1, b = 2 }",
    "a = [[[1]]]",
]


@pytest.mark.skipif(RTOML is None, reason="rtoml (the fast extra) is not installed")
@pytest.mark.parametrize("name", builtin_maps())
def test_both_parsers_read_the_built_in_maps_alike(name):
    text = (resources.files("topotrack") / "data" / "maps" / f"{name}.toml").read_text("utf-8")
    assert RTOML.loads(text) == tomllib.loads(text)


@pytest.mark.parametrize("text", SNIPPETS)
def test_what_the_fast_path_reads_is_what_the_standard_library_reads(text):
    try:
        expected = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        with pytest.raises(tomllib.TOMLDecodeError):
            _toml(text)
        return
    got = _toml(text)
    assert got.keys() == expected.keys()
    for k in got:  # NaN is not equal to itself; datetimes may carry another tzinfo class
        a, b = got[k], expected[k]
        assert repr(a) == repr(b) or a == b or (a != a and b != b), (text, a, b)
