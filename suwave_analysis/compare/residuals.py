"""Statistical tests on residuals: whiteness, correlation with inputs/states, spectral peaks.

A model that captures the physics leaves a residual that is white noise at the noise floor. What is
left otherwise tells what is missing:

* :func:`ljung_box`: the portmanteau whiteness test, ``Q = n (n + 2) Σ r_k² / (n − k)`` over ``lags``
  lags, χ² with ``lags − fitted`` degrees of freedom (fitted parameters use up freedom, as for ARMA
  residuals).
* :func:`cross_correlation`: the normalised cross-correlation of the residual with an input or a state
  over ±``max_lag`` samples against the 95 % band ±1.96/√N of independence (reported per lag), and a
  family-wise 1 % band over all lags for the verdict (a residual that follows a state says the missing
  term depends on that state).
* :func:`spectral_peaks`: Welch spectrum of the residual against the white-noise level of its noise
  floor; narrow peaks are resonances or mains hum (50/60 Hz and harmonics), broad low-frequency power is
  systematic model error.

Gaps (NaN) are missing data: correlations use only the pairs where both samples exist, and the
spectrum uses the longest gap-free run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import signal as sps
from scipy import stats

__all__ = ["LjungBox", "CrossCorrelation", "SpectralPeak", "autocorrelation", "ljung_box",
           "cross_correlation", "spectral_peaks", "MAINS_HZ"]

MAINS_HZ = (50.0, 60.0, 100.0, 120.0, 150.0, 180.0)  #: mains hum and its first harmonics [Hz]


@dataclass(frozen=True)
class LjungBox:
    """Result of :func:`ljung_box`. ``white`` is True when whiteness is not rejected at ``alpha``."""

    q: float
    lags: int
    df: int
    p_value: float
    n: int
    alpha: float = 0.05

    @property
    def white(self) -> bool:
        """Whether the residual passes as white noise (p-value at or above ``alpha``)."""
        return bool(self.p_value >= self.alpha)

    def to_dict(self) -> dict[str, Any]:
        """The test's result as a JSON-ready dict."""
        return {"test": "ljung_box", "q": self.q, "lags": self.lags, "df": self.df, "p_value": self.p_value,
                "n": self.n, "alpha": self.alpha, "white": self.white}


@dataclass(frozen=True)
class CrossCorrelation:
    """Result of :func:`cross_correlation` of a residual with one signal."""

    signal: str
    lags: np.ndarray = field(repr=False)
    r: np.ndarray = field(repr=False)
    band: float
    n: int

    @property
    def max_abs_r(self) -> float:
        """Largest |r| over the lags; NaN when no lag has a correlation (e.g. a constant signal)."""
        return float(np.max(np.abs(self.r[np.isfinite(self.r)]))) if np.isfinite(self.r).any() else float("nan")

    @property
    def lag_of_max(self) -> int:
        """The lag of the largest |r| (0 when no lag has a correlation)."""
        return int(self.lags[int(np.nanargmax(np.abs(self.r)))]) if np.isfinite(self.r).any() else 0

    @property
    def fraction_outside(self) -> float:
        """Fraction of lags outside the band (about 0.05 expected under independence)."""
        ok = np.isfinite(self.r)
        return float(np.mean(np.abs(self.r[ok]) > self.band)) if ok.any() else float("nan")

    @property
    def family_band(self) -> float:
        """The band the largest |r| over all lags must exceed: two-sided 1 % over the lags (Bonferroni).

        Lags of a smooth signal are strongly dependent, so counting lags outside the ±1.96/√N band
        over-states significance; the maximum against a Bonferroni band does not (it is conservative).
        """
        m = int(np.isfinite(self.r).sum())
        if m == 0 or self.n < 3:
            return float("nan")
        return float(stats.norm.ppf(1.0 - 0.005 / m) / np.sqrt(self.n))

    @property
    def significant(self) -> bool:
        """The largest |r| over the lags is outside :attr:`family_band`."""
        fb = self.family_band
        return bool(np.isfinite(fb) and self.max_abs_r > fb)

    def to_dict(self) -> dict[str, Any]:
        """The test's result as a JSON-ready dict."""
        return {"test": "cross_correlation", "signal": self.signal, "max_abs_r": self.max_abs_r,
                "lag_of_max": self.lag_of_max, "band": float(self.band), "family_band": self.family_band,
                "fraction_outside": self.fraction_outside,
                "n": self.n, "significant": self.significant}


