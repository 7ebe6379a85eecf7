"""Where compiled code is cached on disk: a directory keyed by the sources of its package.

numba's own cache checks only the source file of the function it loads (numba issue 1833): a
cached time loop keeps running the old motor model after an edit to ``motor.py`` alone. Every
function of a compiled package (the simulation kernel, the map file scanner) is therefore cached
in a directory named after a hash of all the package's sources, so an edit to any of them
compiles the whole package afresh.

The base directory is ``$TOPOTRACK_CACHE_DIR`` if set, else ``$NUMBA_CACHE_DIR/topotrack`` if
numba was told where to cache, else the user cache folder (``platformdirs``). Where that folder
cannot be written, numba's own cache locations apply.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Iterator
from pathlib import Path

import platformdirs

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["sources_hash", "cache_dir", "keyed_cache"]


def sources_hash(package_dir: Path) -> str:
    """A hash of every ``*.py`` file of ``package_dir`` (names and contents), 16 hex digits."""
    h = hashlib.sha256()
    for p in sorted(package_dir.glob("*.py")):
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_dir(package_dir: Path) -> Path:
    """The cache directory of the package's current sources."""
    base = os.environ.get("TOPOTRACK_CACHE_DIR")
    if not base:
        numba_dir = os.environ.get("NUMBA_CACHE_DIR")
        if numba_dir:
            base = os.path.join(numba_dir, "topotrack")
        else:
            base = platformdirs.user_cache_dir("topotrack")
    return Path(base) / "numba" / f"{package_dir.name}-{sources_hash(package_dir)}"


@contextlib.contextmanager
def keyed_cache(package_dir: Path) -> Iterator[Path]:
    """While the package's modules are imported (their ``@njit(cache=True)`` decorators run),
    point numba's cache at :func:`cache_dir`; numba reads the setting at decoration time."""
    from numba.core import config

    path = cache_dir(package_dir)
    try:
        path.mkdir(parents=True, exist_ok=True)
        usable = os.access(path, os.W_OK | os.X_OK)
    except OSError:
        usable = False
    if not usable:  # no writable cache folder: numba's own choice (it warns and compiles every time)
        yield path
        return
    old = config.CACHE_DIR
    config.CACHE_DIR = str(path)
    try:
        yield path
    finally:
        config.CACHE_DIR = old
