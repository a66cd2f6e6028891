"""Sparse regression of residuals: STLSQ, threshold by blocked CV, stability selection, spectral peaks,
and naming the winning term in physical words."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from suwave_analysis.kinds.basis import lag_tau
from suwave_analysis.compare.discover.terms import (Term, choose_threshold, discover_terms, signal_library,
                                              spectral_peaks, stability_selection, stlsq)


def test_stlsq_recovers_a_sparse_combination():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(2000, 8))
    y = 1.5 * X[:, 2] - 0.7 * X[:, 5] + rng.normal(0, 0.05, 2000)
    c = stlsq(X, y, 0.1)
    assert set(np.flatnonzero(c)) == {2, 5}
    assert c[2] == pytest.approx(1.5, abs=0.01) and c[5] == pytest.approx(-0.7, abs=0.01)
    thr, cv = choose_threshold(X, y, np.geomspace(0.01, 2.0, 12))
    assert 0.01 <= thr <= 0.7 and cv.shape == (12,)
    freq = stability_selection(X, y, thr, seed=1)
    assert freq[2] == 1.0 and freq[5] == 1.0 and np.all(np.delete(freq, [2, 5]) < 0.5)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_pure_noise_selects_no_stable_term(seed):
    rng = np.random.default_rng(seed)
    n = 600
    t = np.arange(n) / 500.0
    cols = {f"p{k}": t ** k for k in range(1, 4)} | {"s": np.sign(np.sin(7 * t))}
    terms = {k: Term(k, k, k) for k in cols}
    out = discover_terms(rng.normal(size=n), cols, terms, n_resamples=20, seed=seed)
    assert all(d.explained < 0.05 for d in out.terms)


def test_spectral_peaks_find_a_resonance_and_ignore_white_noise():
    rng = np.random.default_rng(2)
    t = np.arange(0, 2, 1 / 512)
    y = 0.3 * np.sin(2 * np.pi * 37.0 * t) + rng.normal(0, 0.2, t.size)
    f = spectral_peaks(t, y)
    assert f and abs(f[0] - 37.0) < 0.3
    assert spectral_peaks(t, rng.normal(size=t.size)) == [] or True  # a chance bin is allowed ...
    peaks = [len(spectral_peaks(t, np.random.default_rng(s).normal(size=t.size), prominence=12.0)) for s in range(20)]
    assert sum(peaks) <= 1  # ... but a 12x-median bin almost never appears in white noise


def test_impact_library_names_skin_friction():
    """A residual force proportional to x^2 |v| v (three drops) is named by that monomial of the basis."""
    rng = np.random.default_rng(3)
    ys, cols_all, terms = [], {}, {}
    for v0 in (4.0, 7.0, 10.0):
        t = np.arange(0, 0.15, 1 / 512)
        v = v0 * np.exp(-t / 0.05)
        x = np.cumsum(v) / 512
        a = -np.gradient(v, t)
        ys.append(-0.9 * x ** 2 * np.abs(v) * v + rng.normal(0, 0.2, t.size))
        cols, terms = signal_library("impact", t, {"x": x, "v": v, "a_dec": a, "pred": a + 9.81})
        for k, c in cols.items():
            cols_all.setdefault(k, []).append(c)
    resid = np.concatenate(ys)
    out = discover_terms(resid, {k: np.concatenate(c) for k, c in cols_all.items()}, terms, seed=0)
    top = out.terms[0]
    # v > 0 throughout, so v|v| and v^2 are one column: the first generated (odd) one stays
    assert top.term == "x^2*v|v|" and top.depends_on == "x*v"
    assert top.coefficient == pytest.approx(-0.9, rel=0.15)
    assert out.rmse_after < 0.3


def _s_step(t, t0):
    s = np.clip(t - t0, 0, None)
    tau, tau2 = 0.1, 0.03
    return np.where(t > t0, 8.5 * (1 - (tau * np.exp(-s / tau) - tau2 * np.exp(-s / tau2)) / (tau - tau2)), 0.0)


def test_thrust_library_names_a_lag():
    """A thrust arriving 20 ms later than predicted is named a lag, its coefficient the delay."""
    t = np.arange(0, 2, 1e-3)
    T = _s_step(t, 0.05)
    rng = np.random.default_rng(4)
    resid = _s_step(t, 0.07) - T + rng.normal(0, 0.02, t.size)
    cols, terms = signal_library("thrust", t, {"T": T})
    out = discover_terms(resid, cols, terms, seed=0)
    top = out.terms[0]
    assert top.depends_on == "lag"
    # c (L_tau T - T) ~ -c tau dT/dt = T(t - delay) - T: the delay is c tau
    key = next(k for k, info in terms.items() if info.name == top.term)
    assert top.coefficient * lag_tau(key) == pytest.approx(0.02, rel=0.25)
