"""The plain-Python baseline of `topotrack bench` (kept here so it can be run and read on its own).

    .venv/bin/python bench/reference.py --seconds 1 --json

runs the simulator's kernel with ``NUMBA_DISABLE_JIT=1`` — the same model, interpreted by CPython —
on the benchmark's closed-loop case; see ``topotrack.bench.reference``.
"""

import os
import sys

if __name__ == "__main__":
    os.environ["NUMBA_DISABLE_JIT"] = "1"  # before numba is imported
    from topotrack.bench.reference import main

    raise SystemExit(main(sys.argv[1:]))
