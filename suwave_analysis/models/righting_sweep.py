"""Righting sweeps: outcome per value and the acceptable (righted) range by bisection (docs/model.md §8.8).

Two ways to find a range:

* :func:`righting_range` sweeps a grid [lo, hi] and bisects every change between ``righted`` and
  any other outcome (what ``suwave sweep righting`` does);
* :func:`walk_range` walks out from the nominal value in fixed steps until the outcome changes, then
  bisects (the §8.8 procedure: steps 1°, 0.02 s, 0.5 N; tolerances 0.0005°, 20 µs, 0.0002 N).

>>> import math
>>> from suwave_analysis.models.righting import RightingModel
>>> out = walk_range(RightingModel(), "t_c")
>>> [round(v, 4) for v in out["acceptable_range"]], out["below"], out["above"]
([0.2705, 0.3742], 'not_righted', 'dive')
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..errors import ModelError, ParameterError
from .sweep import bisect_edge, param_overrides, show_value

__all__ = ["righting_sweep", "righting_range", "walk_range", "RANGE_TOL", "WALK_STEP", "OK"]

OK = ("righted",)
#: bisection tolerances of docs/model.md §8.8 (SI); other parameters use 1e-6 of the sweep span
RANGE_TOL = {"qC": math.radians(0.0005), "t_c": 20e-6, "T_ss": 0.0002}
#: walk-out steps of docs/model.md §8.8 (SI)
WALK_STEP = {"qC": math.radians(1.0), "t_c": 0.02, "T_ss": 0.5}


def _row(name: str, v: float, r: Any) -> dict[str, Any]:
    return {name: float(v), "outcome": r.outcome, "t_vertical_s": r.t_vertical_s, "t_righted_s": r.t_righted_s,
            "t_settled_s": r.t_settled_s, "latch_face": r.latch_face, "latch_time_s": r.latch_time_s,
            "latch_angle_deg": r.latch_angle_deg, "qW_min_deg": r.qW_min_deg}


def _check(model: Any, name: str) -> None:
    if name not in model.params():
        raise ParameterError(f"sweep: unknown parameter {name!r} for {model!r}", name=name)


def righting_sweep(model: Any, name: str, values: Sequence[float], params: Any = None,
                   **simulate: Any) -> pd.DataFrame:
    """Outcome, event times and latch of a righting model at each value of one parameter (SI).

    Returns a DataFrame with columns ``name``, ``outcome``, ``t_vertical_s``, ``t_righted_s``,
    ``t_settled_s``, ``latch_face``, ``latch_time_s``, ``latch_angle_deg``, ``qW_min_deg`` (and
    ``<name>_deg`` for angles).
    """
    _check(model, name)
    base = param_overrides(params)
    df = pd.DataFrame([_row(name, v, model.simulate({**base, name: float(v)}, **simulate)) for v in values])
    if model.params()[name].unit == "rad":
        df.insert(1, f"{name}_deg", np.degrees(df[name]))
    return df


def _tol(model: Any, name: str, span: float, tol: float | None) -> float:
    if tol is not None:
        if not tol > 0:
            raise ModelError(f"bisection tolerance must be > 0, found {tol!r}")
        return tol
    return RANGE_TOL.get(name, 1e-6 * span)


def _deg(out: dict[str, Any], model: Any, name: str) -> dict[str, Any]:
    if model.params()[name].unit == "rad":
        rng = out["acceptable_range"]
        out["acceptable_range_deg"] = None if rng is None else [math.degrees(v) for v in rng]
        out["boundaries_deg"] = [math.degrees(v) for v in out["boundaries"]]
    out["unit"] = model.params()[name].unit
    return out


def righting_range(model: Any, name: str, lo: float, hi: float, points: int = 31, params: Any = None,
                   tol: float | None = None, **simulate: Any) -> dict[str, Any]:
    """Sweep ``name`` over [lo, hi] and bisect every edge of the ``righted`` region.

    Parameters
    ----------
    lo, hi : float  sweep limits (SI); ``hi > lo``
    points : int  grid points (>= 2)
    tol : float, optional  bisection tolerance (SI); default :data:`RANGE_TOL` or 1e-6 of the span
    model : RightingModel
        The model to sweep.
    name : str
        The swept parameter (``qC``).
    params : mapping, optional
        Other parameter values over the model's defaults.
    **simulate
        Passed to the model's ``simulate``.

    Returns
    -------
    dict
        ``table`` (:func:`righting_sweep` on the grid), ``boundaries`` (each edge), ``acceptable_range``
        [first, last] (SI; None when no grid point rights), ``unit``; for angles also ``*_deg``.
    """
    _check(model, name)
    if points < 2:
        raise ModelError(f"sweep needs at least 2 points, found {points}")
    if not hi > lo:
        unit = model.params()[name].unit
        raise ModelError(f"sweep of {name}: hi = {show_value(hi, unit)} must be greater than "
                         f"lo = {show_value(lo, unit)}")
    base = param_overrides(params)
    grid = np.linspace(lo, hi, points)
    table = righting_sweep(model, name, grid, base, **simulate)
    good = table["outcome"].isin(OK).to_numpy()
    step = _tol(model, name, hi - lo, tol)

    def pred(v: float) -> bool:
        return model.simulate({**base, name: v}, **simulate).outcome in OK

    bounds = [bisect_edge(pred, grid[i], grid[i + 1], step) for i in range(points - 1) if good[i] != good[i + 1]]
    rng = None
    if good.any():
        rng = [float(grid[0]) if good[0] else bounds[0], float(grid[-1]) if good[-1] else bounds[-1]]
    return _deg({"param": name, "table": table, "boundaries": bounds, "acceptable_range": rng}, model, name)


def walk_range(model: Any, name: str, step: float | None = None, tol: float | None = None, params: Any = None,
               max_steps: int = 200, **simulate: Any) -> dict[str, Any]:
    """The righted range about the nominal value, walked out in steps and bisected (docs/model.md §8.8).

    Returns ``acceptable_range`` [lower, upper] (SI), ``below`` / ``above`` (the outcome at the first
    walk step past each edge), ``unit``, ``n_runs``; for angles also ``acceptable_range_deg``.
    """
    _check(model, name)
    spec = model.params()[name]
    base = param_overrides(params)
    v0 = float(base.get(name, spec.value))
    step = WALK_STEP.get(name) if step is None else step
    if step is None or not step > 0:
        raise ModelError(f"walk_range of {name}: give a step > 0 (no default step for this parameter)")
    runs = [0]

    def outcome(v: float) -> str:
        runs[0] += 1
        return model.simulate({**base, name: v}, **simulate).outcome

    if outcome(v0) not in OK:
        raise ModelError(f"walk_range of {name}: the nominal {show_value(v0, spec.unit)} is not righted")
    eps = _tol(model, name, step, tol)
    edges, beyond = [], []
    for sign in (-1.0, 1.0):
        a, ob = v0, OK[0]
        for _ in range(max_steps):
            b = min(max(a + sign * step, spec.lower), spec.upper)
            ob = outcome(b)
            if ob not in OK or b == a:
                break
            a = b
        if ob in OK:  # righted up to the parameter's bound (or max_steps)
            edges.append(b)
        else:
            edges.append(bisect_edge(lambda v: outcome(v) in OK, a, b, eps))
        beyond.append(ob)
    out = {"param": name, "acceptable_range": [edges[0], edges[1]], "boundaries": list(edges),
           "below": beyond[0], "above": beyond[1], "n_runs": runs[0]}
    return _deg(out, model, name)
