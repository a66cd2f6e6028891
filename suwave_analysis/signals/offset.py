"""Time alignment of a model with a measurement.

When a sidecar does not give the command time, the offset between the model's clock (t = 0 at the
command) and the file's clock is estimated in two steps: a coarse grid search of the offset that
minimises the (noise-weighted) misfit, then a refinement as a nuisance parameter of the fit
(:mod:`.problem`). :func:`detect_step` finds a throttle step in a command/ESC column.

>>> import numpy as np
>>> t = np.arange(0, 2, 0.001)
>>> u = np.where(t >= 0.73, 2000e-6, 1000e-6)
>>> round(detect_step(t, u), 3)
0.73
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["detect_step", "grid_offset"]


def detect_step(t: np.ndarray, u: np.ndarray, fraction: float = 0.5) -> float:
    """Time of the first throttle edge of ``u``: ``fraction`` of the way from the initial level to the first plateau.

    Parameters
    ----------
    t : array_like
        Time [s].
    u : array_like
        Command (ESC pulse width [s], throttle [1], ...); NaN samples are ignored.
    fraction : float
        0.5 finds the middle of the edge; the crossing is interpolated linearly between samples. The
        edge ends where the command stops rising (the top of a ramp, the first plateau of a multi-step
        test: its first step is the one compared).

    Returns
    -------
    float
        The step time [s] (the first sample at the new level when the edge lies within one sample), or NaN when ``u`` has no step (its levels differ by less than 10 % of its range).
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    ok = np.isfinite(u) & np.isfinite(t)
    t, u = t[ok], u[ok]
    if u.size < 4:
        return float("nan")
    k = max(1, u.size // 20)
    lo, hi = float(np.median(u[:k])), float(np.max(u))
    if not hi - lo > 0.1 * (np.max(u) - np.min(u)) or hi == lo:
        return float("nan")
    # the first edge: from the first sample 10 % up, follow the rise while it goes on (a ramp) and stop
    # where it levels off (the first plateau of a multi-step test)
    j = int(np.flatnonzero(u >= lo + 0.1 * (hi - lo))[0])
    m = j
    while m + 1 < u.size and u[m + 1] > u[m] + 0.01 * (hi - lo):
        m += 1
    top = float(u[m])
    level = lo + fraction * (top - lo)
    above = np.flatnonzero(u >= level)
    if above.size == 0:
        return float("nan")
    i = int(above[0])
    if i == 0:
        return float(t[0])
    u0, u1 = u[i - 1], u[i]
    if u1 - u0 > 0.8 * (top - lo):  # a step within one sample: the first sample at the new level
        return float(t[i])
    w = (level - u0) / (u1 - u0) if u1 != u0 else 1.0
    return float(t[i - 1] + w * (t[i] - t[i - 1]))


def grid_offset(misfit: Callable[[float], float], lo: float, hi: float, step: float,
                refine: int = 2) -> float:
    """The offset in [lo, hi] minimising ``misfit(offset)``: a grid search, then finer grids around the best.

    Parameters
    ----------
    misfit : callable
        Offset [s] -> scalar cost (NaN is treated as +inf).
    lo, hi, step : float
        Search range and coarse step [s].
    refine : int
        Number of ten-times finer passes around the best point.
    """
    if not hi > lo:
        raise ValueError(f"grid_offset: empty range [{lo}, {hi}]")
    best = lo
    for _ in range(refine + 1):
        grid = np.arange(lo, hi + 0.5 * step, step)
        cost = np.array([misfit(float(g)) for g in grid])
        cost = np.where(np.isfinite(cost), cost, np.inf)
        if not np.isfinite(cost).any():
            return float("nan")
        best = float(grid[int(np.argmin(cost))])
        lo, hi, step = best - step, best + step, step / 10.0
    return best
