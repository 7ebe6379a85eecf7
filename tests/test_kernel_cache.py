"""The kernel's on-disk cache follows its sources: an edit to any kernel module is compiled afresh.

numba's own cache checks only the file of the function it loads (numba issue 1833), so a
cached caller would keep running an edited callee's old code; the kernel caches in a directory
keyed by a hash of all its sources instead (``topotrack.numba_cache``).
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import topotrack
from topotrack.numba_cache import cache_dir, sources_hash
from topotrack.simulation import kernel

pytestmark = pytest.mark.slow  # cold compiles in fresh processes

_KERNEL_DIR = Path(kernel.__file__).parent


def _run(code: str, pythonpath: Path, cache: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(pythonpath), "TOPOTRACK_CACHE_DIR": str(cache)}
    env.pop("NUMBA_CACHE_DIR", None)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_every_kernel_function_caches_under_the_hash_of_the_kernel_sources():
    assert kernel.CACHE_DIR == cache_dir(_KERNEL_DIR)
    assert kernel.CACHE_DIR.name == f"kernel-{sources_hash(_KERNEL_DIR)}"
    for fn in (
        kernel.run_batch,
        kernel.step._advance,
        kernel.state.load,
        kernel.motor.motor_step,
        kernel.faults.ground_speed,
        kernel.locate,
        kernel.mix_seeds,
    ):
        assert Path(fn._cache._cache_path).is_relative_to(kernel.CACHE_DIR), fn


def test_no_compiled_function_of_the_kernel_package_caches_outside_it():
    """Every module of the package, the firmware's plant included, is imported under the keyed cache: a
    module imported later would cache in its ``__pycache__`` and keep stale machine code after an edit
    to a module it calls (numba issue 1833)."""
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    seen = 0
    for info in pkgutil.iter_modules([str(_KERNEL_DIR)]):
        module = importlib.import_module(f"{kernel.__name__}.{info.name}")
        for fn in vars(module).values():
            if isinstance(fn, CPUDispatcher) and fn.__module__ == module.__name__ and fn._cache._cache_path:
                assert Path(fn._cache._cache_path).is_relative_to(kernel.CACHE_DIR), (info.name, fn)
                seen += 1
    assert seen > 50
    assert {"move", "sense", "log", "end"} <= set(vars(kernel.plant))


def test_the_hash_changes_with_any_module(tmp_path):
    pkg = tmp_path / "kernel"
    shutil.copytree(_KERNEL_DIR, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    before = sources_hash(pkg)
    assert before == sources_hash(_KERNEL_DIR)
    motor = pkg / "motor.py"
    motor.write_text(motor.read_text() + "\n# an edit\n")
    assert sources_hash(pkg) != before


_DRIVE = textwrap.dedent("""
    import json
    from topotrack.maps import build_map
    from topotrack.maps.track import TrackPath
    from topotrack.planning.routes import plan_route
    from topotrack.planning.trajectory import plan_trajectory
    from topotrack.simulation import SimConfig, simulate
    import topotrack.simulation.kernel as K
    m = build_map("line", [("A", 0.0, 0.0), ("B", 1.0, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (1, 0)])])
    r = simulate(plan_trajectory([(0.0, 0.0), (1.0, 0.0)]), TrackPath.from_route(m, plan_route(m, "A", "B")),
                 config=SimConfig(max_time_s=1.0, record_every_s=None).with_controller(stall_after_s=None), k_r=0.0)
    print(json.dumps({"distance_m": float(r.distance_m[0]),
                      "cache": str(K.CACHE_DIR), "file": K.__file__}))
""")


def _edited(tmp_path: Path, code: str, module: str, old: str, new: str) -> tuple[dict, dict]:
    """Run ``code`` on a copy of the package twice (compiled, then loaded from the cache), replace ``old``
    by ``new`` in kernel ``module`` and run it again: (the first run's output, the edited one's)."""
    src = tmp_path / "src"
    shutil.copytree(Path(topotrack.__file__).parent, src / "topotrack", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    first = _run(code, src, cache)
    assert _run(code, src, cache) == first  # loaded from the cache: the same run
    path = src / "topotrack" / "simulation" / "kernel" / module
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    edited = _run(code, src, cache)
    assert edited["cache"] != first["cache"]
    return first, edited


def test_an_edit_to_a_callee_module_reaches_the_cached_time_loop(tmp_path):
    """Drive 1 s, edit ``faults.ground_speed`` (which ``step.py`` calls) in a copy of the package to
    halve every wheel's speed, drive again: the cached time loop must not serve the old code."""
    first, edited = _edited(
        tmp_path, _DRIVE, "faults.py", "    return (wheel + bias) * grip\n", "    return 0.5 * (wheel + bias) * grip\n"
    )
    assert first["file"].startswith(str(tmp_path / "src"))
    assert abs(edited["distance_m"] - 0.5 * first["distance_m"]) < 1e-9, (first, edited)


