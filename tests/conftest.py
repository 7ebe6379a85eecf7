import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

os.environ.setdefault("MPLBACKEND", "Agg")

settings.register_profile("default", deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", parent=settings.get_profile("default"), derandomize=True)
# the fuzzing run on demand: `HYPOTHESIS_PROFILE=long make test` (tests with their own bounds run 20× longer)
settings.register_profile("long", parent=settings.get_profile("default"), max_examples=3000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "default"))

DATA = Path(__file__).parent / "data"


@pytest.fixture(autouse=True)
def _private_route_memory(tmp_path, monkeypatch):
    """No test touches the user's real route memory."""
    monkeypatch.setenv("TOPOTRACK_MEMORY", str(tmp_path / "route_memory.sqlite3"))


@pytest.fixture(autouse=True)
def _own_folder(tmp_path, monkeypatch):
    """Every test runs in a folder of its own: what a command writes by default never lands in the checkout."""
    monkeypatch.chdir(tmp_path)


def pytest_collection_modifyitems(config, items):
    """A Ray test is a slow one too (``make test-fast`` deselects ``slow``)."""
    for item in items:
        if item.get_closest_marker("ray") is not None:
            item.add_marker(pytest.mark.slow)


@pytest.fixture
def data_dir() -> Path:
    return DATA
