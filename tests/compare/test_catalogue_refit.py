"""A catalogue effect's refit finds its global optimum (issue 13 item 2), thrust stand: data made with
the effect anywhere in its physical range (drawn between 10 % and 60 % of the way across its bounds, on
the effect's side of its null), plus the trial-to-trial variation of real campaigns (benchmarks/
_families.py: ±1 % thrust per log, per-log command times, no command time in the sidecars), is refitted
with that effect to <= 1.05x the noise floor."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from _families import Drawn, write_campaign  # noqa: E402

from suwave_analysis.compare.diagnose import diagnose  # noqa: E402
from suwave_analysis.compare.problem import load_trials_for  # noqa: E402
from suwave_analysis.models.effects import catalogue  # noqa: E402

THRUST = sorted(n for n in catalogue("thrust", plugins=False) if n != "dead_time")


def _drawn(kind: str, name: str, seed: int) -> Drawn:
    cls = catalogue(kind, plugins=False)[name]
    rng = np.random.default_rng(seed)
    vals = {}
    for p in cls.PARAMS:
        if p.name in getattr(cls, "diagnose_free", ()):
            lo, hi = p.lower, p.upper
            null = getattr(cls, "null_values", {}).get(p.name)
            if null is not None and lo < null < hi:
                lo = null
            vals[p.name] = float(rng.uniform(lo + 0.1 * (hi - lo), hi - 0.4 * (hi - lo)))
    return Drawn("catalogue", kind, cls, vals, (name,))


@pytest.mark.parametrize("seed", [5, 6])
@pytest.mark.parametrize("name", THRUST)
def test_thrust_effect_anywhere_in_its_range_is_refitted_to_the_noise_floor(tmp_path, name, seed):
    write_campaign(tmp_path, "thrust", _drawn("thrust", name, seed), seed)
    d = diagnose(load_trials_for([tmp_path], "thrust"), model="thrust", candidates=[name]).to_dict()
    (cand,) = d["candidates"]
    if d["baseline"]["rms_over_noise"] <= 1.05:
        return  # the nuisances and the model's own parameters absorb it: nothing to refit
    assert cand["refitted"] and cand["rms_over_noise"] <= 1.05, (d["baseline"]["rms_over_noise"], cand)
