"""No command deletes, truncates or overwrites a file it did not write; every output is written whole
or not at all; two outputs of one command never share a path (issue #25, data loss)."""

import errno
import os
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from topotrack.cli.main import app
from topotrack.errors import OutputError
from topotrack.outputs import MARKER, Output, atomic_file, atomic_folder, check_outputs

from _cli import run_cli

pytest.importorskip("rosbags", reason="the ros extra is part of the test extra")
pytest.importorskip("foxglove", reason="the mcap extra is part of the test extra")


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def users_folder(tmp_path):
    d = tmp_path / "work"
    d.mkdir()
    (d / "thesis.tex").write_text("three years of work")
    (d / "data").mkdir()
    (d / "data" / "runs.csv").write_text("1,2,3\n")
    return d


@pytest.mark.parametrize("target", ["work", ".", ""])
def test_rosbag_never_empties_a_folder_it_did_not_write(users_folder, target):
    before = snapshot(users_folder)
    cwd = users_folder if target in (".", "") else users_folder.parent
    p = run_cli("run", "office", "M'", "B", "--no-memory", "--rosbag", target, cwd=cwd, rc=1)
    assert len(p.stderr.strip().splitlines()) == 1 and p.stdout == ""
    assert snapshot(users_folder) == before


def test_a_rosbag_of_ours_is_replaced_whole_and_nothing_is_left_beside_it(tmp_path):
    bag = tmp_path / "bags" / "b"
    run_cli("run", "office", "M'", "B", "--no-memory", "--rosbag", bag, rc=0)
    first = snapshot(bag)
    assert {"metadata.yaml", "b.mcap", MARKER} <= set(first)
    run_cli("run", "office", "M'", "B", "--no-memory", "--seed", "4", "--rosbag", bag, rc=0)
    assert set(snapshot(bag)) == set(first) and snapshot(bag) != first
    assert sorted(p.name for p in bag.parent.iterdir()) == ["b"]  # no temporary folder left
    (bag / "notes.txt").write_text("mine")
    run_cli("run", "office", "M'", "B", "--no-memory", "--rosbag", bag, rc=1)
    assert (bag / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize(
    "args",
    [
        ["--mcap", "X", "--foxglove-layout", "X"],
        ["--mcap", "X", "--rosbag", "X"],
        ["--png", "X.png", "--gif", "./X.png"],
        ["--rosbag", "X", "--png", "X/drawing.png"],
    ],
)
def test_two_outputs_on_one_path_are_refused_before_any_work(tmp_path, args):
    p = run_cli("run", "office", "M'", "B", "--no-memory", *args, cwd=tmp_path, rc=1)
    assert "two outputs" in p.stderr and p.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_map_export_refuses_one_path_for_two_formats(tmp_path):
    p = run_cli("map", "export", "factory", "--toml", tmp_path / "m", "--yaml", tmp_path / "m", rc=1)
    assert "two outputs" in p.stderr and list(tmp_path.iterdir()) == []


def test_outputs_in_missing_folders_are_made_and_checked_before_the_run(tmp_path):
    run_cli("run", "office", "M'", "B", "--no-memory", "--mcap", tmp_path / "a" / "b" / "run.mcap", rc=0)
    assert (tmp_path / "a" / "b" / "run.mcap").stat().st_size > 0
    (tmp_path / "file").write_text("x")
    p = run_cli("run", "office", "M'", "B", "--no-memory", "--mcap", tmp_path / "file" / "run.mcap", rc=1)
    assert "is a file, not a folder" in p.stderr and "simulating" not in p.stderr


def test_a_full_disk_while_writing_leaves_the_old_file_whole(tmp_path, monkeypatch):
    """The MCAP writer fails half-way (ENOSPC): the old file is untouched, one error line, exit 1."""
    import topotrack.export.mcap as mcap

    target = tmp_path / "run.mcap"
    runner = CliRunner()
    args = ["run", "office", "M'", "B", "--no-memory", "--mcap", str(target)]
    assert runner.invoke(app, args).exit_code == 0
    good = target.read_bytes()

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(target))

    monkeypatch.setattr(mcap, "_write_run", full)
    res = runner.invoke(app, args)
    assert res.exit_code == 1 and isinstance(res.exception, SystemExit)  # one error line, not a traceback
    assert target.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_firmware_never_overwrites_another_projects_files(tmp_path):
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "Makefile").write_text("all:\n\techo theirs\n")
    (theirs / "main.c").write_text("int main(void) { return 0; }\n")
    before = snapshot(theirs)
    p = run_cli("firmware", "factory", "B", "K", "--out", theirs, rc=1)
    assert "--force" in p.stderr and snapshot(theirs) == before
    ours = tmp_path / "ours"
    run_cli("firmware", "factory", "B", "K", "--out", ours, rc=0)
    run_cli("firmware", "factory", "B", "K", "--out", ours, "--precision", "high", rc=0)  # our own: rewritten
    (ours / "main.c").write_text((ours / "main.c").read_text() + "/* my change */\n")
    p = run_cli("firmware", "factory", "B", "K", "--out", ours, rc=1)
    assert "main.c" in p.stderr and "my change" in (ours / "main.c").read_text()
    run_cli("firmware", "factory", "B", "K", "--out", ours, "--force", rc=0)
    assert "my change" not in (ours / "main.c").read_text()


