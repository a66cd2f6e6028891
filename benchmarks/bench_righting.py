"""Speed of the righting model (docs/model.md §8) against the plain scipy version, in the same run.

Targets (issue 17): one righting run to 4 s <= 10 ms compiled (reported against scipy ``solve_ivp``
RK45 with a Python right-hand side of the same equations, rtol 1e-8, atol 1e-10, max_step 4 ms,
root-found events), and the three range bisections of §8.8 (qC, t_c, T_ss, walked out from the
nominal and bisected to 0.0005°, 20 µs, 0.0002 N) <= 5 s together on 2 cores.

Run: ``python benchmarks/bench_righting.py`` (or ``python benchmarks/run.py``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _timing import best_of  # noqa: E402


def main() -> int:
    t = time.perf_counter()
    from suwave_analysis.models.righting import RightingModel
    from suwave_analysis.models.righting_sweep import walk_range

    model = RightingModel()
    first = model.simulate()
    print(f"first call (import + numba cache load or compile): {time.perf_counter() - t:.2f} s")

    fast = best_of(model.simulate, 30)
    ref_res = model.simulate(method="reference")
    ref = best_of(lambda: model.simulate(method="reference"), 2)
    d_tU = abs(ref_res.t_righted_s - first.t_righted_s)
    print(f"righting, one 4 s run (4001 outputs, {first.n_steps} steps): fast {fast * 1e3:.2f} ms (target <= 10 ms: "
          f"{'OK' if fast <= 10e-3 else 'MISSED'}), reference solve_ivp {ref * 1e3:.0f} ms, "
          f"ratio {ref / fast:.0f}x")
    print(f"  t_U fast {first.t_righted_s:.7f} s, reference {ref_res.t_righted_s:.7f} s, difference {d_tU:.1e} s; "
          f"outcomes {first.outcome} / {ref_res.outcome}")

    t = time.perf_counter()
    ranges = {name: walk_range(model, name) for name in ("qC", "t_c", "T_ss")}
    t_rng = time.perf_counter() - t
    runs = sum(r["n_runs"] for r in ranges.values())
    shown = ", ".join(
        f"{n} [{r['acceptable_range_deg'][0]:.2f}, {r['acceptable_range_deg'][1]:.2f}] deg" if n == "qC" else
        f"{n} [{r['acceptable_range'][0]:.4f}, {r['acceptable_range'][1]:.4f}] {r['unit']}"
        for n, r in ranges.items())
    print(f"three range bisections (walk out + bisect, {runs} runs, serial): {t_rng:.2f} s "
          f"(target <= 5 s: {'OK' if t_rng <= 5.0 else 'MISSED'}); {shown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
