"""The installed command, as a user runs it: one definition for every test that launches it."""

import subprocess
import sys
from pathlib import Path

#: the ``topotrack`` the test extra installed beside this interpreter
EXE = Path(sys.executable).parent / "topotrack"


def run_cli(*args, rc: int | None = None, timeout: float = 600, **kw) -> subprocess.CompletedProcess:
    """``topotrack ARGS…`` run as a user runs it (text in and out, both streams captured; ``kw`` as
    :func:`subprocess.run`'s: ``cwd``, ``env``, ``input``). It never ends in a traceback; ``rc``: the exit
    status it must end with. ``timeout`` [s] only stops a hang."""
    p = subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, timeout=timeout, **kw)
    assert "Traceback" not in p.stderr, p.stderr
    if rc is not None:
        assert p.returncode == rc, (p.returncode, p.stdout, p.stderr)
    return p
