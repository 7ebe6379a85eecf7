"""One rule for what a name given for a map or a robot profile means: a built-in, or a file.

A name with a path separator or a file suffix (``maps/mine.toml``, ``./factory``, ``robot.toml``)
is a path; a bare word (``factory``, ``asuro``) is a built-in — also when a file or folder of that
name is in the current folder (an ASURO owner's ``asuro/`` folder does not hide the built-in
robot); write ``./factory`` to read such a file. A ``Path`` object is always a path.

>>> is_bare("factory"), is_bare("./factory"), is_bare("mine.toml"), is_bare("maps/factory")
(True, False, False, False)
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["is_bare", "not_builtin"]


def is_bare(name: str | Path) -> bool:
    """``name`` names a built-in (a bare word: no separator, no suffix), not a file."""
    if isinstance(name, Path):
        return False
    s = str(name)
    return (
        bool(s)
        and "/" not in s
        and os.sep not in s
        and (os.altsep is None or os.altsep not in s)
        and Path(s).suffix == ""
        and s not in (".", "..")
    )


def not_builtin(kind: str, name: str, known: list[str], hint: str = "") -> str:
    """The message for a bare ``name`` that is no built-in ``kind``: the built-ins, and how to read a
    file or folder of that name if there is one here."""
    here = Path(name).exists()
    return f"{name!r} is not a built-in {kind} ({', '.join(known)}){hint}" + (
        f"; to read the {'folder' if Path(name).is_dir() else 'file'} {name!r} in this folder, give it as ./{name}"
        if here
        else ""
    )
