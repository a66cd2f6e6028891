"""The noise floor of a channel, estimated from the data itself.

* :func:`noise_floor`: the standard deviation of the measurement noise of one channel, estimated from
  the channel alone with a differencing estimator robust to the signal (and to outliers, through the
  median absolute deviation). It is what the comparison weights channels by and what "the error is at
  the noise level" is measured against.
* :func:`band_noise_floor`: the same within a frequency band (fast logs whose noise is not white).
* :func:`noise_floor_dof`: the degrees of freedom of the estimate (for F tests against it).
"""

from __future__ import annotations

from math import comb

import numpy as np

__all__ = ["noise_floor", "band_noise_floor", "noise_floor_dof"]


def _segments(ok: np.ndarray) -> list[tuple[int, int]]:
    """Start/stop indices of the runs of True in ``ok``."""
    d = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    stops = np.flatnonzero(d == -1)
    return list(zip(starts.tolist(), stops.tolist()))


def noise_floor(y: np.ndarray, order: int = 3, *, quantum: float | None = None) -> float:
    """Standard deviation of white measurement noise in ``y``, from the data alone.

    The ``order``-th difference of a smooth signal sampled densely is small, while that of white noise of
    standard deviation σ has standard deviation σ √C(2k, k). The estimate starts from the median absolute
    deviation of the differences (robust to kinks, steps and outliers) and is refined by a 3σ-clipped
    standard deviation (far more efficient, still robust), scaled to σ; it is computed over the
    gap-free runs of ``y`` only (a NaN is a gap; differences never straddle one).

    Parameters
    ----------
    y : array_like
        One channel, uniformly sampled (gaps as NaN), in its SI unit.
    order : int
        Difference order k (2–4 are sensible; higher is more robust to curvature but noisier).
    quantum : float, optional
        Resolution of the sensor. When the noise is below it (quantised readings, many identical
        samples) the estimate is floored at ``quantum / sqrt(12)``. By default it is the smallest
        non-zero step between consecutive samples when the data look quantised.

    Returns
    -------
    float
        σ in the unit of ``y``; NaN when there are not enough finite samples (fewer than ``order + 8``).
    """
    y = np.asarray(y, dtype=float)
    if order < 1:
        raise ValueError(f"noise_floor: order must be >= 1, got {order}")
    ok = np.isfinite(y)
    diffs = [np.diff(y[a:b], n=order) for a, b in _segments(ok) if b - a > order]
    if not diffs:
        return float("nan")
    d = np.concatenate(diffs)
    if d.size < 8:
        return float("nan")
    # the MAD (37 % efficient) refined by a 3-sigma clipped standard deviation (≈ 97 % efficient, still robust
    # to the few large differences at kinks and outliers); 0.986604 is the std of a normal truncated at ±3σ
    sigma = _clipped_std(d) / np.sqrt(comb(2 * order, order))
    if quantum is None:
        first = np.concatenate([np.diff(y[a:b]) for a, b in _segments(ok) if b - a > 1])
        steps = np.abs(first[first != 0.0])
        # quantised when at least a fifth of the consecutive samples are equal
        if steps.size and np.mean(first == 0.0) > 0.2:
            quantum = float(steps.min())
    if quantum:
        sigma = max(sigma, quantum / np.sqrt(12.0))
    if sigma == 0.0:
        # a constant channel: fall back on the rms of the first differences / sqrt(2)
        first = np.concatenate([np.diff(y[a:b]) for a, b in _segments(ok) if b - a > 1])
        sigma = float(np.sqrt(np.mean(first ** 2) / 2.0)) if first.size else 0.0
    return float(sigma)


def _clipped_std(d: np.ndarray) -> float:
    """MAD-started, 3σ-clipped standard deviation (robust and ≈ 97 % efficient for Gaussian data)."""
    med = float(np.median(d))
    scale = 1.482602218505602 * float(np.median(np.abs(d - med)))
    for _ in range(5):
        if scale <= 0:
            break
        keep = np.abs(d - med) <= 3.0 * scale
        new = float(np.std(d[keep])) / 0.986604
        med = float(np.mean(d[keep]))
        if abs(new - scale) <= 1e-6 * scale:
            return new
        scale = new
    return scale


def band_noise_floor(y: np.ndarray, fs: float, band_hz: float, order: int = 4) -> float:
    """Standard deviation of the noise above ``band_hz``, assumed white over the whole band, from the data.

    The signal is low-passed with a zero-phase Butterworth (``order``, forward-backward) at
    ``band_hz``; the residual ``y − lowpass(y)`` holds the noise above the cut-off (and whatever narrow-band
    vibration lives there) but not the slow signal. Its robust standard deviation is divided by the
    square root of the fraction of white-noise power that the residual filter ``1 − |H|²`` passes. Use it
    when the model only describes slow dynamics and faster content (a propeller's vibration) is
    measurement noise for it; :func:`noise_floor` sees only the near-Nyquist noise.

    Parameters
    ----------
    y : array_like
        Uniformly sampled channel (gaps as NaN; runs shorter than 4 cut-off periods are skipped).
    fs : float
        Sampling rate [Hz].
    band_hz : float
        Cut-off [Hz], below 0.45 fs.
    order : int
        Order of the Butterworth high-pass that keeps the band.

    Returns
    -------
    float
        The noise standard deviation, in the unit of ``y``.
    """
    from scipy import signal as sps

    y = np.asarray(y, dtype=float)
    if not (0 < band_hz < 0.45 * fs):
        raise ValueError(f"band_noise_floor: band {band_hz} Hz must lie in (0, {0.45 * fs:g}) Hz for fs = {fs:g} Hz")
    sos = sps.butter(order, band_hz, btype="low", fs=fs, output="sos")
    need = max(int(4 * fs / band_hz), 3 * (2 * sos.shape[0] + 1) + 1)
    parts = [y[a:b] - sps.sosfiltfilt(sos, y[a:b]) for a, b in _segments(np.isfinite(y)) if b - a >= need]
    if not parts:
        return float("nan")
    r = np.concatenate(parts)
    w, h = sps.sosfreqz(sos, worN=4096, fs=fs)
    passed = float(np.mean((1.0 - np.abs(h) ** 2) ** 2))
    return float(_clipped_std(r) / np.sqrt(passed)) if passed > 0 else float("nan")


def noise_floor_dof(y: np.ndarray, order: int = 3) -> float:
    """Effective degrees of freedom of :func:`noise_floor`'s estimate: about a third of the differences.

    Measured on white noise: the relative standard deviation of the estimate is about
    ``1/sqrt(2 ν)`` with ``ν ≈ n_differences / 3`` (the differences overlap, and clipping costs a little).
    """
    y = np.asarray(y, dtype=float)
    n = sum(b - a - order for a, b in _segments(np.isfinite(y)) if b - a > order)
    return float(max(n / 3.0, 1.0)) if n > 0 else float("nan")
