"""Metrics and the noise-floor estimator, against known truth."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from suwave_analysis.compare.metrics import fit_percent, rmse
from suwave_analysis.kinds.base import event_error
from suwave_analysis.signals.noise import noise_floor


def test_rmse_and_fit_percent_ignore_gaps() -> None:
    y = np.array([0.0, 1.0, np.nan, 3.0, 4.0])
    yhat = np.array([0.0, 1.0, 100.0, 3.0, np.nan])
    assert rmse(y, yhat) == 0.0
    assert fit_percent(y, yhat) == 100.0


def test_fit_percent_matches_matlab_definition() -> None:
    y = np.sin(np.linspace(0, 6, 200))
    yhat = 0.9 * y
    expected = 100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(y - y.mean()))
    assert fit_percent(y, yhat) == pytest.approx(expected)
    assert fit_percent(y, np.full_like(y, y.mean())) == pytest.approx(0.0, abs=1e-12)
    assert fit_percent(y, -y) < 0


@pytest.mark.parametrize("sigma", [0.0005, 0.02, 3.0])
@pytest.mark.parametrize("order", [2, 3, 4])
def test_noise_floor_recovers_known_noise_on_smooth_signals(sigma: float, order: int, rng) -> None:
    t = np.arange(0, 10, 1e-3)
    signal = 8.5 * (1 - np.exp(-np.clip(t - 0.5, 0, None) / 0.1)) * (t > 0.5) + 2 * np.sin(3 * t)
    est = noise_floor(signal * sigma * 100 + sigma * rng.standard_normal(t.size), order=order)
    assert est == pytest.approx(sigma, rel=0.08)


def test_noise_floor_is_robust_to_steps_outliers_and_gaps(rng) -> None:
    y = np.where(np.arange(5000) > 2500, 10.0, 0.0) + 0.1 * rng.standard_normal(5000)
    y[::97] += 5.0  # outliers
    y[1000:1200] = np.nan  # a gap: differences never straddle it
    assert noise_floor(y) == pytest.approx(0.1, rel=0.15)  # 4 % of the differences see an outlier


def test_noise_floor_of_quantised_data_is_not_zero() -> None:
    y = np.round(np.linspace(0, 3, 1000))  # steps of 1, mostly constant
    assert noise_floor(y) == pytest.approx(1 / np.sqrt(12), rel=1e-6)


def test_noise_floor_needs_samples() -> None:
    assert np.isnan(noise_floor(np.array([1.0, np.nan, 2.0])))


@settings(max_examples=25, deadline=None)
@given(st.floats(1e-4, 1e3), st.integers(0, 10_000))
def test_noise_floor_scales_with_the_noise(sigma: float, seed: int) -> None:
    r = np.random.default_rng(seed).standard_normal(3000)
    assert noise_floor(sigma * r) == pytest.approx(sigma * noise_floor(r), rel=1e-9)


def test_event_error() -> None:
    assert event_error("latch_time", 0.39, 0.40, "s")["error"] == pytest.approx(0.01)
    assert event_error("latch_time", None, 0.40, "s")["error"] is None


def test_band_noise_floor_counts_vibration_above_the_band_as_noise(rng) -> None:
    from suwave_analysis.signals.noise import band_noise_floor

    fs = 1000.0
    t = np.arange(0, 4, 1 / fs)
    step = 8.5 * (1 - np.exp(-np.clip(t - 0.5, 0, None) / 0.1)) * (t > 0.5)
    white = 0.02 * rng.standard_normal(t.size)
    assert band_noise_floor(step + white, fs, 20.0) == pytest.approx(0.02, rel=0.06)
    vib = 0.05 * np.sin(2 * np.pi * 160 * t)
    assert band_noise_floor(step + white + vib, fs, 20.0) == pytest.approx(np.std(white + vib), rel=0.1)
    assert noise_floor(step + white + vib) < 0.6 * np.std(white + vib)  # differencing sees mostly the white part
    with pytest.raises(ValueError):
        band_noise_floor(step, fs, 600.0)
