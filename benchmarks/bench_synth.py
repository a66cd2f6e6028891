"""Synthetic data: time per generated trial (what a diagnosis acceptance matrix pays per campaign) and the
writers' speed against pandas ``DataFrame.to_csv`` writing the same numbers, measured in the same run.

    python benchmarks/bench_synth.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _timing import best_of  # noqa: E402
from suwave_analysis.synth import make_campaign, writers  # noqa: E402


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        make_campaign(root / "warm", {"takeoff": 1, "impact": 1, "thrust": 1}, seed=0)  # compile / import once
        print("generation (best of 3, after warm-up):")
        for kind, n, extra in (("takeoff", 3, {}), ("impact", 8, {}), ("thrust", 3, {}),
                               ("takeoff", 1, {"takeoff_format": "mcap"})):
            i = iter(range(100))
            sec = best_of(lambda: make_campaign(root / f"{kind}{next(i)}", kind, n, seed=1, **extra))
            label = kind + (" (mcap)" if extra else "")
            print(f"  {label:16s} {n} trials: {sec:6.3f} s  ({1e3 * sec / n:6.1f} ms per trial)")

        rng = np.random.default_rng(0)
        n_frames, n_markers = 20000, 6
        mk = {f"S:M{j}": rng.normal(0.0, 0.3, (n_frames, 3)) for j in range(n_markers)}
        df = pd.DataFrame(np.column_stack(list(mk.values())) * 1e3)
        t_ours = best_of(lambda: writers.write_vicon_nexus(root / "n.csv", 200.0, mk))
        t_pd = best_of(lambda: df.to_csv(root / "p.csv", float_format="%.6g", lineterminator="\r\n"))
        print(f"Nexus CSV, {n_frames} frames x {n_markers} markers: ours {t_ours:.3f} s, pandas to_csv "
              f"{t_pd:.3f} s, ratio (pandas time / ours) {t_pd / t_ours:.2f}")
        t = np.arange(200000) / 512.0
        a = rng.normal(0.0, 10.0, (t.size, 3))
        df2 = pd.DataFrame(np.column_stack([t, a / 9.80665]))
        t_ours = best_of(lambda: writers.write_accel_csv(root / "a.csv", t, a, sample_rate_hz=512))
        t_pd = best_of(lambda: df2.to_csv(root / "b.csv", float_format="%.5f", index=False))
        print(f"accel CSV, {t.size} rows: ours {t_ours:.3f} s, pandas to_csv {t_pd:.3f} s, "
              f"ratio (pandas time / ours) {t_pd / t_ours:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
