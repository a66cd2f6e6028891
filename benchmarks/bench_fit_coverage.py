"""Calibration of the thrust-fit intervals: how often the reported 95 % interval covers the truth.

Fits N (default 200) synthetic base logs of docs/model.md §1.3 (1 kHz, 0.02 N white noise, 0.05 N propeller
vibration at the rotor frequency, tare offset, step at 0.5 s; ``synth.sensors.thrust_stand`` with the
"realistic" noise preset), each with its own seed, and counts coverage of T_ss, tau and t0 by

* ``reported``: the intervals ``fit_thrust`` reports (raw tared signal + offset, spectral sandwich
  covariance: residual periodogram weighted by the Jacobian's spectrum);
* ``naive filtered``: the plain Jacobian interval of the paper procedure (fit of the filtered signal),
  shown to demonstrate why it is not used (correlated residuals and the filter's smear bias);
* ``block bootstrap`` (first 20 logs only, it is slow): moving-block residual bootstrap of the raw fit.

Pass band: the reported coverage must land in [90 %, 99 %] for every parameter (exit code 1 if not).
Speed: time per log of our full step fit (paper + raw fit) against scipy ``curve_fit`` of the filtered
signal alone, measured in the same run.

    python benchmarks/bench_fit_coverage.py [N] [N_IMPACT]

A second, ungated part fits N_IMPACT (default 20) synthetic series of 9 drops and reports how often the impact
fit's intervals (cluster-robust by drop, as reported; and HAC for contrast) cover C_B = 0.6 and C_V = 50.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy import optimize, signal

from suwave_analysis.fit import block_bootstrap
from suwave_analysis.fit.thrust import fit_thrust_step
from suwave_analysis.models.thrust import thrust_step
from suwave_analysis.synth.sensors import Noise, thrust_stand

TRUTH = {"T_ss": 8.5, "tau": 0.1, "t0": 0.05}


def base_log(seed: int):
    rng = np.random.default_rng([20261213, seed])
    return thrust_stand(lambda t: thrust_step(t, 8.5, 0.1, 0.05), noise=Noise(), rng=rng, duration_s=3.0)


def impact_coverage(n_sets: int) -> None:
    """Coverage of the impact global fit's intervals (default: cluster-robust by drop) and, for contrast, of
    the Newey-West (HAC) ones over ``n_sets`` synthetic series of 9 drops (2-10 m/s, 512 Hz, realistic
    accelerometer noise and bias, 0.01 m/s entry-speed error). Reported, not gated."""
    from suwave_analysis.data import Recording, Table
    from suwave_analysis.fit.impact import fit_impact
    from suwave_analysis.ingest.campaign import Trial
    from suwave_analysis.models.impact import ImpactModel
    from suwave_analysis.synth.sensors import accelerometer, drop_timeline

    model = ImpactModel()
    hits = {"C_B": 0, "C_V": 0}
    hits_hac = {"C_B": 0, "C_V": 0}
    errs = {"C_B": [], "C_V": []}
    truth = {"C_B": 0.6, "C_V": 50.0}
    for k in range(n_sets):
        rng = np.random.default_rng([7, k])
        trials = []
        for i, v0 in enumerate(np.linspace(2.0, 10.0, 9)):
            t_C = model.simulate(None, v0=float(v0)).t_C_s

            def force(t_rel, v0=float(v0), t_C=t_C):
                grid = np.unique(np.clip(np.append(np.asarray(t_rel, float), 0.0), 0.0, t_C))
                r = model.simulate(None, v0=v0, t_end=t_C, t_eval=grid)
                return np.interp(t_rel, r.t_s, r.specific_force_mps2)

            t, f, _ = drop_timeline(float(v0), force, t_C, rate_hz=512.0, t_phase=float(rng.random()))
            a, _ = accelerometer(f, decel_axis="+x", noise=Noise(), rng=rng, range_g=16.0)
            cols = {c: a[:, j] for j, c in enumerate(("a_x", "a_y", "a_z"))}
            rec = Recording(path=f"d{i}.csv", format="accel_csv", sha256="0" * 64,
                            tables={"accel": Table("accel", t, cols, {c: "m/s^2" for c in cols})})
            cfg = {"impact_velocity_mps": float(v0) + float(rng.normal(0, 0.01))}
            trials.append(Trial(path=rec.path, name=f"d{i}", kind="impact", recording=rec, config=cfg))
        res = fit_impact(trials).result
        # the same fit with the HAC covariance (recomputed from its Jacobian and residual)
        from suwave_analysis.fit.engine import _hac_meat
        from scipy import stats

        J, r = res.jac, res.residual
        A = np.linalg.pinv(J.T @ J)
        lags = int(np.ceil(4.0 * (r.size / 100.0) ** (2.0 / 9.0)))
        se_hac = np.sqrt(np.diag(A @ _hac_meat(J, r, lags) @ A * r.size / (r.size - J.shape[1])))
        tq = stats.t.ppf(0.975, r.size - J.shape[1])
        for j, (p_, tv) in enumerate(truth.items()):
            lo, hi = res.ci95[p_]
            hits[p_] += lo <= tv <= hi
            hits_hac[p_] += abs(res.values[p_] - tv) <= tq * se_hac[j]
            errs[p_].append(res.values[p_] / tv - 1)
    print(f"impact global-fit 95 % interval coverage over {n_sets} series of 9 drops (reported, not gated):")
    for p_ in truth:
        e = np.array(errs[p_])
        print(f"  {p_}: coverage {hits[p_] / n_sets:.2f} (cluster-robust, reported), {hits_hac[p_] / n_sets:.2f} "
              f"(HAC); relative error mean {e.mean():+.4f}, sd {e.std():.4f}, max |error| {np.abs(e).max():.4f}")


def main(n: int = 200, n_boot_logs: int = 20, n_impact: int = 20) -> int:
    cover = {"reported": {k: 0 for k in TRUTH}, "naive filtered": {k: 0 for k in TRUTH}}
    boot_cover = {k: 0 for k in TRUTH}
    err = {k: [] for k in TRUTH}
    t_ours = t_ref = 0.0
    sos = signal.butter(6, 8.0, btype="low", fs=1000.0, output="sos")
    for seed in range(n):
        t, _, T, _ = base_log(seed)
        t1 = time.perf_counter()
        st = fit_thrust_step(t, T, 0.5)
        t_ours += time.perf_counter() - t1
        # the reference: scipy curve_fit of the docs/model.md §1.3 procedure only
        t1 = time.perf_counter()
        sel = (t >= 0.2) & (t < 0.5)
        y = signal.sosfiltfilt(sos, T - T[sel].mean())
        w = t >= 0.4
        optimize.curve_fit(lambda tt, a, b, c: thrust_step(tt, a, b, c), t[w] - 0.5, y[w], p0=[8.0, 0.08, 0.03],
                           bounds=([0, 1e-4, -0.1], [100, 5, 0.5]))
        t_ref += time.perf_counter() - t1
        for k, truth in TRUTH.items():
            lo, hi = st.fit.ci95[k]
            cover["reported"][k] += lo <= truth <= hi
            lo, hi = st.paper.ci95[k]
            cover["naive filtered"][k] += lo <= truth <= hi
            err[k].append(st.fit.values[k] - truth)
        if seed < n_boot_logs:
            m = lambda v: v["offset"] + thrust_step(st.t_s, v["T_ss"], v["tau"], v["t0"])  # noqa: E731
            p = {k: (st.fit.values[k], lo_, hi_) for k, lo_, hi_ in
                 (("T_ss", 0.0, 100.0), ("tau", 1e-4, 5.0), ("t0", -0.1, 0.5))}
            p["offset"] = (st.fit.values["offset"], -np.inf, np.inf)
            b = block_bootstrap(m, st.raw_N, p, result=st.fit, n_boot=100, seed=seed)
            for k, truth in TRUTH.items():
                boot_cover[k] += b.ci95[k][0] <= truth <= b.ci95[k][1]
    ok = True
    print(f"thrust-fit 95 % interval coverage over {n} synthetic base logs")
    print(f"{'method':<22}" + "".join(f"{k:>10}" for k in TRUTH))
    for method, c in cover.items():
        print(f"{method:<22}" + "".join(f"{c[k] / n:>10.3f}" for k in TRUTH))
    print(f"{'block bootstrap':<22}" + "".join(f"{boot_cover[k] / max(n_boot_logs, 1):>10.3f}" for k in TRUTH)
          + f"   (first {n_boot_logs} logs, 100 replicates)")
    for k in TRUTH:
        e = np.array(err[k])
        print(f"  {k}: bias {e.mean():+.2e}, sd {e.std():.2e}, max |error| {np.abs(e).max():.2e}")
        frac = cover["reported"][k] / n
        if not 0.90 <= frac <= 0.99:
            ok = False
            print(f"  FAIL: reported coverage of {k} = {frac:.3f}, expected 0.90..0.99")
    print(f"speed: {1e3 * t_ours / n:.1f} ms per log (paper + raw spectral-covariance fit) vs scipy curve_fit of the filtered "
          f"signal {1e3 * t_ref / n:.1f} ms: ratio {t_ours / t_ref:.2f}")
    if n_impact:
        impact_coverage(n_impact)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 200,
                  n_impact=int(sys.argv[2]) if len(sys.argv) > 2 else 20))
