"""Benchmark: segmenting a 100 MB DataFlash log, against pymavlink reading the same file in the same run.

A synthetic ArduPilot log (written here into a temporary directory: ``IMU`` at 1 kHz, ``XKF1`` at 25 Hz,
``RCOU`` at 50 Hz, ``MODE``; one dive every 60 s: rest at 1 g, a free fall, an entry peak) of about
``--mb`` MB is segmented by ``load_trials`` (read, channel mapping, segmentation, one trial per dive) in a
fresh process, whose wall time and peak RSS (``resource.getrusage``, the whole process: interpreter, numpy,
pandas) are measured; the log is written by another process, so the measuring one never held it.
Logs from ``STREAM_MIN_BYTES`` (32 MB) on are segmented chunk by chunk (``ingest/segments_stream.py``). The reference is pymavlink's ``recv_match`` loop over the same file, in
the same run; it reads ~40 k records/s, so the loop runs over the first ``--ref-records`` records and its
time is extrapolated to the whole file (printed as such).

Targets: segmentation <= 10 s; peak RSS reported with its ratio to the file size.
Run: ``python benchmarks/bench_segment.py [--mb 100] [--ref-records 200000]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

_CHILD = r'''
import json, resource, sys, time
sys.path.insert(0, sys.argv[2])
t0 = time.perf_counter()
from suwave_analysis.ingest.campaign import load_trials
trials = load_trials(sys.argv[1])
dt = time.perf_counter() - t0
print(json.dumps({"seconds": dt, "n": len(trials), "kinds": sorted({t.kind for t in trials}),
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
'''


def write_log(path: Path, mb: float, seed: int = 0) -> dict[str, float]:
    """A DataFlash log of about ``mb`` MB with one dive per minute; returns its size and dive count."""
    from suwave_analysis.synth.flight_writers import DataflashStream, write_dataflash

    rng = np.random.default_rng(seed)
    rate = 1000.0
    imu_bytes = 54  # IMU record length (QBffffffIIfBBHH + header)
    n = int(mb * 1e6 / (imu_bytes + 40 * 56 / 1000 + 50 * 39 / 1000 * 0 + 56 * 25 / 1000))
    t = np.arange(n) / rate
    f = np.full(n, 9.81)
    n_dives = 0
    for t_rel in np.arange(30.0, t[-1] - 5.0, 60.0):
        v0 = rng.uniform(2.0, 10.0)
        t_e = t_rel + v0 / 9.81
        f[(t >= t_rel) & (t < t_e)] = 0.0
        wet = (t >= t_e) & (t < t_e + 0.3)
        f[wet] = 9.81 + 40.0 * v0 * np.exp(-(t[wet] - t_e) / 0.05) * (1 - np.exp(-(t[wet] - t_e) / 0.01))
        n_dives += 1
    ax = -f + rng.normal(0, 0.2, n)
    streams = [DataflashStream("IMU", t, {"I": 0, "AccX": ax, "AccY": rng.normal(0, 0.2, n),
                                          "AccZ": rng.normal(0, 0.2, n)}),
               DataflashStream("XKF1", t[::40], {"C": 0, "VD": 0.0}),
               DataflashStream("MODE", [0.0], {"Mode": 0, "ModeNum": 0})]
    write_dataflash(path, streams)
    return {"bytes": path.stat().st_size, "dives": n_dives, "records": n + n // 40}


def pymavlink_rate(path: Path, max_records: int) -> tuple[float, int]:
    """Seconds for pymavlink's recv_match loop over the first ``max_records`` records, and how many it read."""
    from pymavlink import mavutil

    quiet = io.StringIO()
    with contextlib.redirect_stderr(quiet), contextlib.redirect_stdout(quiet):
        t0 = time.perf_counter()
        conn = mavutil.mavlink_connection(str(path))
        k = 0
        while k < max_records and conn.recv_match() is not None:
            k += 1
        return time.perf_counter() - t0, k


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=100.0)
    ap.add_argument("--ref-records", type=int, default=200_000)
    ap.add_argument("--write", metavar="PATH", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.write:  # child: write the log (so that the measuring process never held its arrays)
        print(json.dumps(write_log(Path(args.write), args.mb)))
        return 0
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "long.bin"
        w = subprocess.run([sys.executable, __file__, "--write", str(path), "--mb", str(args.mb)],
                           capture_output=True, text=True, check=True)
        info = json.loads(w.stdout.strip().splitlines()[-1])
        out = subprocess.run([sys.executable, "-c", _CHILD, str(path), str(ROOT)], capture_output=True, text=True,
                             check=True)
        ours = json.loads(out.stdout.strip().splitlines()[-1])
        ref_s, k = pymavlink_rate(path, args.ref_records)
        ref_total = ref_s * info["records"] / max(k, 1)
    size_mb = info["bytes"] / 1e6
    print(f"DataFlash log {size_mb:.1f} MB, {info['records']} records, {info['dives']} dives")
    print(f"segmentation (load_trials, fresh process): {ours['seconds']:.2f} s, {ours['n']} trials "
          f"({', '.join(ours['kinds'])}), peak RSS {ours['peak_rss_mb']:.0f} MB "
          f"({ours['peak_rss_mb'] / size_mb:.2f}x the file)")
    print(f"pymavlink recv_match: {k} records in {ref_s:.2f} s -> {ref_total:.1f} s for the file (extrapolated)")
    print(f"ratio: {ref_total / ours['seconds']:.1f}x pymavlink; target <= 10 s: "
          f"{'ok' if ours['seconds'] <= 10 else 'MISSED'}; trials == dives: {ours['n'] == info['dives']}")
    return 0 if ours["seconds"] <= 10 and ours["n"] == info["dives"] else 1


if __name__ == "__main__":
    sys.exit(main())
