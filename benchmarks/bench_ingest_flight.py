"""Benchmark: flight-log ingest against the reference libraries, on the same files in the same run.

* DataFlash ``jn89b_00000013.BIN``: the columnar decoder (``_dataflash_columnar.decode_columns``) and the
  full ingest (SI tables) vs pymavlink's ``recv_match`` loop (bare, and with ``to_dict()`` per message so
  that it also produces the values). Target: decoder >= 10x the bare loop.
* tlog ``ardusub_small.tlog`` / ``uavlogviewer_vtol.tlog``: ingest vs ``mavutil.mavlink_connection`` +
  ``recv_match`` loop. Target: >= 1x.
* MCAP ``prismax_demo_joint_states.mcap``: ingest vs ``mcap`` ``make_reader(..., decoder_factories=[ROS 2])
  .iter_decoded_messages()``. Target: >= 0.9x.
* ULog ``pyulog_sample_log_small.ulg``: ingest vs ``pyulog.ULog`` (the ingest is pyulog plus tables).
* Peak memory of each ingest over the file size (target < 5), from tracemalloc (Python/numpy allocations)
  in a fresh subprocess.

Best of 3 wall times (after one warm-up run that pays the imports). A file that is absent is skipped.
Run: ``python benchmarks/bench_ingest_flight.py``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

from _timing import best_of

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
LOGS = Path(os.environ.get("SUWAVE_REAL_LOGS", ROOT.parent / "shared" / "real_logs"))


def pymavlink_loop(path: Path, to_dict: bool = False) -> int:
    from pymavlink import mavutil

    quiet = io.StringIO()
    with contextlib.redirect_stderr(quiet), contextlib.redirect_stdout(quiet):
        conn = mavutil.mavlink_connection(str(path))
        n = 0
        while True:
            m = conn.recv_match()
            if m is None:
                break
            if to_dict:
                m.to_dict()
            n += 1
    return n


def mcap_loop(path: Path) -> int:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as fh:
        return sum(1 for _ in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages())


_MEM = r'''
import sys, tracemalloc, json
sys.path.insert(0, sys.argv[2])
from suwave_analysis import ingest
ingest.read(sys.argv[1])  # imports and first-use caches outside the measurement
tracemalloc.start()
rec = ingest.read(sys.argv[1])
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps({"peak": peak}))
'''


def peak_ratio(path: Path) -> float:
    out = subprocess.run([sys.executable, "-c", _MEM, str(path), str(ROOT)], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["peak"] / path.stat().st_size


def row(label: str, ours: float, ref: float, target: str) -> None:
    print(f"{label:<58s} ours {ours * 1e3:8.1f} ms   ref {ref * 1e3:8.1f} ms   ratio {ref / ours:6.2f}x"
          f"   (target {target})")


def main() -> None:
    from suwave_analysis import ingest
    from suwave_analysis.ingest._dataflash_columnar import decode_columns

    print("flight-log ingest benchmark (ratio = reference time / our time; > 1 means faster)")
    mem: dict[str, float] = {}
    p = LOGS / "dataflash_bin" / "jn89b_00000013.BIN"
    if p.is_file():
        buf = p.read_bytes()
        t_dec = best_of(lambda: decode_columns(buf), warmup=True)
        t_ing = best_of(lambda: ingest.read(p), warmup=True)
        t_loop = best_of(lambda: pymavlink_loop(p), warmup=True)
        t_dict = best_of(lambda: pymavlink_loop(p, to_dict=True), n=1, warmup=True)
        row(f"DataFlash {p.name}: columnar decoder vs recv_match", t_dec, t_loop, ">= 10x")
        row(f"DataFlash {p.name}: columnar decoder vs recv_match+to_dict", t_dec, t_dict, "-")
        row(f"DataFlash {p.name}: full ingest (SI tables) vs recv_match", t_ing, t_loop, "-")
        mem[p.name] = peak_ratio(p)
    else:
        print(f"skip: {p} absent")
    for name in ("ardusub_small.tlog", "uavlogviewer_vtol.tlog"):
        p = LOGS / "tlog" / name
        if not p.is_file():
            print(f"skip: {p} absent")
            continue
        t_ing = best_of(lambda: ingest.read(p), warmup=True)
        t_loop = best_of(lambda: pymavlink_loop(p), warmup=True)
        row(f"tlog {name}: ingest vs mavutil recv_match", t_ing, t_loop, ">= 1x")
        mem[name] = peak_ratio(p)
    p = LOGS / "mcap" / "prismax_demo_joint_states.mcap"
    if p.is_file():
        t_ing = best_of(lambda: ingest.read(p), warmup=True)
        t_ref = best_of(lambda: mcap_loop(p), warmup=True)
        row(f"MCAP {p.name}: ingest vs iter_decoded_messages", t_ing, t_ref, ">= 0.9x")
        mem[p.name] = peak_ratio(p)
    else:
        print(f"skip: {p} absent")
    p = LOGS / "ulog" / "pyulog_sample_log_small.ulg"
    if p.is_file():
        from pyulog import ULog

        t_ing = best_of(lambda: ingest.read(p), warmup=True)
        t_ref = best_of(lambda: ULog(str(p)), warmup=True)
        row(f"ULog {p.name}: ingest vs pyulog.ULog", t_ing, t_ref, "~1x (pyulog inside)")
        mem[p.name] = peak_ratio(p)
    for name, r in mem.items():
        print(f"peak memory / file size  {name:<40s} {r:5.2f}   (target < 5)")


if __name__ == "__main__":
    main()
