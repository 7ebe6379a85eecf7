"""The YAML event builder (maps/parse.py, used where libyaml is installed) reads every document as PyYAML's
safe loader with the repeated-key rule does: the same data, of the same types, or the same error."""

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from topotrack.errors import MapFileError
from topotrack.maps import parse

pytestmark = pytest.mark.skipif(
    parse._FastLoader is None, reason="PyYAML has no libyaml here (pip install pyyaml with libyaml)"
)

#: scalars whose reading depends on YAML 1.1's rules: octal, sexagesimal, booleans, null, merge keys,
#: dates, exponents without a dot, underscores
TRICKY = [
    "0_8",
    "012",
    "0o12",
    "0x1F",
    "1_000",
    "1:20",
    "1:20.5",
    "1e3",
    "1.0e+3",
    "1.5e-07",
    ".5",
    "-.5",
    "1.",
    "-0.0",
    "+1",
    "+1.5",
    ".inf",
    "-.Inf",
    ".nan",
    "yes",
    "No",
    "on",
    "OFF",
    "y",
    "n",
    "true",
    "False",
    "~",
    "null",
    "NULL",
    "",
    "<<",
    "=",
    "2001-12-14",
    "2001-12-14t21:59:43.10-05:00",
    "E17",
    "n0_5",
    "0",
    "-0",
    "00",
    "007",
    "9" * 30,
    "1.2.3",
    "a: b",
    "#x",
    "- x",
    "!x",
    "&a",
    "'q'",
    '"d"',
    "x y",
    "é",
]

scalar_text = st.sampled_from(TRICKY) | st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=6)


@st.composite
def _documents(draw):
    """Texts of a few levels of block and flow maps and lists whose scalars are written plain, quoted or
    tagged, with repeated keys, anchors, complex keys and extra documents now and then."""

    def node(depth):
        kind = draw(
            st.sampled_from(["scalar", "scalar", "map", "list", "flowmap", "flowlist"] if depth < 3 else ["scalar"])
        )
        if kind == "scalar":
            s = draw(scalar_text)
            style = draw(st.sampled_from(["plain", "plain", "plain", "single", "double", "tag"]))
            if style == "single":
                return "'" + s.replace("'", "''") + "'"
            if style == "double":
                return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'
            if style == "tag":
                return draw(st.sampled_from(["!!str ", "!!float ", "!!int ", "! ", "&a "])) + s
            return s
        items = [(node(depth + 1), node(depth + 1)) for _ in range(draw(st.integers(0, 3)))]
        if kind == "flowmap":
            return "{" + ", ".join(f"{k}: {v}" for k, v in items) + "}"
        if kind == "flowlist":
            return "[" + ", ".join(v for _, v in items) + "]"
        pad = "  " * (depth + 1)
        if kind == "map":
            return "".join(f"\n{pad}{k}: {v}" for k, v in items) or "{}"
        return "".join(f"\n{pad}- {v}" for _, v in items) or "[]"

    text = node(0)
    if draw(st.booleans()):
        text = "\n".join(f"{draw(scalar_text)}: {node(1)}" for _ in range(draw(st.integers(1, 4))))
    if draw(st.integers(0, 9)) == 0:
        text += "\n---\n" + node(0)
    return text


def _read(text, builder: bool):
    """parse_text's answer: its data, or its one-line error."""

    def refuse(_text):
        raise parse._NotPlain

    with pytest.MonkeyPatch.context() as mp:
        if not builder:
            mp.setattr(parse, "_yaml_plain", refuse)
        try:
            return repr(parse.parse_text(text, "yaml", "t.yaml"))
        except MapFileError as err:
            return f"MapFileError: {err}"


@settings(max_examples=1500, deadline=None)
@example("a: 1\nb: [1.5, '2', x, {c: ~}]")
@example("a: 1\na: 2")
@example("1: a\n1.0: b")
@example("? [1]\n: 2")
@example("!!float ")
@given(_documents())
def test_the_event_builder_reads_what_the_safe_loader_reads(text):
    assert _read(text, builder=True) == _read(text, builder=False), text


def test_a_map_document_is_built_from_events_not_loaded_again(monkeypatch):
    text = "name: m\nnodes:\n- {name: A, x: 0.0, y: 1}\nedges: []\n"
    monkeypatch.setattr(parse, "_FastLoader", None)  # only the event builder could read it now...
    assert parse._yaml_plain(text) == {"name": "m", "nodes": [{"name": "A", "x": 0.0, "y": 1}], "edges": []}
    with pytest.raises(parse._NotPlain):
        parse._yaml_plain("a: 1\na: 2")  # ...and a repeated key is left to the loader, which names it
