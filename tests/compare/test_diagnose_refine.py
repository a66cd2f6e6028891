"""The selected candidate is refined with every physically free parameter of its effect, and a ladder
rung whose added effect is not >= 3 stderr from zero never pays (toy problem, known truth)."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.catalogue import Candidate
from suwave_analysis.compare.diagnose.core import full_free, run_diagnosis
from suwave_analysis.compare.diagnose.ladder import build_ladder
from suwave_analysis.models.params import Parameter, Parameters

T = np.arange(0.0, 2.0, 1.0 / 500.0)
SIGMA = 0.02


def predict(v, effects):
    y = v["off"] + v["gain"] * T
    if "bump" in effects:  # strength a (screened), width w and centre c (physically free too)
        y = y + v["bump.a"] * np.exp(-0.5 * ((T - v["bump.c"]) / v["bump.w"]) ** 2)
    if "drift" in effects:
        y = y + v["drift.d"] * T ** 2
    return y


class Toy:
    def __init__(self, y, effects):
        self.y, self.effects = y, effects
        ps = [Parameter("off", 0.0, "N", -1, 1), Parameter("gain", 0.0, "N/s", -1, 1)]
        if "bump" in effects:
            ps += [Parameter("bump.a", 0.0, "N", -5, 5), Parameter("bump.w", 0.1, "s", 0.02, 0.6),
                   Parameter("bump.c", 1.0, "s", 0.5, 1.5), Parameter("bump.fixed", 1.0, "1", 0, 2, vary=False)]
        if "drift" in effects:
            ps.append(Parameter("drift.d", 0.0, "N/s^2", -5, 5))
        self.params = Parameters(ps)
        self.noise_rms = SIGMA
        self.segments = [slice(0, T.size)]

    def residual(self, values):
        return (self.y - predict(values, self.effects)) / SIGMA


CANDS = [Candidate("bump", "a transient force", lambda: ("bump",), ("bump.a",), {"bump.a": 0.0}),
         Candidate("drift", "a quadratic drift", lambda: ("drift",), ("drift.d",), {"drift.d": 0.0})]
TRUTH = {"off": 0.05, "gain": 0.1, "bump.a": 0.3, "bump.w": 0.14, "bump.c": 1.04}


def _data(seed):
    return predict(TRUTH, ("bump",)) + np.random.default_rng(seed).normal(0, SIGMA, T.size)


def test_full_free_lists_every_varying_effect_parameter():
    prob = Toy(_data(0), ("bump",))
    assert full_free(CANDS[0], prob) == ["bump.a", "bump.w", "bump.c"]


@pytest.mark.parametrize("seed", [1, 2])
def test_verdict_is_refined_to_the_noise_floor_and_the_ladder_stops(seed):
    y = _data(seed)
    rep = run_diagnosis(lambda e: Toy(y, tuple(e)), CANDS, model="toy", screen=False)
    d = rep.to_dict()
    best = d["candidates"][0]
    assert d["verdict"]["missing_effect"] == "bump" and best["refined"]
    p = best["params"]
    assert set(p) == {"bump.a", "bump.w", "bump.c"}
    for k in p:  # the truth within 4 stderr (width and centre only reachable by the refinement)
        assert abs(p[k]["value"] - TRUTH[k]) < 4 * p[k]["stderr"] + 1e-3, (k, p[k])
    assert best["rms_over_noise"] < 1.05
    assert "something else" not in d["verdict"]["explanation"]
    # the ladder's rung reports the refined fit, and drift (truly absent) never pays
    assert [s["model"] for s in d["ladder"]] == ["base", "base + bump"]
    assert d["ladder"][1]["rmse"] == pytest.approx(best["rmse"])
    assert "bump.w" in d["ladder"][1]["params"]


def test_a_rung_whose_strength_is_below_3_stderr_never_pays():
    """Force a rung that lowers BIC without a significant strength: it must not be added."""
    y = _data(3)

    class Fit:  # a stand-in fit of the engine's HypothesisFit shape
        def __init__(self, rss, k, values, stderr, free):
            self.rss, self.k, self.values, self.stderr, self.free = rss, k, values, stderr, free
            self.n, self.n_eff, self.rms, self.rmse = T.size, T.size, np.sqrt(rss / T.size), 0.0

    class Res:
        def __init__(self, cand, fit):
            self.candidate, self.fit = cand, fit

    base = Fit(4.0 * T.size, 2, {"off": 0.0, "gain": 0.0}, {}, ["off", "gain"])
    first = Res(CANDS[0], Fit(2.0 * T.size, 3, {**base.values, "bump.a": 0.3}, {"bump.a": 0.01},
                              base.free + ["bump.a"]))
    second = Res(CANDS[1], Fit(1.5 * T.size, 4, {**first.fit.values, "drift.d": 0.01}, {"drift.d": 0.02},
                               first.fit.free + ["drift.d"]))
    # the refit of the second rung lowers the RSS a lot, but drift.d is only 0.5 stderr from zero
    lad = build_ladder(lambda e: Toy(y, tuple(e)), base, [first], [first, second], {},
                       fit_fn=lambda p, lab, start, free: second.fit, strength_z=lambda f, c: 0.5)
    assert [s.model for s in lad.steps] == ["base", "base + bump"]
    lad = build_ladder(lambda e: Toy(y, tuple(e)), base, [first], [first, second], {},
                       fit_fn=lambda p, lab, start, free: second.fit if "bump" in lab else base,
                      strength_z=lambda f, c: 5.0)
    assert [s.model for s in lad.steps][-1] == "base + bump + drift"
