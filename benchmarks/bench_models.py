"""Speed of the embedded models against the straightforward reference, measured in the same run.

Targets (issue 4): one takeoff simulation < 5 ms; a 121-point qC sweep < 1 s on 2 cores; at least
20x scipy ``solve_ivp`` (RK45, rtol 1e-8, atol 1e-10, max_step 4 ms, root-found latch event) with a
Python right-hand side of the same model, with identical results (latch angle to < 0.01°).

Run: ``python benchmarks/bench_models.py`` (or ``python benchmarks/run.py``).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _timing import best_of  # noqa: E402


def main() -> int:
    t = time.perf_counter()
    from suwave_analysis.models.impact import ImpactModel
    from suwave_analysis.models.sweep import acceptable_range, takeoff_sweep
    from suwave_analysis.models.takeoff import TakeoffModel
    from suwave_analysis.models.effects import catalogue

    model = TakeoffModel()
    first = model.simulate()
    t_first = time.perf_counter() - t
    print(f"first call (import + numba cache load or compile): {t_first:.2f} s")

    # ---------------------------------------------------------------- takeoff, one simulation
    fast = best_of(model.simulate, 50)
    latch_only = best_of(model.latch, 50)
    ref_res = model.simulate(method="reference")
    ref = best_of(lambda: model.simulate(method="reference"), 3)
    d_angle = abs(ref_res.latch_angle_deg - first.latch_angle_deg)
    print(f"takeoff, full 1.2 s run with 1201 outputs: fast {fast * 1e3:.2f} ms "
          f"(target < 5 ms: {'OK' if fast < 5e-3 else 'MISSED'}), reference solve_ivp {ref * 1e3:.0f} ms, "
          f"speed-up {ref / fast:.0f}x (target >= 20x: {'OK' if ref / fast >= 20 else 'MISSED'})")
    print(f"  latch angle fast {first.latch_angle_deg:.6f} deg, reference {ref_res.latch_angle_deg:.6f} deg, "
          f"difference {d_angle:.2e} deg (target < 0.01: {'OK' if d_angle < 0.01 else 'MISSED'})")
    print(f"  to the latch only: {latch_only * 1e3:.2f} ms; steps {first.n_steps}")

    # ---------------------------------------------------------------- sweep
    grid = np.radians(np.linspace(-12, 0, 121))
    sweep_t = best_of(lambda: takeoff_sweep(model, "qC", grid), 3)
    rng_t = best_of(lambda: acceptable_range(model, "qC", grid[0], grid[-1], points=121), 1)
    rng = acceptable_range(model, "qC", grid[0], grid[-1], points=121)["acceptable_range_deg"]
    ref_sweep = ref * 121 * (latch_only / fast)  # reference cost of the same latch-only runs, estimated
    print(f"121-point qC sweep (serial, one core): {sweep_t:.3f} s (target < 1 s: "
          f"{'OK' if sweep_t < 1 else 'MISSED'}); with bisection of both edges: {rng_t:.3f} s; "
          f"range [{rng[0]:.3f}, {rng[1]:.3f}] deg; throughput {121 / sweep_t:.0f} latch runs/s; "
          f"reference estimate ~{ref_sweep:.0f} s. One core suffices, so the second stays free "
          f"(a process pool would cost more to start than the whole sweep)")

    # ---------------------------------------------------------------- effects on the fast path
    for name, cls in catalogue("takeoff").items():
        m = model + cls
        m.simulate()
        tf = best_of(m.simulate, 20)
        print(f"  takeoff + {name}: {tf * 1e3:.2f} ms ({m.simulate().method})")

    # a user effect written as a compiled ``jit`` hook (tests/data/models/my_effect.py) vs its Python twin
    from suwave_analysis.models.effects import load_effect

    here = Path(__file__).resolve().parents[1] / "tests" / "data" / "models" / "my_effect.py"
    if here.is_file():
        mj, mp = model + load_effect(f"{here}:HingeFrictionFast"), model + load_effect(f"{here}:HingeFriction")
        rj, rp = mj.simulate(), mp.simulate()
        tj = best_of(mj.simulate, 20)
        tp = best_of(mp.simulate, 2)
        print(f"  takeoff + user hinge friction: jit hook {tj * 1e3:.2f} ms ({rj.method}), Python hook "
              f"{tp * 1e3:.0f} ms ({rp.method}), {tp / tj:.0f}x; latch angles differ by "
              f"{abs(rj.latch_angle_deg - rp.latch_angle_deg):.1e} deg")

    # ---------------------------------------------------------------- impact
    imp = ImpactModel()
    imp.simulate(v0=10.0)
    fi = best_of(lambda: imp.simulate(v0=10.0), 50)
    ri = best_of(lambda: imp.simulate(v0=10.0, method="reference"), 3)
    a, b = imp.simulate(v0=10.0), imp.simulate(v0=10.0, method="reference")
    print(f"impact 10 m/s to point C: fast {fi * 1e3:.2f} ms, reference {ri * 1e3:.0f} ms, speed-up {ri / fi:.0f}x; "
          f"peak {a.peak_decel_mps2:.4f} vs {b.peak_decel_mps2:.4f} m/s^2")

    # ---------------------------------------------------------------- where the time goes
    from suwave_analysis.models import _dopri

    p = model.vector(model.resolve(None))
    jargs = model._jit_args(model.resolve(None))
    z0 = np.array([0, 0, 0, math.pi / 2, 0, 0, 0, 0, 0, 0], float)
    te = np.linspace(0, 1.2, 1201)
    Y = np.empty((te.size, 10))

    def bare():
        _dopri.integrate_q(0, 0, 0.05, z0, 0.3916, p, te, 0, Y, 1e-8, 1e-10, 4e-3, np.array([-1, 1, -1]),
                           np.array([True, True, True]), np.full(3, np.nan), 2, *jargs)

    bare_t = best_of(bare, 50)
    n_fev = _dopri.integrate_q(0, 0, 0.05, z0, 0.3916, p, te, 0, Y, 1e-8, 1e-10, 4e-3, np.array([-1, 1, -1]),
                               np.array([True, True, True]), np.full(3, np.nan), 2, *jargs)[5]
    overhead = best_of(lambda: model.resolve(None), 50)
    print(f"remaining limit: compiled integration to the latch {bare_t * 1e3:.2f} ms for {n_fev} right-hand-side "
          f"evaluations ({bare_t / n_fev * 1e6:.2f} us each: a 5x5 mass matrix and its solve); Python-side "
          f"parameter resolution {overhead * 1e3:.2f} ms per run; the step count is set by max_step = 4 ms "
          f"and rtol = 1e-8 (docs/model.md §2.10), not by the hardware")
    return 0


if __name__ == "__main__":
    sys.exit(main())
