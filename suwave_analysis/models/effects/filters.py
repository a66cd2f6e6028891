"""Causal linear filters on an arbitrary (possibly non-uniform) time grid, for sensor effects.

* :func:`lowpass1`: first-order low-pass, exact for an input linear between samples (first-order
  hold), so the result does not depend on the sampling rate beyond the hold itself.
* :func:`resonator2`: second-order low-pass (a lightly damped mode), bilinear (Tustin) transform
  pre-warped at the natural frequency, so the resonance sits exactly at ``f_n``.

Both run through :func:`scipy.signal.lfilter` and start at rest in steady state on the first input
sample. A non-uniform grid is filtered on a uniform grid of half its median step and interpolated
back.
"""

from __future__ import annotations

import functools
from typing import Callable

import numpy as np
from scipy import signal

from ...data import median_step

__all__ = ["lowpass1", "resonator2"]


def _uniform(t: np.ndarray) -> float | None:
    if t.size < 3:
        return None
    return _uniform_step(np.ascontiguousarray(t, dtype=float).tobytes())


# A fit filters the same grid (and, while only nuisance parameters move, with the same coefficients)
# thousands of times: the grid test and the initial state are cached on their bytes (exact results).
@functools.lru_cache(maxsize=32)
def _uniform_step(raw: bytes) -> float | None:
    """The step of a uniform grid (its values as bytes), None when the grid is not uniform."""
    d = np.diff(np.frombuffer(raw, dtype=float))
    h = float(np.median(d))
    return h if h > 0 and np.allclose(d, h, rtol=1e-6, atol=1e-12) else None


@functools.lru_cache(maxsize=64)
def _zi(b_raw: bytes, a_raw: bytes) -> np.ndarray:
    """``lfilter_zi(b, a)`` (coefficients as bytes), read-only."""
    zi = np.asarray(signal.lfilter_zi(np.frombuffer(b_raw, dtype=float), np.frombuffer(a_raw, dtype=float)), float)
    zi.setflags(write=False)
    return zi


def _via_uniform(t: np.ndarray, u: np.ndarray, run: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """A non-uniform grid: filter on a uniform grid (half the median step), then interpolate back."""
    h = median_step(t) / 2.0
    if not h > 0:
        return u.copy()
    n = int(np.ceil((t[-1] - t[0]) / h)) + 1
    tu = t[0] + h * np.arange(n)
    yu = run(tu, np.interp(tu, t, u))
    return np.interp(t, tu, yu)


def _run(b: np.ndarray, a: np.ndarray, u: np.ndarray) -> np.ndarray:
    zi = _zi(np.ascontiguousarray(b, dtype=float).tobytes(), np.ascontiguousarray(a, dtype=float).tobytes())
    y, _ = signal.lfilter(b, a, u, zi=zi * u[0])
    return np.asarray(y, float)


def lowpass1(t: np.ndarray, u: np.ndarray, tau: float) -> np.ndarray:
    """First-order low-pass ``tau y' + y = u`` [same unit as ``u``]; ``tau`` [s], 0 = no filter."""
    t = np.asarray(t, float)
    u = np.asarray(u, float)
    if tau <= 0 or u.size < 2:
        return u.copy()
    h = _uniform(t)
    if h is None:
        return _via_uniform(t, u, lambda tu, uu: lowpass1(tu, uu, tau))
    # exact first-order-hold recursion: y1 = a y0 + (1 - a - c1) u0 + c1 u1
    a = float(np.exp(-h / tau))
    c1 = 1.0 - tau * (1.0 - a) / h
    return _run(np.array([c1, 1.0 - a - c1]), np.array([1.0, -a]), u)


def resonator2(t: np.ndarray, u: np.ndarray, f_n: float, zeta: float) -> np.ndarray:
    """Second-order low-pass ``y'' + 2 zeta w y' + w^2 y = w^2 u`` with ``w = 2 pi f_n`` [Hz].

    ``f_n`` must lie below the Nyquist frequency of the grid (above it the mode cannot be sampled and
    the input is returned unchanged).
    """
    t = np.asarray(t, float)
    u = np.asarray(u, float)
    if u.size < 3:
        return u.copy()
    h = _uniform(t)
    if h is None:
        return _via_uniform(t, u, lambda tu, uu: resonator2(tu, uu, f_n, zeta))
    w = 2.0 * np.pi * f_n
    if w * h / 2.0 >= 0.49 * np.pi:
        return u.copy()
    K = w / np.tan(w * h / 2.0)  # pre-warped bilinear transform
    d0 = K * K + 2.0 * zeta * w * K + w * w
    a = np.array([1.0, (2.0 * w * w - 2.0 * K * K) / d0, (K * K - 2.0 * zeta * w * K + w * w) / d0])
    b = w * w / d0 * np.array([1.0, 2.0, 1.0])
    return _run(b, a, u)
