"""Clock alignment of two signals by cross-correlation, with sub-sample refinement.

Both signals are resampled on a common uniform grid, the line through each one's end values is
removed (so they start and end at 0; NaNs are then set to 0, so gaps do not correlate), and the normalised cross-correlation is maximised over lags in
``[-max_lag_s, max_lag_s]``. The band-limited (Fourier) interpolation of the correlation is then maximised
within one sample of the best integer lag, which refines the lag to a small fraction of a sample
(a parabola through three points would be biased towards the nearest sample).

>>> import numpy as np
>>> t = np.arange(0, 5, 0.01)
>>> a = np.exp(-((t - 2.0) / 0.2) ** 2)
>>> b = np.exp(-((t - 2.0 - 0.123) / 0.2) ** 2)   # b lags a by 0.123 s
>>> round(estimate_lag(t, a, t, b, max_lag_s=1.0).lag_s, 3)
0.123
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ..errors import ParameterError
from ..data import sampling_rate
from .resample import resample, uniform_time_base

__all__ = ["LagEstimate", "estimate_lag", "parabolic_peak"]


@dataclass(frozen=True)
class LagEstimate:
    """Result of :func:`estimate_lag`.

    Attributes
    ----------
    lag_s : float
        Delay of ``b`` relative to ``a`` [s]: ``b(t) ≈ a(t − lag)``; shift ``b``'s clock by ``−lag`` to align.
    correlation : float
        Normalised cross-correlation at the peak (1 = identical shape).
    resolution_s : float
        Grid step used [s] (the refinement goes below it).
    """

    lag_s: float
    correlation: float
    resolution_s: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form: lag [s], correlation, resolution [s]."""
        return {"lag_s": self.lag_s, "correlation": self.correlation, "resolution_s": self.resolution_s}


def parabolic_peak(y_m1: float, y0: float, y_p1: float) -> tuple[float, float]:
    """Vertex of the parabola through ``(−1, y_m1), (0, y0), (1, y_p1)``: ``(offset, height)``."""
    denom = y_m1 - 2.0 * y0 + y_p1
    if denom == 0 or not np.isfinite(denom):
        return 0.0, y0
    off = 0.5 * (y_m1 - y_p1) / denom
    off = float(np.clip(off, -0.5, 0.5))
    return off, float(y0 - 0.25 * (y_m1 - y_p1) * off)


def _detrend_ends(y: np.ndarray) -> np.ndarray:
    """Subtract the line through the first and last finite samples, so the zero-padded sequence has no
    step at its ends (a step is not band-limited and would bias the sub-sample interpolation)."""
    idx = np.flatnonzero(np.isfinite(y))
    if idx.size < 2:
        return y - (np.nanmean(y) if idx.size else 0.0)
    i, j = idx[0], idx[-1]
    k = np.arange(y.size)
    return y - (y[i] + (y[j] - y[i]) * (k - i) / (j - i))


def estimate_lag(t_a: np.ndarray, a: np.ndarray, t_b: np.ndarray, b: np.ndarray, *, max_lag_s: float,
                 rate_hz: float | None = None) -> LagEstimate:
    """Delay of signal ``b`` relative to ``a`` by cross-correlation.

    Parameters
    ----------
    t_a, a : ndarray
        Reference signal and its time stamps [s].
    t_b, b : ndarray
        Delayed signal and its time stamps [s].
    max_lag_s : float
        Largest delay searched, either sign [s].
    rate_hz : float, optional
        Grid rate (default: the faster of the two signals' median rates).

    Returns
    -------
    LagEstimate
        The lag [s], its correlation and resolution.
    """
    t_a, t_b = np.asarray(t_a, float), np.asarray(t_b, float)
    if rate_hz is None:
        rate_hz = max(sampling_rate(t_a), sampling_rate(t_b))
    lo, hi = min(t_a[0], t_b[0]), max(t_a[-1], t_b[-1])
    tg = uniform_time_base(lo, hi, rate_hz)
    ya = resample(t_a, a, tg, max_gap_s=np.inf)
    yb = resample(t_b, b, tg, max_gap_s=np.inf)
    ya = np.nan_to_num(_detrend_ends(ya))
    yb = np.nan_to_num(_detrend_ends(yb))
    na, nb = np.linalg.norm(ya), np.linalg.norm(yb)
    if na == 0 or nb == 0:
        raise ParameterError("cannot align a constant (or empty) signal")
    n = tg.size
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    spec = np.fft.rfft(yb, nfft) * np.conj(np.fft.rfft(ya, nfft))
    xc = np.fft.irfft(spec, nfft)
    max_lag = int(min(np.ceil(max_lag_s * rate_hz), n - 1))
    lags = np.arange(-max_lag, max_lag + 1)
    vals = xc[lags % nfft] / (na * nb)
    i = int(np.argmax(vals))
    if not 0 < i < vals.size - 1:
        return LagEstimate(float(lags[i] / rate_hz), float(vals[i]), float(1.0 / rate_hz))
    # maximise the band-limited (Fourier) interpolation of the correlation around the best integer lag
    k = np.arange(spec.size)
    wgt = np.full(spec.size, 2.0)
    wgt[0] = 1.0
    if nfft % 2 == 0:
        wgt[-1] = 1.0

    def corr(lag_samples: float) -> float:
        val = np.sum(wgt * (spec * np.exp(2j * np.pi * k * lag_samples / nfft)).real) / nfft
        return -float(val) / (na * nb)

    best = optimize.minimize_scalar(corr, bounds=(lags[i] - 1.0, lags[i] + 1.0), method="bounded",
                                    options={"xatol": 1e-4})
    return LagEstimate(float(best.x / rate_hz), -float(best.fun), float(1.0 / rate_hz))
