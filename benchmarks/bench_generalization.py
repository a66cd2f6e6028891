"""Generalization benchmark of ``suwave diagnose`` (issue 13, item 5): campaigns it cannot be tuned to.

Each campaign hides ONE effect drawn at random from a parametric family (``benchmarks/_families.py``:
force laws ``c x^a v^b |v|^k`` with random exponents and signs, random hinge torques in angle and rate,
resonances 5-80 Hz with zeta 0.02-0.3, sensor gain / drift / low-pass of random order, rotors of random
order and shape, time-varying thrust), at a strength of U(2, 10) x the sensor noise, with trial-to-trial
variation (±0.5° initial body angle, ±1 % thrust per trial, ±1 % drop speed), written in the real
formats (Vicon CSV or ROS 2 MCAP takeoffs, accelerometer CSV drops, 1 kHz and RCbenchmark stand logs)
with realistic noise and no command times in the sidecars. Clean campaigns have the variation only.
Every campaign is diagnosed in the default configuration (the library equivalent of
``suwave diagnose DIR --model KIND --json -``: ``diagnose(load_trials_for([DIR], KIND), model=KIND)``).

Scoring (fixed before any tuning):

* a family that the catalogue describes (``Drawn.names``): right only when the TOP verdict
  ``missing_effect`` is one of those names (never through ``tied_with``, never by substring);
* a family named nowhere: right when a discovered term is on the ladder's best model and the error
  after it is <= 1.2x the noise floor;
* clean campaigns: a false positive is any status other than ``clean``.

Printed: hit rate with its 95 % Wilson interval (overall, per kind, per family), false positives,
the error after (``remaining_over_noise``: median, 90th percentile, fraction <= 1.2) and the time per
campaign (median, max; per kind also the CPU seconds of the process and its pool workers, which the load
of a shared machine does not inflate).

SEED RANGES (fixed before any tuning; the lock-box is evaluated ONCE, at the end, by the coordinator):

* dev: hidden effects 1000-1199, clean 2000-2039;
* lock-box: hidden effects 9000-9199, clean 9500-9539 (needs ``--lockbox``).

The kind of campaign ``seed`` is ``("takeoff", "impact", "thrust")[seed % 3]``.

Usage::

    python benchmarks/bench_generalization.py [--set dev|lockbox] [--limit N] [--offset K] [--kinds ...]
        [--clean-only | --no-clean] [--rows rows.jsonl] [--workdir DIR]

``--rows`` appends one JSON line per campaign (so a long run can be resumed and summarised:
``--summarise rows.jsonl``).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _families import family_sampler, write_campaign  # noqa: E402

KINDS = ("takeoff", "impact", "thrust")
SEEDS = {"dev": (range(1000, 1200), range(2000, 2040)), "lockbox": (range(9000, 9200), range(9500, 9540))}
EXPLAINED = 1.2  #: a discovered term counts when the error after it is at most this x the noise floor


def kind_of(seed: int) -> str:
    return KINDS[seed % 3]


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished children (a shared machine's load inflates wall time,
    not CPU time)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def run_one(seed: int, clean: bool, workdir: Path) -> dict[str, Any]:
    """Write, diagnose and score one campaign."""
    from suwave_analysis.compare.diagnose import diagnose
    from suwave_analysis.compare.problem import load_trials_for

    kind = kind_of(seed)
    drawn, _ = (None, None) if clean else family_sampler(kind, seed)
    out = workdir / f"c{seed}"
    t0 = time.perf_counter()
    write_campaign(out, kind, drawn, seed)
    t_write = time.perf_counter() - t0
    row: dict[str, Any] = {"seed": seed, "kind": kind, "clean": clean,
                           "family": "clean" if drawn is None else drawn.family,
                           "names": [] if drawn is None else list(drawn.names),
                           "values": {} if drawn is None else drawn.values,
                           "info": {} if drawn is None else drawn.info,
                           "ratio": None if drawn is None else drawn.ratio, "write_s": t_write}
    t0, c0 = time.perf_counter(), _cpu_s()
    try:
        d = diagnose(load_trials_for([out], kind), model=kind).to_dict()
    except Exception as exc:  # noqa: BLE001 - a crash is a miss, recorded with its reason
        row.update(error=f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0, cpu_s=_cpu_s() - c0,
                   hit=False, false_positive=clean, status=None, remaining_over_noise=None)
        return row
    row["seconds"] = time.perf_counter() - t0
    row["cpu_s"] = _cpu_s() - c0
    v = d["verdict"]
    best = d["ladder"][-1]["effects"] if d["ladder"] else []
    row.update(verdict=v["missing_effect"], status=d.get("status"), remaining_over_noise=d.get("remaining_over_noise"),
               baseline_over_noise=d["baseline"]["rms_over_noise"], best_model=best, tied_with=v["tied_with"],
               discovered=[t["term"] for t in d["discovered"] if t.get("significant")])
    row.update(score(row, drawn))
    return row


def score(row: dict[str, Any], drawn: Any) -> dict[str, Any]:
    """Hit / false positive by the rules of the module docstring."""
    if drawn is None:
        return {"hit": None, "false_positive": row["status"] != "clean"}
    if drawn.names:
        return {"hit": row["verdict"] in drawn.names, "false_positive": False}
    rem = row["remaining_over_noise"]
    disc = any(str(e).startswith("discovered:") for e in row["best_model"])
    return {"hit": bool(disc and rem is not None and rem <= EXPLAINED), "false_positive": False}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    hidden = [r for r in rows if not r["clean"]]
    clean = [r for r in rows if r["clean"]]

    def rate(rs: list[dict[str, Any]]) -> dict[str, Any]:
        k = sum(bool(r["hit"]) for r in rs)
        lo, hi = wilson(k, len(rs))
        return {"hits": k, "n": len(rs), "rate": k / len(rs) if rs else math.nan, "wilson95": [lo, hi]}

    rem = np.array([r["remaining_over_noise"] for r in hidden if r.get("remaining_over_noise") is not None], float)
    secs = np.array([r["seconds"] for r in rows if "seconds" in r], float)

    def timing(rs: list[dict[str, Any]]) -> dict[str, float]:
        wall = np.array([r["seconds"] for r in rs if "seconds" in r], float)
        cpu = np.array([r["cpu_s"] for r in rs if r.get("cpu_s") is not None], float)
        return {"median": float(np.median(wall)) if wall.size else math.nan,
                "max": float(wall.max()) if wall.size else math.nan,
                "cpu_median": float(np.median(cpu)) if cpu.size else math.nan,
                "cpu_max": float(cpu.max()) if cpu.size else math.nan}
    return {
        "overall": rate(hidden),
        "by_kind": {k: rate([r for r in hidden if r["kind"] == k]) for k in KINDS if any(r["kind"] == k for r in hidden)},
        "by_family": {f: rate([r for r in hidden if f"{r['kind']}/{r['family']}" == f])
                      for f in sorted({f"{r['kind']}/{r['family']}" for r in hidden})},
        "false_positives": {"count": sum(bool(r["false_positive"]) for r in clean), "n": len(clean),
                            "seeds": [r["seed"] for r in clean if r["false_positive"]]},
        "error_after": {"median": float(np.median(rem)) if rem.size else math.nan,
                        "p90": float(np.percentile(rem, 90)) if rem.size else math.nan,
                        "fraction_le_1.2": float(np.mean(rem <= EXPLAINED)) if rem.size else math.nan},
        # hidden effects the default configuration cannot see (baseline within 1.1x the noise floor: the
        # model's fitted parameters and the per-trial nuisances absorb them); they count as misses
        "hidden_at_noise_floor": [r["seed"] for r in hidden if (r.get("baseline_over_noise") or 0.0) <= 1.1],
        "seconds": {"median": float(np.median(secs)) if secs.size else math.nan,
                    "max": float(secs.max()) if secs.size else math.nan},
        # wall and CPU seconds per kind (CPU: this process and its pool workers; the load of a shared
        # machine inflates the wall time only)
        "seconds_by_kind": {k: timing([r for r in rows if r["kind"] == k]) for k in KINDS
                            if any(r["kind"] == k for r in rows)},
        "errors": [(r["seed"], r["error"]) for r in rows if r.get("error")],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", choices=sorted(SEEDS), default="dev")
    ap.add_argument("--lockbox", action="store_true", help="confirm a lock-box run (once, at the end)")
    ap.add_argument("--limit", type=int, default=None, help="at most N hidden-effect campaigns")
    ap.add_argument("--offset", type=int, default=0, help="skip the first K seeds of the range")
    ap.add_argument("--clean-limit", type=int, default=None, help="at most N clean campaigns")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--seeds", default=None, help="explicit comma-separated seeds (within the chosen set)")
    ap.add_argument("--no-clean", action="store_true")
    ap.add_argument("--clean-only", action="store_true")
    ap.add_argument("--rows", type=Path, default=None, help="append one JSON line per campaign")
    ap.add_argument("--summarise", type=Path, default=None, help="only summarise a rows file")
    ap.add_argument("--workdir", type=Path, default=None)
    a = ap.parse_args(argv)
    if a.summarise:
        rows = [json.loads(ln) for ln in a.summarise.read_text().splitlines() if ln.strip()]
        print(json.dumps(summarise(rows), indent=1))
        return 0
    if a.set == "lockbox" and not a.lockbox:
        ap.error("the lock-box range is evaluated once, at the end: add --lockbox to confirm")
    hidden_r, clean_r = SEEDS[a.set]
    kinds = set(a.kinds.split(","))
    if a.seeds:
        wanted = [int(s) for s in a.seeds.split(",")]
        bad = [s for s in wanted if s not in hidden_r and s not in clean_r]
        if bad:
            ap.error(f"seeds {bad} are not in the {a.set} set")
        plan = [(s, s in clean_r) for s in wanted]
    else:
        hid = [s for s in hidden_r if kind_of(s) in kinds][a.offset:][: a.limit]
        cln = [s for s in clean_r if kind_of(s) in kinds][: a.clean_limit]
        plan = ([] if a.clean_only else [(s, False) for s in hid]) + ([] if a.no_clean else [(s, True) for s in cln])
    work = a.workdir or Path(tempfile.mkdtemp(prefix="suwave_gen_"))
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    for seed, clean in plan:
        row = run_one(seed, clean, work)
        rows.append(row)
        print(f"{seed} {row['kind']:<8} {row['family']:<12} names={','.join(row['names']) or '-':<30} "
              f"verdict={row.get('verdict')} status={row.get('status')} rem={row.get('remaining_over_noise')} "
              f"hit={row.get('hit')} fp={row.get('false_positive')} {row.get('seconds', 0):.1f}s"
              f" (cpu {row.get('cpu_s', 0):.1f}s)"
              + (f" ERROR {row['error']}" if row.get("error") else ""), flush=True)
        if a.rows:
            with a.rows.open("a", encoding="utf-8") as fh:
                fh.write(json.dumps(row, default=float) + "\n")
    print(json.dumps(summarise(rows), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
