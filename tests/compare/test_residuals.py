"""Residual tests: Ljung–Box on white vs coloured noise, cross-correlation, spectral peaks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal as sps

from suwave_analysis.compare.residuals import (autocorrelation, cross_correlation, ljung_box,
                                               spectral_peaks)


def test_ljung_box_rejection_rate_on_white_noise_is_alpha() -> None:
    rng = np.random.default_rng(1)
    rejected = [not ljung_box(rng.standard_normal(500), lags=20).white for _ in range(400)]
    assert 0.02 <= np.mean(rejected) <= 0.09  # nominal 5 %


def test_ljung_box_rejects_coloured_noise() -> None:
    rng = np.random.default_rng(2)
    white = rng.standard_normal(500)
    ar1 = sps.lfilter([1.0], [1.0, -0.5], white)  # AR(1), phi = 0.5
    lb = ljung_box(ar1, lags=20)
    assert not lb.white and lb.p_value < 1e-10
    assert ljung_box(white, lags=20).white


def test_ljung_box_degrees_of_freedom_subtract_fitted_parameters() -> None:
    x = np.random.default_rng(3).standard_normal(300)
    a, b = ljung_box(x, lags=20), ljung_box(x, lags=20, fitted=5)
    assert (a.df, b.df) == (20, 15) and a.q == b.q and b.p_value < a.p_value
    assert ljung_box(x, lags=5, fitted=9).df == 1  # never below one
    assert ljung_box(x, fitted=30).lags == 40  # default lags leave room for the fitted parameters


def test_ljung_box_q_matches_the_formula_and_skips_gaps() -> None:
    x = np.random.default_rng(4).standard_normal(200)
    r = autocorrelation(x, 10)
    n = 200
    q = n * (n + 2) * np.sum(r ** 2 / (n - np.arange(1, 11)))
    assert ljung_box(x, lags=10).q == pytest.approx(q)
    g = x.copy()
    g[50:60] = np.nan
    out = ljung_box(g, lags=10)
    assert np.isfinite(out.q) and out.n == 190


def test_cross_correlation_finds_a_lagged_dependence() -> None:
    rng = np.random.default_rng(5)
    u = rng.standard_normal(2000)
    e = 0.3 * np.roll(u, 7) + rng.standard_normal(2000)  # residual follows the input 7 samples later
    cc = cross_correlation(e, u, 20, "u")
    assert cc.significant and cc.lag_of_max == 7
    assert cc.band == pytest.approx(1.96 / np.sqrt(2000))
    indep = cross_correlation(rng.standard_normal(2000), u, 20, "u")
    assert not indep.significant


def test_cross_correlation_with_a_smooth_state_is_not_falsely_significant() -> None:
    rng = np.random.default_rng(6)
    t = np.linspace(0, 1, 400)
    state = np.sin(2 * np.pi * 1.3 * t) + t ** 2  # smooth, strongly autocorrelated
    hits = [cross_correlation(rng.standard_normal(400), state, 20).significant for _ in range(200)]
    assert np.mean(hits) <= 0.05


def test_spectral_peaks_find_mains_hum_and_a_resonance_above_the_noise_floor() -> None:
    rng = np.random.default_rng(7)
    fs = 1000.0
    t = np.arange(0, 4, 1 / fs)
    sigma = 0.1
    x = sigma * rng.standard_normal(t.size) + 0.05 * np.sin(2 * np.pi * 50 * t) + 0.05 * np.sin(2 * np.pi * 173 * t)
    peaks, summary = spectral_peaks(x, fs, sigma)
    labels = {p.label: p.frequency_hz for p in peaks}
    assert labels["mains"] == pytest.approx(50, abs=4)
    assert labels["resonance"] == pytest.approx(173, abs=4)
    assert summary["threshold_ratio"] > 1
    clean, _ = spectral_peaks(sigma * rng.standard_normal(t.size), fs, sigma)
    assert clean == []


def test_spectral_peaks_degenerate_inputs() -> None:
    assert spectral_peaks(np.zeros(5), 100.0, 1.0)[0] == []
    assert spectral_peaks(np.ones(100), 100.0, 0.0)[0] == []


def test_a_correlation_undefined_at_every_lag_is_nan_without_a_warning() -> None:
    """A constant signal has no correlation with the residual: no lag to report, and nothing printed."""
    import warnings

    from suwave_analysis.compare.residuals import CrossCorrelation

    xc = CrossCorrelation("T", np.arange(-3, 4), np.full(7, np.nan), 0.1, 100)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isnan(xc.max_abs_r) and xc.lag_of_max == 0
    assert CrossCorrelation("T", np.arange(-1, 2), np.array([np.nan, -0.4, 0.2]), 0.1, 100).lag_of_max == 0
