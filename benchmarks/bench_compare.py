"""Speed of the comparison layer against what it is built on, measured in the same run.

* residual of a takeoff ComparisonProblem (3 trials, 18 marker channels each): a cache miss (new model
  values: one simulation per trial) and a cache hit (only nuisance values change: no simulation), as
  ratios to the raw ``TakeoffModel.simulate`` of the same trials;
* the same for impact;
* ``noise_floor`` against a Savitzky–Golay residual estimator (scipy), and ``ljung_box`` against an FFT
  autocorrelation (``scipy.signal.correlate``), on 100 000 samples.

Run: ``python benchmarks/bench_compare.py`` (or ``python benchmarks/run.py``).
"""

from __future__ import annotations

import tempfile

import numpy as np
from scipy import signal as sps

from _timing import best_of


def _problem_bench(kind: str, n_trials: int = 3) -> None:
    from suwave_analysis.compare.problem import ComparisonProblem
    from suwave_analysis.ingest.campaign import load_trials
    from suwave_analysis.synth import make_campaign

    with tempfile.TemporaryDirectory() as d:
        make_campaign(d, kind, n_trials, seed=1)
        trials = load_trials([d])
    prob = ComparisonProblem(trials, kind, fit=["T_ss"] if kind == "takeoff" else ["C_V"])
    v0 = prob.initial_values()
    name = "T_ss" if kind == "takeoff" else "C_V"
    counter = [0]

    def miss() -> None:
        counter[0] += 1
        prob.residual(dict(v0, **{name: v0[name] * (1 + 1e-6 * counter[0])}))

    nuis = next(k for k in v0 if ":" in k and prob.params[k].vary)

    def hit() -> None:
        counter[0] += 1
        prob.residual(dict(v0, **{nuis: v0[nuis] + 1e-9 * counter[0]}))

    model = prob.model
    if kind == "takeoff":
        sims = [lambda m=m: model.simulate(m.base_values, t_end=m._t_end, t_eval=np.arange(0, m._t_end + 5e-4, 1e-3))
                for m in prob.measurements]
    else:
        sims = [lambda m=m: model.simulate(m.base_values, m.nuisance["v0"].value, t_end=m._t_end)
                for m in prob.measurements]
    miss(); hit()  # warm up (compiled kernels)
    t_sim = best_of(lambda: [s() for s in sims], 5)
    t_miss, t_hit = best_of(miss, 5), best_of(hit, 5)
    t_fit = best_of(lambda: ComparisonProblem(trials, kind).fit(), n=1)
    print(f"{kind}: {prob.n_residuals} residuals; simulate {t_sim * 1e3:.2f} ms; residual miss {t_miss * 1e3:.2f} ms "
          f"(x{t_miss / t_sim:.2f} of simulate), hit {t_hit * 1e3:.3f} ms (x{t_hit / t_sim:.3f}); "
          f"nuisance-only fit incl. set-up {t_fit:.2f} s")


def _stats_bench() -> None:
    from suwave_analysis.signals.noise import noise_floor
    from suwave_analysis.compare.residuals import ljung_box

    rng = np.random.default_rng(0)
    x = np.sin(np.linspace(0, 50, 100_000)) + 0.01 * rng.standard_normal(100_000)
    t_nf = best_of(lambda: noise_floor(x), 5)
    t_sg = best_of(lambda: np.std(x - sps.savgol_filter(x, 21, 3)), 5)
    print(f"noise_floor: {t_nf * 1e3:.2f} ms, savgol residual std (scipy) {t_sg * 1e3:.2f} ms, ratio x{t_nf / t_sg:.2f}; "
          f"estimates {noise_floor(x):.5f} vs {np.std(x - sps.savgol_filter(x, 21, 3)):.5f} (true 0.01000)")
    e = rng.standard_normal(100_000)

    def direct() -> float:
        ec = e - e.mean()
        c = sps.correlate(ec, ec, mode="full", method="fft")[e.size:e.size + 20] / np.sum(ec ** 2)
        return float(e.size * (e.size + 2) * np.sum(c ** 2 / (e.size - np.arange(1, 21))))

    t_lb = best_of(lambda: ljung_box(e, lags=20), 5)
    t_ref = best_of(direct, 5)
    print(f"ljung_box (20 lags): {t_lb * 1e3:.2f} ms, scipy FFT-correlate reference {t_ref * 1e3:.2f} ms, "
          f"ratio x{t_lb / t_ref:.3f}; Q {ljung_box(e, lags=20).q:.3f} vs {direct():.3f}")


if __name__ == "__main__":
    _problem_bench("takeoff")
    _problem_bench("impact")
    _stats_bench()
