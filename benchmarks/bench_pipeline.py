"""Pipeline scale-out: 40 trials with 1 and with 2 local worker processes, and the per-task overhead.

Workload: 40 synthetic thrust-stand logs (``synth.make_campaign``), each fitted by the real per-trial
thrust step (docs/model.md §1.3, ``fit.thrust.fit_thrust``) through ``run_pipeline`` on a ``LocalCluster``
with ``n`` processes of one thread (the cluster is started and warmed up before timing, so the figures
are the run itself; ``--force`` semantics, no cache). The pooled fit is a single task whatever the worker
count; it is timed separately. Overhead per task = (wall time − time spent inside tasks) / tasks, on the
1-worker run, i.e. what the scheduler, serialisation and the runner add to each task.

Prints the speed-up 1 -> 2 workers (target >= 1.7x) against the reference: the same per-trial work done
in a plain serial loop in this process.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

N_TRIALS = 40
REPEATS = 2
HEAVY = 10  # the "analysis-sized" workload: the real thrust fit done HEAVY times per trial (~0.3-0.5 s)


def heavy_fit(trials, settings):
    """The real per-trial thrust fit, repeated: a per-trial cost the size of a comparison, not of I/O."""
    from suwave_analysis.pipeline import get_step
    fit = get_step("thrust", "fit").trial
    for _ in range(HEAVY - 1):
        fit(trials, settings)
    return fit(trials, settings)


def _pipeline(root: Path, pooled: bool) -> Path:
    p = root / ("pooled.toml" if pooled else "trials.toml")
    p.write_text('[pipeline]\nname = "bench"\n[inputs]\npaths = ["camp"]\n[thrust.fit]\n[report]\nfigures = false\n',
                 encoding="utf-8")
    return p


def main() -> None:
    from suwave_analysis.ingest.campaign import load_trials
    from suwave_analysis.pipeline import Step, get_step
    from suwave_analysis.synth import make_campaign

    root = Path(tempfile.mkdtemp(prefix="bench_pipeline_"))
    make_campaign(root / "camp", "thrust", N_TRIALS, seed=7)
    real = get_step("thrust", "fit")

    # reference: the same per-trial work in a serial loop, no Dask
    t0 = time.perf_counter()
    trials = load_trials([root / "camp"])
    for t in trials:
        real.trial([t], {})
    serial = time.perf_counter() - t0

    for label, fn in (("real thrust fit (~40 ms/trial)", real.trial),
                      (f"analysis-sized trials (thrust fit x{HEAVY})", heavy_fit)):
        print(f"--- {label}")
        _scale(root, Step("thrust", "fit", trial=fn, requires=real.requires), real, serial if fn is real.trial
               else None)


def _scale(root, per_trial_only, real, serial):
    from distributed import Client, LocalCluster

    from suwave_analysis.ingest.campaign import load_trials
    from suwave_analysis.pipeline import register_step, run_pipeline

    if serial is None:
        t0 = time.perf_counter()
        for t in load_trials([root / "camp"]):
            per_trial_only.trial([t], {})
        serial = time.perf_counter() - t0
    walls: dict[int, float] = {}
    overhead = None
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                          silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("suwave_analysis.fit.thrust"))  # imports/JIT off the clock
            register_step(per_trial_only)
            try:
                best = float("inf")
                for rep in range(REPEATS):
                    t0 = time.perf_counter()
                    res = run_pipeline(_pipeline(root, False), out=root / f"out{n}", client=client, force=True,
                                       catalogue="none", progress=False)
                    wall = time.perf_counter() - t0
                    assert res.exit_code == 0, res.failures
                    if wall < best:
                        best, best_res = wall, res
            finally:
                register_step(real)
            walls[n] = best
            steps = best_res.results["steps"]
            share = sum(s["cpu_s"] for s in steps) / max(sum(s["elapsed_s"] for s in steps), 1e-9)
            print(f"workers={n}: CPU share the tasks got while running: {100 * share:.0f} % "
                  "(100 % = a free core each; less = other processes on the machine)")
            if n == 1:
                inside = sum(s["elapsed_s"] for s in best_res.results["steps"]) + \
                    sum(t["load_s"] or 0.0 for t in best_res.results["trials"])
                n_tasks = len(best_res.results["steps"]) + 2 * len(best_res.results["trials"])  # load + meta
                overhead = (best - inside) / n_tasks
            t0 = time.perf_counter()
            res = run_pipeline(_pipeline(root, True), out=root / f"pooled{n}", client=client, force=True,
                               catalogue="none", progress=False)
            pooled_wall = time.perf_counter() - t0
            pooled_s = [s["elapsed_s"] for s in res.results["steps"] if s["scope"] == "pooled"][0]
            print(f"workers={n}: {N_TRIALS} trials {best:.2f} s (best of {REPEATS}); the real thrust.fit step with its pooled fit "
                  f"{pooled_wall:.2f} s (pooled task {pooled_s:.2f} s); load average {os.getloadavg()[0]:.1f}")
    speedup = walls[1] / walls[2]
    print(f"serial loop in-process (reference, no Dask): {serial:.2f} s for {N_TRIALS} trials")
    print(f"ratio vs serial loop: 1 worker {serial / walls[1]:.2f}x, 2 workers {serial / walls[2]:.2f}x")
    print(f"speed-up 1 -> 2 workers: {speedup:.2f}x (target >= 1.7x) {'OK' if speedup >= 1.7 else 'BELOW TARGET'}")
    print(f"scheduler overhead per task: {1e3 * overhead:.1f} ms (1-worker run; {os.cpu_count()} CPUs)")


if __name__ == "__main__":
    main()
