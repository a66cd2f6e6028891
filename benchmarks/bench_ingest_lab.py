"""Benchmark: accelerometer CSV ingest vs ``pandas.read_csv(engine="pyarrow")`` on the same file.

Writes a 1,000,000-row 512 Hz accelerometer CSV (docs/model.md §6 layout: two ``#`` comment lines, header
``t_s,a_x [g],a_y [g],a_z [g]``) in a temporary directory, then reports, in the same run:

* best-of-3 wall time of ``suwave_analysis.ingest.read`` and of pandas/pyarrow, and the speed ratio
  (pandas time / our time; target >= 0.8);
* our peak memory relative to the file size (target < 3), measured in a fresh subprocess as the growth
  of the peak resident set (``VmHWM``) over the resident set just before reading (after every ingester
  module is imported), and, in another subprocess, the tracemalloc peak (Python/numpy allocations only).

Run: ``python benchmarks/bench_ingest_lab.py [n_rows]``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

N_ROWS = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
RATE = 512.0


def make_file(path: Path, n: int) -> None:
    rng = np.random.default_rng(7)
    t = np.arange(n) / RATE
    a = rng.normal(0.0, 0.05, (n, 3)) + [0.0, 0.0, 1.0]
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("# sample_rate_hz: 512\n# accel_range_g: 16\nt_s,a_x [g],a_y [g],a_z [g]\n")
        np.savetxt(fh, np.column_stack([t, a]), fmt=["%.7f", "%.5f", "%.5f", "%.5f"], delimiter=",")


def best_of_interleaved(fns, k: int = 3) -> tuple[list[float], list[float]]:
    """Best-of-k wall and CPU (all threads) time of each function, run in turns so that load from other
    processes hits all alike."""
    wall = [float("inf")] * len(fns)
    cpu = [float("inf")] * len(fns)
    for _ in range(k):
        for i, fn in enumerate(fns):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[i] = min(wall[i], time.perf_counter() - t0)
            cpu[i] = min(cpu[i], time.process_time() - c0)
    return wall, cpu


_MEM_SCRIPT = r"""
import json, resource, sys, tracemalloc
sys.path.insert(0, {root!r})
from suwave_analysis.ingest import read
import pyarrow.csv, pandas  # imports are not the reader's memory
from suwave_analysis.ingest import registry
registry.names()  # imports every registered ingester module (flight formats too) before the baseline
def status_kb(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1])
base = status_kb("VmRSS")
if sys.argv[1] == "rss":
    rec = read({path!r})
    peak_py = 0
else:  # tracemalloc inflates the RSS, so it runs in its own process
    tracemalloc.start()
    rec = read({path!r})
    _, peak_py = tracemalloc.get_traced_memory()
    tracemalloc.stop()
# VmHWM is this process image's peak RSS; ru_maxrss would carry the parent's peak across exec
peak = status_kb("VmHWM") or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"base_kb": base, "peak_kb": peak, "tracemalloc_peak_b": peak_py, "rows": len(rec.table("accel"))}}))
"""


def main() -> None:
    import pandas as pd

    from suwave_analysis.ingest import read

    with tempfile.TemporaryDirectory(prefix="bench_ingest_lab_") as tmp:
        path = Path(tmp) / "drop_1M.csv"
        t0 = time.perf_counter()
        make_file(path, N_ROWS)
        size = path.stat().st_size
        print(f"file: {N_ROWS} rows, {size / 1e6:.1f} MB (written in {time.perf_counter() - t0:.1f} s)")
        rec = read(path)
        assert len(rec.table("accel")) == N_ROWS
        ref = pd.read_csv(path, engine="pyarrow", skiprows=2)
        assert ref.shape == (N_ROWS, 4)
        np.testing.assert_allclose(rec.table("accel").columns["a_z"], ref["a_z [g]"].to_numpy() * 9.80665)
        (t_ours, t_pd), (c_ours, c_pd) = best_of_interleaved(
            [lambda: read(path), lambda: pd.read_csv(path, engine="pyarrow", skiprows=2)])
        ratio = t_pd / t_ours
        print(f"load average              : {os.getloadavg()[0]:8.2f}  ({os.cpu_count()} CPUs)")
        print(f"suwave ingest.read        : {t_ours * 1e3:8.1f} ms wall, {c_ours * 1e3:7.1f} ms CPU (best of 3)")
        print(f"pandas read_csv(pyarrow)  : {t_pd * 1e3:8.1f} ms wall, {c_pd * 1e3:7.1f} ms CPU (best of 3)")
        print(f"speed ratio (pandas/ours) : {ratio:8.2f}  (target >= 0.8) {'OK' if ratio >= 0.8 else 'MISSED'}; "
              f"CPU-time ratio {c_pd / c_ours:.2f}")
        mem = {}
        for mode in ("rss", "tracemalloc"):
            out = subprocess.run([sys.executable, "-c", _MEM_SCRIPT.format(root=str(ROOT), path=str(path)), mode],
                                 capture_output=True, text=True, check=True)
            mem[mode] = json.loads(out.stdout.strip().splitlines()[-1])
        grow = (mem["rss"]["peak_kb"] - mem["rss"]["base_kb"]) * 1024
        print(f"peak memory growth (RSS)  : {grow / 1e6:8.1f} MB = {grow / size:.2f} x file size  (target < 3) "
              f"{'OK' if grow / size < 3 else 'MISSED'}")
        py_peak = mem["tracemalloc"]["tracemalloc_peak_b"]
        print(f"tracemalloc peak          : {py_peak / 1e6:8.1f} MB = {py_peak / size:.2f} x file size "
              "(numpy/Python allocations only)")


if __name__ == "__main__":
    main()