_PLANT = textwrap.dedent("""
    import json
    from topotrack.maps import build_map
    from topotrack.maps.track import TrackPath
    from topotrack.planning.routes import plan_route
    from topotrack.planning.trajectory import plan_trajectory
    from topotrack.simulation import SimConfig
    from topotrack.simulation.kernel import plant
    from topotrack.simulation.prepare import obstacle_rows, prepare
    import topotrack.simulation.kernel as K
    m = build_map("line", [("A", 0.0, 0.0), ("B", 1.0, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (1, 0)])])
    pr = prepare(plan_trajectory([(0.0, 0.0), (1.0, 0.0)]), TrackPath.from_route(m, plan_route(m, "A", "B")),
                 config=SimConfig(mode="dynamic", schedule="odometry", record_every_s=None))
    tables = (obstacle_rows([[]]), pr.ds_table, pr.cov_table)
    st = plant.new_state(pr.rp, pr.streams, tuple(pr.k_init[0]), pr.path)
    for _ in range(1000):  # 1 s at a fixed duty, as the firmware in the loop would drive it
        plant.sense(pr.sp, pr.rp, pr.path, pr.plan, tables, st)
        plant.move(pr.sp, pr.rp, pr.path, pr.plan, tables, st, 150.0, 150.0)
    print(json.dumps({"distance_m": float(st[0]["distance_m"]), "cache": str(K.CACHE_DIR)}))
""")


def test_an_edit_to_the_motor_reaches_the_firmware_plant(tmp_path):
    """The hardware-in-the-loop plant calls the time loop's phases under the same keyed cache: edit
    ``motor.motor_step`` in a copy of the package to halve the rotor's speed, and the plant, loaded
    from the cache a moment before, drives the edited motor."""
    first, edited = _edited(tmp_path, _PLANT, "motor.py", "    return cur2, w2\n", "    return cur2, 0.5 * w2\n")
    assert first["distance_m"] > 0.1
    assert edited["distance_m"] < 0.8 * first["distance_m"], (first, edited)


_COMPILED = textwrap.dedent("""
    import json
    from numba.core import event
    from topotrack.maps import build_map
    from topotrack.maps.track import TrackPath
    from topotrack.planning.routes import plan_route
    from topotrack.planning.trajectory import plan_trajectory
    from topotrack.simulation import SimConfig, simulate
    import topotrack.simulation.kernel as K
    m = build_map("line", [("A", 0.0, 0.0), ("B", 1.0, 0.0)], [("T1", "A", "B", 1.0, 1.0, [(0, 0), (1, 0)])])
    with event.install_recorder("numba:compile") as rec:
        simulate(plan_trajectory([(0.0, 0.0), (1.0, 0.0)]), TrackPath.from_route(m, plan_route(m, "A", "B")),
                 config=SimConfig(schedule="odometry", max_time_s=1.0))
    print(json.dumps({"compiled": sorted({e.data["dispatcher"].py_func.__name__ for _, e in rec.buffer}),
                      "cache": str(K.CACHE_DIR)}))
""")


def test_a_run_compiles_only_the_parts_it_uses(tmp_path):
    """A kinematic run on the odometry schedule with the thesis' P law and no search compiles none of the
    motors, speed loops, timed kinematic step, other line laws or search (``start.variant``)."""
    compiled = set(_run(_COMPILED, Path(topotrack.__file__).parent.parent, tmp_path / "cache")["compiled"])
    assert {"run_batch", "perceive", "control", "act", "roll", "count_ticks"} <= compiled
    unused = {
        "motor_step",
        "motors",
        "_speed_loops",
        "pi_duty",
        "window_speeds",
        "_kinematic_timed",
        "line_law",
        "_kalman",
        "recover",
        "search",
    }
    assert not compiled & unused, compiled & unused
