"""Resampling onto a common time base, with NaN gaps preserved.

Interpolation never bridges a gap: a new sample is NaN when either neighbouring original sample is
NaN, or when the two neighbours are further apart in time than ``max_gap_s`` (a dropout), or when it
lies outside the original time span.

>>> import numpy as np
>>> t = np.array([0.0, 1.0, 2.0, 3.0]); y = np.array([0.0, 1.0, np.nan, 3.0])
>>> resample(t, y, np.array([0.5, 1.5, 2.5])).tolist()
[0.5, nan, nan]
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..data import median_step, sampling_rate

__all__ = ["resample", "uniform_time_base", "common_time_base"]


def resample(t_s: np.ndarray, y: np.ndarray, t_new: np.ndarray, *, max_gap_s: float | None = None,
             method: str = "linear") -> np.ndarray:
    """Interpolate ``y(t_s)`` at ``t_new`` without bridging gaps.

    Parameters
    ----------
    t_s : ndarray
        Original time stamps [s], increasing.
    y : ndarray
        Values (NaN = missing).
    t_new : ndarray
        Target time stamps [s].
    max_gap_s : float, optional
        Neighbours further apart than this [s] count as a gap (default: 5 median time steps).
    method : {"linear", "nearest"}
        Interpolation between the two neighbours.

    Returns
    -------
    ndarray
        Values at ``t_new``; NaN in gaps and outside ``[t_s[0], t_s[-1]]``.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y, float)
    tn = np.asarray(t_new, float)
    if t.shape != y.shape or t.ndim != 1:
        raise ParameterError(f"t_s and y must be 1-D of equal length; got {t.shape} and {y.shape}")
    if t.size < 2:
        raise ParameterError(f"cannot resample {t.size} sample(s); expected at least 2")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t_s is not strictly increasing; expected sorted, unique time stamps")
    if max_gap_s is None:
        max_gap_s = 5.0 * median_step(t)
    j = np.searchsorted(t, tn, side="right")
    inside = (tn >= t[0]) & (tn <= t[-1])
    j = np.clip(j, 1, t.size - 1)
    i = j - 1
    t0, t1, y0, y1 = t[i], t[j], y[i], y[j]
    w = (tn - t0) / (t1 - t0)
    if method == "linear":
        out = y0 + w * (y1 - y0)
        out = np.where(w == 0.0, y0, out)  # an exact hit on a finite sample next to a NaN stays finite
        ok = inside & ((np.isfinite(y0) & np.isfinite(y1)) | ((w == 0.0) & np.isfinite(y0)))
    elif method == "nearest":
        out = np.where(w < 0.5, y0, y1)
        ok = inside & np.isfinite(out)
    else:
        raise ParameterError(f"method {method!r}; expected 'linear' or 'nearest'")
    ok &= (t1 - t0) <= max_gap_s * (1 + 1e-9)
    return np.where(ok, out, np.nan)


def uniform_time_base(t_start_s: float, t_end_s: float, rate_hz: float) -> np.ndarray:
    """Uniform time stamps ``t_start, t_start + 1/rate, ... <= t_end`` [s]."""
    if rate_hz <= 0 or not t_end_s >= t_start_s:
        raise ParameterError(f"time base [{t_start_s}, {t_end_s}] s at {rate_hz} Hz; expected end >= start "
                             "and a positive rate")
    n = int(np.floor((t_end_s - t_start_s) * rate_hz + 1e-9)) + 1
    return t_start_s + np.arange(n) / rate_hz


def common_time_base(series: Mapping[str, tuple[np.ndarray, np.ndarray]], rate_hz: float | None = None,
                     *, span: str = "intersection", max_gap_s: float | None = None) -> pd.DataFrame:
    """Resample several ``name -> (t_s, y)`` series onto one uniform time base.

    Parameters
    ----------
    series : mapping
        Name to ``(t_s, values)``.
    rate_hz : float, optional
        Target rate (default: the highest median rate among the series).
    span : {"intersection", "union"}
        Time span covered: where all series overlap, or from the earliest start to the latest end
        (NaN where a series has no data).
    max_gap_s : float, optional
        As :func:`resample` (per series default when None).

    Returns
    -------
    DataFrame
        Indexed by ``t_s``, one column per series.
    """
    if not series:
        raise ParameterError("no series to resample")
    starts = [float(np.asarray(t)[0]) for t, _ in series.values()]
    ends = [float(np.asarray(t)[-1]) for t, _ in series.values()]
    if rate_hz is None:
        rate_hz = max(sampling_rate(t) for t, _ in series.values())
    if span == "intersection":
        a, b = max(starts), min(ends)
        if b < a:
            raise ParameterError(f"the series do not overlap in time ([{a}, {b}] s)")
    elif span == "union":
        a, b = min(starts), max(ends)
    else:
        raise ParameterError(f"span {span!r}; expected 'intersection' or 'union'")
    tn = uniform_time_base(a, b, rate_hz)
    data = {name: resample(t, y, tn, max_gap_s=max_gap_s) for name, (t, y) in series.items()}
    return pd.DataFrame(data, index=pd.Index(tn, name="t_s"))
