"""The installed command, as a user runs it: one definition for every test that launches it."""

import sys
from pathlib import Path

#: the ``topotrack`` the test extra installed beside this interpreter
EXE = Path(sys.executable).parent / "topotrack"
