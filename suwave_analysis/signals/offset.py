"""Time alignment of a model with a measurement: a grid search of the offset.

When neither a sidecar nor a command column gives the command time, the offset between the model's
clock (t = 0 at the command) and the file's clock is estimated in two steps: a coarse grid search of the
offset that minimises the (noise-weighted) misfit (:func:`grid_offset`), then a refinement as a
nuisance parameter of the comparison's fit. Command steps themselves are events
(:func:`~suwave_analysis.signals.events.detect_steps`).

>>> round(grid_offset(lambda x: (x - 0.73) ** 2, 0.0, 2.0, 0.1), 3)
0.73
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["grid_offset"]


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

    Returns
    -------
    float
        The best offset.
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