@dataclass(frozen=True)
class SpectralPeak:
    """A narrow-band excess of residual power over the noise floor."""

    frequency_hz: float
    power_ratio: float
    label: str  # "mains", "resonance" or "low_frequency"

    def to_dict(self) -> dict[str, Any]:
        """The peak as a JSON-ready dict."""
        return {"frequency_hz": self.frequency_hz, "power_ratio": self.power_ratio, "label": self.label}


def autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Sample autocorrelation r_1..r_max_lag of ``x`` (NaN gaps skipped pairwise, biased normalisation)."""
    x = np.asarray(x, dtype=float)
    ok = np.isfinite(x)
    xc = np.where(ok, x - (x[ok].mean() if ok.any() else 0.0), 0.0)
    n = int(ok.sum())
    den = float(np.sum(xc ** 2))
    out = np.full(max_lag, np.nan)
    if n < 2 or den == 0.0:
        return out
    full = sps.correlate(xc, xc, mode="full", method="auto")  # full[N - 1 + k] = sum_t x[t + k] x[t]
    k = np.arange(1, max_lag + 1)
    ok = k < x.size
    out[ok] = full[x.size - 1 + k[ok]] / den
    return out


def ljung_box(resid: np.ndarray, lags: int | None = None, fitted: int = 0, alpha: float = 0.05) -> LjungBox:
    """Ljung–Box whiteness test of a residual.

    Parameters
    ----------
    resid : array_like
        Residual samples in time order (NaN = gap).
    lags : int, optional
        Number of autocorrelation lags h; default ``min(max(20, fitted + 10), n // 4)``.
    fitted : int
        Parameters fitted to produce the residual; the χ² has ``h − fitted`` degrees of freedom (at least 1).
    alpha : float
        Significance level for :attr:`LjungBox.white`.

    Returns
    -------
    LjungBox
        The statistic, its degrees of freedom, p-value and verdict.
    """
    x = np.asarray(resid, dtype=float)
    n = int(np.isfinite(x).sum())
    if lags is None:
        lags = min(max(20, fitted + 10), max(n // 4, 1))
    lags = int(max(1, lags))
    r = autocorrelation(x, lags)
    k = np.arange(1, lags + 1)
    valid = np.isfinite(r) & (n - k > 0)
    q = float(n * (n + 2) * np.sum(r[valid] ** 2 / (n - k[valid]))) if n > 2 else float("nan")
    df = int(max(1, lags - fitted))
    p = float(stats.chi2.sf(q, df)) if np.isfinite(q) else float("nan")
    return LjungBox(q=q, lags=lags, df=df, p_value=p, n=n, alpha=alpha)


def cross_correlation(resid: np.ndarray, x: np.ndarray, max_lag: int = 20, name: str = "") -> CrossCorrelation:
    """Normalised cross-correlation r(k) = corr(resid[t], x[t − k]), k = −max_lag..max_lag.

    A positive lag means the residual follows the signal with that delay. The 95 % band of independence
    is ±1.96/√N with N the number of sample pairs.
    """
    e = np.asarray(resid, dtype=float)
    u = np.asarray(x, dtype=float)
    if e.shape != u.shape:
        raise ValueError(f"cross_correlation: shapes differ: residual {e.shape}, signal {u.shape}")
    ok = np.isfinite(e) & np.isfinite(u)
    n = int(ok.sum())
    lags = np.arange(-max_lag, max_lag + 1)
    r = np.full(lags.size, np.nan)
    if n < 3:
        return CrossCorrelation(name, lags, r, float("nan"), n)
    ec = np.where(ok, e - e[ok].mean(), 0.0)
    uc = np.where(ok, u - u[ok].mean(), 0.0)
    den = float(np.sqrt(np.sum(ec ** 2) * np.sum(uc ** 2)))
    if den > 0.0:
        full = sps.correlate(ec, uc, mode="full", method="auto")  # full[k + N - 1] = sum_t e[t] u[t - k]
        valid = np.abs(lags) < e.size
        r[valid] = full[lags[valid] + e.size - 1] / den
    return CrossCorrelation(name, lags, r, 1.96 / np.sqrt(n), n)


def _longest_run(x: np.ndarray) -> np.ndarray:
    ok = np.isfinite(x)
    d = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if starts.size == 0:
        return x[:0]
    i = int(np.argmax(stops - starts))
    return x[starts[i]:stops[i]]


def spectral_peaks(resid: np.ndarray, fs: float, noise_sigma: float, *, nperseg: int | None = None,
                   alpha: float = 0.01, max_peaks: int = 5) -> tuple[list[SpectralPeak], dict[str, Any]]:
    """Narrow-band peaks of the residual spectrum above the white-noise level of ``noise_sigma``.

    Parameters
    ----------
    resid : array_like
        Residual in time order, uniformly sampled at ``fs`` (the longest gap-free run is used).
    fs : float
        Sampling rate [Hz].
    noise_sigma : float
        Noise floor of the channel (same unit as ``resid``). White noise of that σ has the one-sided
        density 2σ²/fs.
    nperseg : int, optional
        Welch segment length (default ``min(256, n)``; Hann window, 50 % overlap).
    alpha : float
        Family-wise false-alarm probability over the frequency bins (Bonferroni on the χ² of each bin).
    max_peaks : int
        Most peaks reported, strongest first.

    Returns
    -------
    peaks : list of SpectralPeak
        Strongest first, at most ``max_peaks``.
    summary : dict
        ``{"nperseg", "n", "df", "threshold_ratio", "excess_power_fraction"}`` where the last is the
        fraction of residual power above the noise floor.
    """
    x = _longest_run(np.asarray(resid, dtype=float))
    n = x.size
    summary: dict[str, Any] = {"n": int(n), "nperseg": None, "df": None, "threshold_ratio": None,
                               "excess_power_fraction": None}
    if n < 16 or not np.isfinite(noise_sigma) or noise_sigma <= 0 or fs <= 0:
        return [], summary
    seg = int(min(nperseg or 256, n))
    f, pxx = sps.welch(x - x.mean(), fs=fs, window="hann", nperseg=seg, noverlap=seg // 2, detrend=False)
    n_seg = max(1, 1 + (n - seg) // max(1, seg - seg // 2))
    # equivalent degrees of freedom of a Hann/50 % Welch estimate (Welch 1967): about 2 * 1.8 * K... capped
    dof = float(2.0 * n_seg if n_seg == 1 else 2.0 * n_seg * 0.9)
    level = 2.0 * noise_sigma ** 2 / fs
    bins = max(1, f.size - 1)
    thr = float(stats.chi2.ppf(1.0 - alpha / bins, dof) / dof)
    ratio = pxx / level
    df_hz = f[1] - f[0] if f.size > 1 else fs
    total = float(np.sum(pxx))
    summary.update(nperseg=seg, df=dof, threshold_ratio=thr,
                   excess_power_fraction=float(np.sum(np.clip(pxx - level, 0, None)) / total) if total > 0 else 0.0)
    peaks: list[SpectralPeak] = []
    for i in range(1, f.size):
        left = ratio[i - 1]
        right = ratio[i + 1] if i + 1 < f.size else -np.inf
        if ratio[i] > thr and ratio[i] >= left and ratio[i] >= right:
            fi = float(f[i])
            if any(abs(fi - m) <= 1.5 * df_hz for m in MAINS_HZ):
                label = "mains"
            elif fi <= 2.0 * df_hz:
                label = "low_frequency"
            else:
                label = "resonance"
            peaks.append(SpectralPeak(fi, float(ratio[i]), label))
    peaks.sort(key=lambda p: -p.power_ratio)
    return peaks[:max_peaks], summary
