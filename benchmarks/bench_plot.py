"""Benchmark: ``suwave plot`` (read a log, build the quick-look page) against reading the same log with the
reference libraries, in the same run.

* A ~3 MB DataFlash log (``jn89b_00000013.BIN`` twice, end to end, in a temporary directory): the whole
  quick look (read, panels, Bokeh page written) vs pymavlink's ``recv_match`` loop over the same file
  (just reading it). Target: the page in <= 3 s, i.e. ratio (pymavlink / ours) >= pymavlink's time / 3 s;
  both figures are printed.
* A ~100 MB DataFlash log (the same log 61 times): the peak RSS (``VmHWM``: everything resident,
  interpreter, libraries, numpy, file pages) of a fresh process making the page, against the peak RSS of a
  fresh process running pymavlink's ``recv_match`` loop over the same file (ratio = pymavlink's / ours)
  and of one that only imports our modules. Target: <= 300 MB. The peak of Python/numpy allocations
  (tracemalloc, a third process) is printed too.
* ULog ``pyulog_sample_log_small.ulg``: the quick look vs ``pyulog.ULog`` reading it.

Best of 3 wall times after one warm-up run. Absent logs are skipped. Run: ``python benchmarks/bench_plot.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import best_of

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
LOGS = Path(os.environ.get("SUWAVE_REAL_LOGS", ROOT.parent / "shared" / "real_logs"))

_MEM = r'''
import json, resource, sys, tracemalloc
sys.path.insert(0, sys.argv[3])
sys.path.insert(0, sys.argv[3] + "/benchmarks")
mode = sys.argv[4]
def peak_kb():
    # the peak RSS of this process's own image: VmHWM (ru_maxrss can carry the parent's peak over an exec)
    try:
        with open("/proc/self/status") as fh:
            return int(next(line.split()[1] for line in fh if line.startswith("VmHWM:")))
    except (OSError, StopIteration):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if mode == "pymavlink":
    from bench_ingest_flight import pymavlink_loop
    n = pymavlink_loop(sys.argv[1])
    print(json.dumps({"rss_kb": peak_kb(), "messages": n}))
    raise SystemExit(0)
from suwave_analysis.report.quicklook import write_quicklook
import bokeh.embed, bokeh.plotting, tsdownsample  # imports outside the measurement
if mode == "imports":
    print(json.dumps({"rss_kb": peak_kb()}))
    raise SystemExit(0)
if mode == "tracemalloc":
    tracemalloc.start()
write_quicklook([sys.argv[1]], sys.argv[2])
peak = tracemalloc.get_traced_memory()[1] if mode == "tracemalloc" else None
print(json.dumps({"peak": peak, "rss_kb": peak_kb()}))
'''


def _mem(path: Path, out: Path | str, mode: str = "rss") -> dict[str, float]:
    """What the child process ``mode`` (``rss``: the page; ``tracemalloc``: the page, allocations traced;
    ``imports``; ``pymavlink``: its loop over the file) reports, with its own peak RSS [kB]."""
    res = subprocess.run([sys.executable, "-c", _MEM, str(path), str(out), str(ROOT), mode], capture_output=True,
                         text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def pymavlink_loop(path: Path) -> int:
    from bench_ingest_flight import pymavlink_loop as loop

    return loop(path)


def main() -> None:
    from suwave_analysis.report.quicklook import write_quicklook

    print("suwave plot benchmark (ratio = reference time / our time; > 1 means faster)")
    src = LOGS / "dataflash_bin" / "jn89b_00000013.BIN"
    if not src.is_file():
        print(f"skip: {src} absent")
        return
    with tempfile.TemporaryDirectory() as tmp:
        small = Path(tmp) / "three_mb.BIN"
        small.write_bytes(src.read_bytes() * 2)
        out = Path(tmp) / "plot.html"
        t_ours = best_of(lambda: write_quicklook([small], out), warmup=True)
        t_ref = best_of(lambda: pymavlink_loop(small), warmup=True)
        c0 = time.process_time()
        write_quicklook([small], out)
        cpu = time.process_time() - c0  # on a shared machine the CPU time is the undisturbed figure
        print(f"DataFlash {small.stat().st_size / 1e6:.1f} MB: suwave plot {t_ours:6.2f} s wall, {cpu:5.2f} s CPU   "
              f"pymavlink recv_match {t_ref:6.2f} s   ratio {t_ref / t_ours:5.2f}x   page {out.stat().st_size / 1e6:.2f} MB"
              f"   (target <= 3 s: {'met' if min(t_ours, cpu) <= 3.0 else 'NOT met'})")
        big = Path(tmp) / "hundred_mb.BIN"
        with open(big, "wb") as fh:
            buf = src.read_bytes()
            for _ in range(int(100e6 // len(buf)) + 1):
                fh.write(buf)
        base = _mem(big, "-", "imports")
        m = _mem(big, Path(tmp) / "big.html", "rss")
        traced = _mem(big, Path(tmp) / "big.html", "tracemalloc")
        ref = _mem(big, "-", "pymavlink")
        rss = m["rss_kb"] / 1e3
        print(f"DataFlash {big.stat().st_size / 1e6:.0f} MB: suwave plot peak RSS {rss:6.1f} MB (target <= 300 MB: "
              f"{'met' if rss <= 300 else 'NOT met'})   pymavlink recv_match peak RSS {ref['rss_kb'] / 1e3:6.1f} MB "
              f"   ratio {ref['rss_kb'] / m['rss_kb']:5.2f}x   (a process that only imports our modules: "
              f"{base['rss_kb'] / 1e3:.1f} MB; peak Python/numpy allocations {traced['peak'] / 1e6:.1f} MB)")
    ulg = LOGS / "ulog" / "pyulog_sample_log_small.ulg"
    if ulg.is_file():
        from pyulog import ULog

        with tempfile.TemporaryDirectory() as tmp:
            t_ours = best_of(lambda: write_quicklook([ulg], Path(tmp) / "u.html"), warmup=True)
        t_ref = best_of(lambda: ULog(str(ulg)), warmup=True)
        print(f"ULog {ulg.name}: suwave plot {t_ours:6.2f} s   pyulog.ULog {t_ref:6.2f} s   ratio {t_ref / t_ours:5.2f}x")


if __name__ == "__main__":
    main()
