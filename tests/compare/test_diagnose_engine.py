"""The diagnosis engine on a toy problem with known truth (no models needed): clean data gives no
verdict (also with correlated noise, where a raw BIC would fire), a hidden effect is named, the ladder
stops, and discovery names a non-catalogue resonance."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.catalogue import Candidate
from suwave_analysis.compare.diagnose.core import effective_sample_size, fit_hypothesis, run_diagnosis
from suwave_analysis.compare.discover.terms import discover_terms, signal_library
from suwave_analysis.models.params import Parameter, Parameters

FS = 500.0
T = np.arange(0.0, 2.0, 1.0 / FS)
SIGMA = 0.02


def step(t, T_ss, tau, t0):
    return np.where(t >= t0, T_ss * (1.0 - np.exp(-np.clip(t - t0, 0, None) / tau)), 0.0)


def predict(values, effects, t=T):
    y = step(t, values["T_ss"], values["tau"], values["t0"]) + values["tare"]
    if "sag" in effects:
        y = y * (1.0 - values["sag.k"] * np.clip(t - values["t0"], 0, None))
    if "gain_drift" in effects:
        y = y + values["gain_drift.c"] * t
    if "bump" in effects:
        y = y + values["bump.a"] * np.exp(-0.5 * ((t - 1.0) / 0.1) ** 2)
    return y


class ToyProblem:
    def __init__(self, y, effects):
        self.y = y
        self.effects = effects
        ps = [Parameter("T_ss", 8.0, "N", 0, 20), Parameter("tau", 0.12, "s", 0.01, 1.0),
              Parameter("t0", 0.1, "s", 0.0, 0.5), Parameter("tare", 0.0, "N", -1, 1)]
        if "sag" in effects:
            ps.append(Parameter("sag.k", 0.01, "1/s", -0.5, 0.5))
        if "gain_drift" in effects:
            ps.append(Parameter("gain_drift.c", 0.0, "N/s", -5, 5))
        if "bump" in effects:
            ps.append(Parameter("bump.a", 0.0, "N", -5, 5))
        self.params = Parameters(ps)
        self.noise_rms = SIGMA
        self.segments = [slice(0, len(y))]

    def residual(self, values):
        return (self.y - predict(values, self.effects)) / SIGMA


CANDS = [
    Candidate("sag", "thrust decays with time", lambda: ("sag",), ("sag.k",), {"sag.k": 0.0}),
    Candidate("gain_drift", "offset drifting with time", lambda: ("gain_drift",), ("gain_drift.c",),
              {"gain_drift.c": 0.0}),
    Candidate("bump", "a transient force near 1 s", lambda: ("bump",), ("bump.a",), {"bump.a": 0.0}),
]

TRUE = {"T_ss": 8.5, "tau": 0.1, "t0": 0.2, "tare": 0.05}


def _data(seed, extra=None, rho=0.0):
    rng = np.random.default_rng(seed)
    e = rng.normal(0, SIGMA, T.size)
    if rho:
        # AR(1) noise with the same marginal sigma: oversampled, correlated samples
        for i in range(1, T.size):
            e[i] = rho * e[i - 1] + np.sqrt(1 - rho ** 2) * e[i]
    y = predict(TRUE, ()) + e
    if extra is not None:
        y = y + extra
    return y


def _build(y):
    return lambda effects: ToyProblem(y, tuple(effects))


def test_effective_sample_size_white_and_ar1():
    rng = np.random.default_rng(1)
    white = rng.normal(size=5000)
    assert 0.8 * 5000 < effective_sample_size(white) <= 5000
    ar = np.zeros(5000)
    for i in range(1, 5000):
        ar[i] = 0.9 * ar[i - 1] + rng.normal()
    # theory: n (1 - rho) / (1 + rho) = 263
    assert 150 < effective_sample_size(ar) < 450
    two = effective_sample_size(np.r_[white, white], [slice(0, 5000), slice(5000, 10000)])
    assert two == pytest.approx(2 * effective_sample_size(white))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clean_data_gives_no_missing_effect(seed):
    rep = run_diagnosis(_build(_data(seed)), CANDS, model="toy")
    assert rep.verdict_effect is None
    assert not any(c.significant for c in rep.candidates)
    assert "no missing effect" in rep.explanation
    assert len(rep.ladder.steps) == 1
    assert rep.baseline.rms == pytest.approx(1.0, abs=0.1)


def test_correlated_noise_needs_the_effective_sample_size():
    y = _data(5, rho=0.97)
    rep = run_diagnosis(_build(y), CANDS, model="toy")
    assert rep.verdict_effect is None
    raw = min(c.delta_bic_raw for c in rep.candidates)
    corrected = min(c.delta_bic for c in rep.candidates)
    assert corrected > raw  # the correction is what keeps the false positive away
    assert rep.baseline.n_eff < 0.2 * rep.baseline.n


@pytest.mark.parametrize("seed,k", [(3, 0.03), (4, 0.05)])
def test_hidden_sag_is_named(seed, k):
    truth = dict(TRUE, **{"sag.k": k})
    y = _data(seed) + predict(truth, ("sag",)) - predict(TRUE, ())
    rep = run_diagnosis(_build(y), CANDS, model="toy")
    assert rep.verdict_effect == "sag"
    best = rep.candidates[0]
    assert best.candidate.name == "sag" and best.significant
    assert best.fit.values["sag.k"] == pytest.approx(k, rel=0.15)
    assert best.fit.rms < 1.2  # error after it at the noise floor
    assert rep.ladder.steps[-1].effects == ("sag",)
    d = rep.to_dict()
    assert d["verdict"]["missing_effect"] == "sag"
    assert d["candidates"][0]["params"]["sag.k"]["stderr"] > 0
    assert set(d) >= {"model", "trials", "noise_rms", "baseline", "candidates", "discovered", "verdict",
                      "ladder", "findings"}


def test_two_hidden_effects_climb_the_ladder():
    truth = dict(TRUE, **{"sag.k": 0.04, "bump.a": 0.2})
    y = _data(7) + predict(truth, ("sag", "bump")) - predict(TRUE, ())
    rep = run_diagnosis(_build(y), CANDS, model="toy")
    assert rep.ladder.steps[0].effects == ()
    final = set(rep.ladder.steps[-1].effects)
    assert final == {"sag", "bump"}  # gain_drift (nearly collinear with sag) is dropped again
    assert rep.ladder.steps[-1].rms_over_noise < 1.2
    assert all(b.bic < a.bic for a, b in zip(rep.ladder.steps, rep.ladder.steps[1:]))


def test_non_catalogue_resonance_is_discovered():
    extra = 0.06 * np.sin(2 * np.pi * 37.0 * T + 0.4) * (T > 0.2)
    y = _data(8) + extra

    def disc(base_fit, problem):
        pred = predict(base_fit.values, ())
        cols, terms = signal_library("thrust", T, {"T": pred - base_fit.values["tare"]},
                                     residual=y - pred)
        return discover_terms(y - pred, cols, terms)

    rep = run_diagnosis(_build(y), CANDS, model="toy", discover=disc)
    assert rep.verdict_effect is None
    top = rep.discovery.terms[0]
    assert top.depends_on.startswith("resonance")
    assert abs(float(top.depends_on.split()[1]) - 37.0) < 0.5
    assert "37" in rep.explanation


def test_fit_hypothesis_stderr_is_inflated_for_correlated_residuals():
    y = _data(9, rho=0.95)
    f = fit_hypothesis(ToyProblem(y, ()), "base")
    assert f.n_eff < f.n
    white = fit_hypothesis(ToyProblem(_data(9), ()), "base")
    assert f.stderr["T_ss"] > 2 * white.stderr["T_ss"]
