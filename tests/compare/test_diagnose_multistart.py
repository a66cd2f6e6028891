"""A resonance-like candidate (its frequency sticks near the start) is refitted from a few starts spread
over its declared range and keeps the best; the other candidates get no extra starts."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.catalogue import Candidate, candidates_for
from suwave_analysis.compare.diagnose.core import run_diagnosis
from suwave_analysis.models.params import Parameter, Parameters

T = np.arange(0.0, 2.0, 1.0 / 400.0)
SIGMA = 0.02


class Toy:
    def __init__(self, y, effects):
        self.y, self.effects = y, effects
        ps = [Parameter("off", 0.0, "1", -1, 1)]
        if effects:
            ps += [Parameter("res.a", 0.2, "1", -2, 2), Parameter("res.f", 15.0, "Hz", 0.5, 60.0)]
        self.params = Parameters(ps)
        self.noise_rms = SIGMA
        self.segments = [slice(0, T.size)]

    def residual(self, v):
        pred = v["off"] + (v["res.a"] * np.sin(2 * np.pi * v["res.f"] * T) * np.exp(-T / 0.25) if self.effects else 0.0)
        return (self.y - pred) / SIGMA


def _cand(multistart):
    return Candidate("res", "a resonance", lambda: ("res",), ("res.a", "res.f"), {"res.a": None, "res.f": None},
                     start={"res.f": 15.0}, multistart=multistart)


@pytest.mark.parametrize("f_true", [3.3, 4.6])
def test_multistart_finds_a_frequency_far_from_the_start(f_true):
    rng = np.random.default_rng(int(f_true * 10))
    y = 0.1 + 0.3 * np.sin(2 * np.pi * f_true * T) * np.exp(-T / 0.25) + rng.normal(0, SIGMA, T.size)
    one = run_diagnosis(lambda e: Toy(y, tuple(e)), [_cand({})], model="toy", screen=False).candidates[0]
    many = run_diagnosis(lambda e: Toy(y, tuple(e)), [_cand({"res.f": (1.0, 30.0)})], model="toy",
                         screen=False).candidates[0]
    assert one.fit.rms > 1.5  # stuck near 15 Hz: the problem this fixes
    assert many.fit.rms < 1.05 and many.fit.values["res.f"] == pytest.approx(f_true, rel=0.01)


def test_only_resonance_like_candidates_get_extra_starts():
    c = {x.name: x for x in candidates_for("takeoff")}
    assert len(c["slosh"].multistart_values()) == 3
    assert all(1.0 <= v["slosh.f_s"] <= 30.0 for v in c["slosh"].multistart_values())
    assert all(not x.multistart_values() for n, x in c.items() if n != "slosh")