def test_a_failed_writer_leaves_neither_a_file_nor_a_folder(tmp_path):
    target = tmp_path / "new" / "deeper" / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic_file(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("cut")
    assert list(tmp_path.iterdir()) == []
    out = Output("--out", tmp_path / "f" / "g", kind="test")
    with pytest.raises(RuntimeError):
        with atomic_folder(out) as stage:
            (stage / "a").write_text("x")
            raise RuntimeError("cut")
    assert list(tmp_path.iterdir()) == []


def test_a_new_file_gets_the_usual_mode_and_an_old_file_keeps_its_own(tmp_path):
    with atomic_file(tmp_path / "a") as tmp:
        tmp.write_text("x")
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "a").stat().st_mode & 0o777 == 0o666 & ~umask
    os.chmod(tmp_path / "a", 0o640)
    with atomic_file(tmp_path / "a") as tmp:
        tmp.write_text("y")
    assert (tmp_path / "a").stat().st_mode & 0o777 == 0o640


_NAMES = st.sampled_from(["a", "b", "a/x", "./a", "a/../a", "b/c/d", "c"])


@settings(max_examples=200)
@given(st.lists(st.tuples(_NAMES, st.booleans()), min_size=2, max_size=4))
def test_colliding_outputs_are_found_however_they_are_spelt(tmp_path_factory, outs):
    """Fuzz: any two outputs that resolve to one path, or one inside the other, are refused."""
    base = tmp_path_factory.mktemp("c")
    given_ = [Output(f"--o{i}", base / name, kind="k" if folder else None) for i, (name, folder) in enumerate(outs)]
    resolved = [(base / name).resolve() for name, _ in outs]
    clash = any(p == q or p in q.parents or q in p.parents for i, p in enumerate(resolved) for q in resolved[:i])
    if clash:
        with pytest.raises(OutputError, match="two outputs"):
            check_outputs(*given_)
    else:
        check_outputs(*given_)
    assert list(base.iterdir()) == []


def test_a_map_name_never_picks_where_its_drawing_lands(tmp_path):
    """`map show` names its drawing after the map; a name read from a file is made a safe file name."""
    (tmp_path / "work").mkdir()
    f = tmp_path / "m.yaml"
    f.write_text(
        "name: ../../escape\nnodes:\n  - {name: A, x: 0.0, y: 0.0}\n  - {name: B, x: 1.0, y: 0.0}\n"
        "edges:\n  - {id: T1, start: A, end: B, forward_weight: 1.0, backward_weight: 1.0}\n"
    )
    run_cli("map", "show", f, cwd=tmp_path / "work", rc=0)
    assert sorted(p.name for p in (tmp_path / "work").iterdir()) == ["escape.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.yaml", "work"]
