"""Error metrics of a prediction against a measurement, gaps ignored.

* :func:`rmse` and :func:`fit_percent` (MATLAB ``compare``'s NRMSE fit: ``100 (1 - ||y - ŷ|| / ||y - mean(y)||)``),
  both ignoring gaps (NaN in either series is missing data, never zero).
* The noise floor they are judged against is :mod:`suwave_analysis.signals.noise`; event records
  (:func:`~suwave_analysis.kinds.base.event_error`) are built by each kind's measurement.

>>> import numpy as np
>>> y = np.array([1.0, 2.0, 3.0, 4.0])
>>> round(fit_percent(y, y + 0.1), 3)
91.056
>>> rmse(y, np.array([1.0, np.nan, 3.0, 5.0]))
0.5773502691896257
"""

from __future__ import annotations

import numpy as np

__all__ = ["rmse", "fit_percent", "finite_pairs"]


def finite_pairs(y: np.ndarray, yhat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples where both ``y`` and ``yhat`` are finite (gaps dropped)."""
    y = np.asarray(y, dtype=float)
    yhat = np.asarray(yhat, dtype=float)
    ok = np.isfinite(y) & np.isfinite(yhat)
    return y[ok], yhat[ok]


def rmse(y: np.ndarray, yhat: np.ndarray) -> float:
    """Root-mean-square error over the samples where both series are finite (NaN when there are none).

    Parameters
    ----------
    y, yhat : array_like
        Measured and predicted values, same shape, in the channel's SI unit.

    Returns
    -------
    float
        RMSE in the channel's unit.
    """
    a, b = finite_pairs(y, yhat)
    if a.size == 0:
        return float("nan")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    """NRMSE fit in percent, as MATLAB's ``compare``: ``100 (1 - ||y - ŷ|| / ||y - mean(y)||)``.

    100 is a perfect fit, 0 is no better than the measured mean, negative is worse than the mean.
    NaN when fewer than two samples are finite or the measurement is constant.
    """
    a, b = finite_pairs(y, yhat)
    if a.size < 2:
        return float("nan")
    den = float(np.linalg.norm(a - a.mean()))
    if den == 0.0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(a - b) / den))
