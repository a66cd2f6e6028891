"""Benchmark: start-up of a plain ``suwave ingest FILE`` against Python's own start-up, in the same run.

A fresh interpreter runs, best of :data:`N` each (on a shared machine the minimum is the least disturbed
figure):

* ``python -c pass`` (the interpreter alone) and ``python -c "import numpy"`` (the one heavy import a
  reader of numeric files cannot avoid): the references;
* ``python -m suwave_analysis ingest sample_logs/impact/drop_01.csv`` (a 512 Hz drop CSV, 732 rows): the
  command a new user types first.

It prints the wall times, the ratios to both references, and the verdict against the targets: at most
:data:`TARGET_S` s absolute (the issue's figure for the 2-core machine) and at most :data:`TARGET_RATIO` times
the numpy import (the same figure as a ratio, so that it travels between machines). ``suwave ingest``
imports neither pandas, scipy, numba nor pyarrow for a small file (``docs/ingest.md``, "Start-up").

Run: ``python benchmarks/bench_startup.py [n]``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
N = int(sys.argv[1]) if len(sys.argv) > 1 else 7
TARGET_S = 0.35  #: ``suwave ingest FILE`` wall time on the 2-core machine [s]
TARGET_RATIO = 3.5  #: ... as a multiple of ``python -c "import numpy"`` measured in the same run
FILE = ROOT / "sample_logs" / "impact" / "drop_01.csv"


def _best(args: list[str], n: int = N) -> float:
    env = dict(os.environ, PYTHONPATH=str(ROOT), SUWAVE_PROGRESS="0")
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(args, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    py = sys.executable
    bare = _best([py, "-c", "pass"])
    numpy = _best([py, "-c", "import numpy"])
    ingest = _best([py, "-m", "suwave_analysis", "ingest", str(FILE)])
    heavy = subprocess.run([py, "-c", "import sys; from suwave_analysis.cli import main; main(['ingest', sys.argv[1]]);"
                            " print(sorted(m for m in ('pandas', 'scipy', 'numba', 'pyarrow', 'matplotlib', 'pint')"
                            " if m in sys.modules))", str(FILE)], cwd=ROOT, capture_output=True, text=True,
                           env=dict(os.environ, PYTHONPATH=str(ROOT))).stdout.strip().splitlines()[-1]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"start-up, best of {N} (load average {load:.1f} on {os.cpu_count()} cores)")
    print(f"  python -c pass                 {bare * 1e3:7.0f} ms")
    print(f"  python -c 'import numpy'       {numpy * 1e3:7.0f} ms")
    print(f"  suwave ingest {FILE.name:<16} {ingest * 1e3:7.0f} ms  = {ingest / bare:.1f} x bare python, "
          f"{ingest / numpy:.2f} x the numpy import")
    print(f"  heavy modules imported by it: {heavy}")
    ok_abs, ok_ratio = ingest <= TARGET_S, ingest / numpy <= TARGET_RATIO
    print(f"  target <= {TARGET_S:g} s: {'met' if ok_abs else 'MISSED'}; "
          f"<= {TARGET_RATIO:g} x the numpy import: {'met' if ok_ratio else 'MISSED'}")
    return 0 if ok_ratio else 1


if __name__ == "__main__":
    sys.exit(main())
