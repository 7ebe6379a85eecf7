"""Writing outputs safely: whole or not at all, and never over a file topotrack did not write.

The one rule for every output of every command:

- a **file** is written to a temporary name in its own folder and renamed over the target only
  when complete (:func:`atomic_file`); on any failure the target is as it was and the temporary
  file is gone. A named output file is replaced, as ``-o`` is by other tools;
- a **folder** (rosbag2, firmware project, reproduce report) is filled in a temporary folder
  beside it and moved into place when complete (:func:`atomic_folder`). An existing folder is
  written into only when it is empty or topotrack wrote everything in it: a marker file
  (:data:`MARKER`) lists the files it wrote, with their sizes and modification times, so a file
  somebody else put there or edited since is seen, and the folder is refused;
- missing parent folders are made, and removed again if the output then fails;
- all of this is checked **before any work** (:func:`check_outputs`), and two outputs of one
  command that name the same path (or one inside the other) are refused.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from .errors import OutputError, printable

__all__ = [
    "MARKER",
    "Output",
    "atomic_file",
    "atomic_folder",
    "atomic_text",
    "check_outputs",
    "check_folder",
    "default_file",
]

#: the marker file topotrack keeps in each output folder it writes: {"kind", "files": {name: [size, mtime_ns]}}
MARKER = ".topotrack-files.json"


@dataclass(frozen=True)
class Output:
    """One output path of a command, for :func:`check_outputs`: ``option`` names it in messages;
    ``kind`` is set for a folder output (``"rosbag2"``, ``"firmware"``, ``"reproduce"``, ...);
    ``extra`` names files in such a folder that the command's own tools make (a Makefile's build);
    ``folder`` marks a folder output that keeps its own record of what it holds (a sweep's)."""

    option: str
    path: Path | None
    kind: str | None = None
    force: bool = False
    extra: tuple[str, ...] = ()
    folder: bool = False


def default_file(name: str, suffix: str) -> Path:
    """A file name in the current folder made from a map's or run's ``name``: a name from a file
    may hold ``/``, ``..`` or markup, and must never pick where an output lands.

    >>> default_file("../../etc/x", ".png"), default_file("[/x]", ".png"), default_file("...", ".png")
    (PosixPath('etc_x.png'), PosixPath('x.png'), PosixPath('map.png'))
    """
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._-")[:120]
    return Path((stem or "map") + suffix)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _make_parents(folder: Path) -> list[Path]:
    """Make ``folder`` and its missing parents; returns those made, deepest first."""
    made = []
    f = folder
    while not f.exists() and f != f.parent:
        made.append(f)
        f = f.parent
    folder.mkdir(parents=True, exist_ok=True)
    return made


def _remove_made(made: Sequence[Path]) -> None:
    for f in made:
        try:
            f.rmdir()
        except OSError:
            break  # not empty after all (something else wrote there): leave it


@contextmanager
def atomic_file(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path in ``path``'s folder (same suffix, so writers that go by the suffix
    pick the right format); rename it over ``path`` when the block ends without error.

    >>> import tempfile; d = Path(tempfile.mkdtemp())
    >>> with atomic_file(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("whole")
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('whole', ['a.txt'])
    """
    path = Path(path)
    made = _make_parents(path.parent)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name[:80]}.", suffix=f".part{path.suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        # mkstemp makes the file 0600: give the output the mode any new file gets (or the old file's)
        os.chmod(tmp, path.stat().st_mode & 0o7777 if path.is_file() else 0o666 & ~_umask())
        yield tmp
        if tmp.is_dir() or not tmp.exists():
            raise OutputError(f"{printable(str(path))}: the writer did not write a file")
        os.replace(tmp, path)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
        _remove_made(made)
        raise


def atomic_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all; returns the path."""
    path = Path(path)
    with atomic_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def _listing(folder: Path) -> dict[str, list[int]]:
    out = {}
    for p in folder.iterdir():
        if p.name != MARKER:
            st = p.lstat()
            out[p.name] = [st.st_size, st.st_mtime_ns, int(p.is_dir())]
    return out


def _marker(folder: Path) -> dict | None:
    try:
        doc = json.loads((folder / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    ok = isinstance(doc, dict) and isinstance(doc.get("kind"), str) and isinstance(doc.get("files"), dict)
    return doc if ok else None


def _foreign(folder: Path, kind: str, extra: Iterable[str]) -> list[str]:
    """The entries of an existing ``folder`` that topotrack did not write as a ``kind`` output (or
    that changed since it did)."""
    listing = _listing(folder)
    if not listing:
        return []
    doc = _marker(folder)
    if doc is None or doc["kind"] != kind:
        return sorted(listing)
    ours, extra = doc["files"], set(extra)
    return sorted(
        n
        for n, (size, mtime, is_dir) in listing.items()
        if n not in extra and (n not in ours or list(ours[n])[:2] != [size, mtime] or is_dir)
    )


def check_folder(out: Output) -> None:
    """Refuse a folder output that holds files topotrack did not write (unless ``force``)."""
    path = out.path
    if path is None or not path.exists():
        return
    if not path.is_dir():
        raise OutputError(f"{out.option} {printable(str(path))}: is a file, not a folder")
    foreign = [] if out.force else _foreign(path, out.kind or "", out.extra)
    if foreign:
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        names = ", ".join(printable(n) for n in foreign[:3])
        raise OutputError(
            f"{out.option} {printable(str(path))}: the folder holds files topotrack did not write "
            f"there ({names}{more}); give an empty or new folder" + (" (or --force)" if out.kind == "firmware" else "")
        )


def _check_writable(out: Output) -> None:
    path, folder = out.path, out.folder or out.kind is not None
    assert path is not None
    label = f"{out.option} {printable(str(path))}"
    if str(path) == "":
        raise OutputError(f"{out.option}: an empty path")
    if not folder and path.is_dir():
        raise OutputError(f"{label}: is a folder; give a file name")
    parent = path if folder else path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{label}: {printable(str(parent))} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: cannot write in {printable(str(parent))} (permission denied)")
    if folder:
        here = Path.cwd().resolve()
        p = Path(os.path.abspath(path)).resolve()
        if p == here or p in here.parents:
            raise OutputError(f"{label}: is the current folder (or holds it); give a folder of its own")
    if out.kind is not None:
        check_folder(out)


def check_outputs(*outputs: Output) -> None:
    """Before any work: each output can be written (missing folders are made when it is), a folder
    output holds nothing topotrack did not write, and no two outputs name the same path or one
    lies inside the other. Raises :class:`OutputError` (one line)."""
    given = [o for o in outputs if o.path is not None]
    for o in given:
        _check_writable(o)
    seen: list[tuple[Path, Output]] = []
    for o in given:
        p = Path(os.path.abspath(o.path)).resolve()
        for q, other in seen:
            if p == q or q in p.parents or p in q.parents:
                how = "the same path" if p == q else "one inside the other"
                raise OutputError(
                    f"{other.option} {printable(str(other.path))} and {o.option} "
                    f"{printable(str(o.path))}: two outputs on {how}; give each its own"
                )
        seen.append((p, o))


def _write_marker(folder: Path, kind: str, previous: dict[str, list[int]]) -> None:
    doc = {"kind": kind, "files": previous | _listing(folder)}
    with atomic_file(folder / MARKER) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")


@contextmanager
def atomic_folder(out: Output, *, replace: bool = False, create: bool = True) -> Iterator[Path]:
    """Yield a temporary folder beside ``out.path`` (made empty, or not made at all with ``create``
    false, for writers that make their folder themselves); when the block ends without error,
    move its files into place. A new folder is one rename. Into an existing folder (which
    :func:`check_folder` accepts), each file is renamed over its old copy; with ``replace`` the old
    folder (all topotrack's) is swapped for the new one, so it holds exactly the new files.
    Files whose content did not change keep their old copy (a Makefile's build stays valid)."""
    assert out.path is not None and out.kind is not None
    _check_writable(out)
    path = Path(os.path.abspath(out.path))
    made = _make_parents(path.parent)
    holder = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name[:80]}.", suffix=".part"))
    stage = holder / (path.name or "out")  # a writer may name its files after its folder (rosbag2 does)
    try:
        if create:
            stage.mkdir()
        yield stage
        if not stage.is_dir():
            raise OutputError(f"{out.option} {printable(str(path))}: the writer did not write a folder")
        _publish(stage, path, out.kind, replace)
    except BaseException:
        shutil.rmtree(holder, ignore_errors=True)
        _remove_made(made)
        raise
    shutil.rmtree(holder, ignore_errors=True)


def _same(a: Path, b: Path) -> bool:
    if not (a.is_file() and b.is_file()) or a.stat().st_size != b.stat().st_size:
        return False
    return a.read_bytes() == b.read_bytes()


def _publish(stage: Path, path: Path, kind: str, replace: bool) -> None:
    if not path.exists() or (replace and any(path.iterdir())):
        _write_marker(stage, kind, {})
        if path.exists():  # an old output of ours: set it aside, move the new one in, then drop the old
            os.replace(path, Path(tempfile.mkdtemp(dir=stage.parent)) / "old")
        os.replace(stage, path)
        return
    doc = _marker(path)
    previous = dict(doc["files"]) if doc and doc["kind"] == kind else {}
    for p in sorted(stage.iterdir()):
        target = path / p.name
        if _same(p, target):
            continue
        if target.is_dir() and p.is_dir():
            shutil.rmtree(target)
        os.replace(p, target)
    _write_marker(path, kind, {k: v for k, v in previous.items() if (path / k).exists()})
