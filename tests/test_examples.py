"""The top-level names a user needs, ``import topotrack`` staying light, and the numbered examples run as a user
runs them."""

import subprocess
import sys
from pathlib import Path

import pytest

import topotrack

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("0*_*.py"))


def test_import_topotrack_loads_neither_numba_nor_matplotlib():
    code = "import sys, topotrack; print('numba' in sys.modules, 'matplotlib' in sys.modules, len(topotrack.__all__))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[:2] == ["False", "False"] and int(out[2]) > 15


def test_every_exported_name_resolves_to_its_one_home():
    for name in topotrack.__all__:
        value = getattr(topotrack, name)
        assert value is not None, name
    assert topotrack.load_map is __import__("topotrack.maps.io", fromlist=["load_map"]).load_map
    with pytest.raises(AttributeError):
        topotrack.no_such_name  # noqa: B018


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_the_numbered_examples_run(path, tmp_path):
    assert len(EXAMPLES) >= 4
    p = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() and "Traceback" not in p.stderr
    assert list(tmp_path.iterdir()) == []  # an example writes nothing
