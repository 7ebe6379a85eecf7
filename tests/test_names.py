"""Names from a map file reach a terminal escaped and cut short, and the generated C only as string
literals (issue #25: generated code and terminals)."""

import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from topotrack.errors import UnknownNodeError, printable
from topotrack.firmware.sources import c_string

from _cli import run_cli

HOSTILE = ["A\nerror: forged", "B\x1b[2J\x1b[31m", "C */ while(1); /*", "D\u202eevil", "E\r\x07", "F" * 100_000]

MAP = """name = {name}
nodes = [ {{ name = {a}, x = 0.0, y = 0.0 }}, {{ name = {b}, x = 1.0, y = 0.0 }}, {{ name = "Z", x = 1.0, y = 1.0 }} ]
[[edges]]
id = {e}
start = {a}
end = {b}
forward_weight = 1.0
backward_weight = 1.0
[[edges]]
id = "T2"
start = {b}
end = "Z"
forward_weight = 1.0
backward_weight = 1.0
"""


def toml_str(s: str) -> str:
    return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}" for c in s) + '"'


def hostile_map(tmp_path, name, a, b, e="T1") -> Path:
    f = tmp_path / "hostile.toml"
    f.write_text(MAP.format(name=toml_str(name), a=toml_str(a), b=toml_str(b), e=toml_str(e)), encoding="utf-8")
    return f


def assert_clean(p):
    for stream in (p.stdout, p.stderr):
        assert not re.search(r"[\x00-\x08\x0b-\x1f\x7f\x9b\u202e]", stream), repr(stream[:300])
        assert not any(line.startswith("error: forged") for line in stream.splitlines())
        assert all(len(line) < 3000 for line in stream.splitlines())


@pytest.mark.slow
@pytest.mark.parametrize("name", HOSTILE)
def test_no_command_prints_a_name_raw(tmp_path, name):
    f = hostile_map(tmp_path, name, name, "K" + name[:3], e="E" + name[:50])
    a = name
    for args in (
        ["plan", f, a, "Z", "--no-memory"],
        ["trajectory", f, a, "Z"],
        ["map", "validate", f],
        ["run", f, a, "Z", "--no-memory", "--mode", "kinematic"],
        ["plan", f, "nowhere" + name, "Z"],
        ["map", "show", f, "--png", tmp_path / "m.png"],
        ["firmware", f, a, "Z", "--out", tmp_path / "fw"],
        ["memory", "show", name],
    ):
        assert_clean(run_cli(*args))


@given(st.text())
def test_printable_escapes_every_control_character_and_keeps_the_rest(text):
    shown = printable(text, 10**6)
    assert shown.isprintable() or shown == ""
    if text.isprintable():
        assert shown == text


def test_a_long_name_is_cut_in_messages():
    err = UnknownNodeError("m", "x" * 100_000, ["a", "b"])
    assert len(str(err)) < 200


def _c_unescape(literal: str) -> bytes:
    body, out, i = literal[1:-1], bytearray(), 0
    while i < len(body):
        if body[i] == "\\":
            if body[i + 1] in '"\\?':
                out.append(ord(body[i + 1]))
                i += 2
            else:
                out.append(int(body[i + 1 : i + 4], 8))
                i += 4
        else:
            out.append(ord(body[i]))
            i += 1
    return bytes(out)


@given(st.text())
def test_a_c_string_literal_holds_exactly_the_name_and_nothing_else(text):
    lit = c_string(text)
    assert _c_unescape(lit) == text.encode("utf-8")
    inner = lit[1:-1].replace("\\\\", "").replace('\\"', "")
    assert '"' not in inner and "\n" not in lit and "??" not in lit


def test_hostile_names_compile_into_firmware_that_runs_as_a_plain_one(tmp_path):
    """A name that closes a C comment builds (-Werror) into a controller that steps as the same map's
    with plain names does."""
    from topotrack.firmware import FIRMWARE_SIM, generate
    from topotrack.firmware.host import HostController, host_compiler
    from topotrack.maps import load_map
    from topotrack.missions.options import MissionOptions
    from topotrack.robot import load_profile

    if host_compiler() is None:
        pytest.skip("no C compiler (apt-get install gcc)")
    name = "C */ while(1); /*\n#error forged \\"
    opts = MissionOptions(sim=FIRMWARE_SIM)
    heads = []
    for d, (n, a) in {"plain": ("m", "A"), "evil": (name, name)}.items():
        m = load_map(hostile_map(tmp_path, n, a, "B"))
        fp = generate(m, a, "Z", opts, load_profile(), tmp_path / d)
        for gen in ("tt_plan.c", "tt_plan.h"):
            code = re.sub(r'"(?:[^"\\]|\\.)*"', '""', (tmp_path / d / gen).read_text())
            assert "while(1)" not in code and "#error" not in code
        with HostController(fp) as ctl:
            heads.append(
                [
                    tuple(getattr(h, f) for f, _ in h._fields_)
                    for h in (ctl.step(200, 200, 0, k, k) for k in range(0, 400, 4))
                ]
            )
    assert heads[0] == heads[1]
