"""Parameter sweeps: takeoff outcome per value, the acceptable range by bisection, impact tables.

>>> import math
>>> from suwave_analysis.models.takeoff import TakeoffModel
>>> out = acceptable_range(TakeoffModel(), "qC", math.radians(-12), 0.0, points=13)
>>> [round(v, 2) for v in out["acceptable_range_deg"]]
[-6.73, -3.77]
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd

from ..errors import ModelError, ParameterError

__all__ = ["takeoff_sweep", "acceptable_range", "impact_sweep"]


def param_overrides(params: Any) -> dict[str, float]:
    """``{name: value}`` overrides from Parameters, a mapping or None (sweeps add the swept value to them)."""
    if params is None:
        return {}
    from .params import Parameters

    return params.valuesdict() if isinstance(params, Parameters) else dict(params)


def takeoff_sweep(model: Any, name: str, values: Sequence[float], params: Any = None) -> pd.DataFrame:
    """Outcome and latch of a takeoff model at each value of one parameter.

    Parameters
    ----------
    model : TakeoffModel
    name : str
        Parameter name (``"qC"``, ``"L_WS"``, ``"wing_aero.A_W"``, ...).
    values : sequence of float
        SI values (rad for angles).
    params : mapping, optional
        Other overrides.

    Returns
    -------
    DataFrame
        Columns ``name`` (SI), ``latch_time_s``, ``latch_angle_deg``, ``outcome``; for angles also
        ``<name>_deg``.
    """
    base = param_overrides(params)
    if name not in model.params():
        raise ParameterError(f"sweep: unknown parameter {name!r} for {model!r}", name=name)
    rows = []
    for v in values:
        t, a, out = model.latch({**base, name: float(v)})
        rows.append({name: float(v), "latch_time_s": t, "latch_angle_deg": a, "outcome": out})
    df = pd.DataFrame(rows)
    if model.params()[name].unit == "rad":
        df.insert(1, f"{name}_deg", np.degrees(df[name]))
    return df


def show_value(value: float, unit: str) -> str:
    """An SI value for a message: angles in deg with rad in brackets."""
    if unit == "rad":
        return f"{math.degrees(value):.6g} deg ({value:.6g} rad)"
    return f"{value:.6g} {unit}".rstrip()


def bisect_edge(pred: Callable[[float], bool], a: float, b: float, tol: float) -> float:
    """Boundary between a (pred(a)) and b (not pred(a)); pred changes once in [a, b]."""
    fa = pred(a)
    while abs(b - a) > tol:
        m = 0.5 * (a + b)
        if pred(m) == fa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def acceptable_range(model: Any, name: str, lo: float, hi: float, points: int = 121, params: Any = None,
                     tol: float = 1e-6, ok: Sequence[str] = ("success",)) -> dict[str, Any]:
    """Sweep ``name`` over [lo, hi] and bisect the edges of the region whose outcome is in ``ok``.

    Parameters
    ----------
    lo, hi : float
        Sweep limits (SI).
    points : int
        Grid points (>= 2); the edges are then bisected to ``tol`` (SI units of the parameter).
    model : TakeoffModel
        The model to sweep (with its effects).
    name : str
        The swept parameter (``qC``).
    params : mapping, optional
        Other parameter values over the model's defaults.
    tol : float
        Bisection tolerance of the edges (SI units of the parameter).
    ok : sequence of str
        The outcomes that count as acceptable.

    Returns
    -------
    dict
        ``table`` (DataFrame of :func:`takeoff_sweep`), ``boundaries`` (every value where the outcome
        enters or leaves ``ok``), ``acceptable_range`` = [first, last] boundary (SI; None when no
        grid point is acceptable) and, for angles, ``acceptable_range_deg``.
    """
    if points < 2:
        raise ModelError(f"sweep needs at least 2 points, found {points}")
    if name not in model.params():
        raise ParameterError(f"sweep: unknown parameter {name!r} for {model!r}", name=name)
    if not hi > lo:
        unit = model.params()[name].unit
        raise ModelError(f"sweep of {name}: hi = {show_value(hi, unit)} must be greater than "
                         f"lo = {show_value(lo, unit)}")
    base = param_overrides(params)
    grid = np.linspace(lo, hi, points)
    table = takeoff_sweep(model, name, grid, base)
    good = table["outcome"].isin(list(ok)).to_numpy()

    def pred(v: float) -> bool:
        return model.latch({**base, name: v})[2] in ok

    bounds = []
    for i in range(points - 1):
        if good[i] != good[i + 1]:
            bounds.append(bisect_edge(pred, grid[i], grid[i + 1], tol))
    if good.any():  # with several acceptable regions the range spans them all; boundaries lists each edge
        first = bounds[0] if not good[0] else float(grid[0])
        last = bounds[-1] if not good[-1] else float(grid[-1])
        rng = [float(first), float(last)]
    else:
        rng = None
    out: dict[str, Any] = {"param": name, "table": table, "boundaries": bounds, "acceptable_range": rng}
    if model.params()[name].unit == "rad":
        out["acceptable_range_deg"] = None if rng is None else [math.degrees(v) for v in rng]
        out["boundaries_deg"] = [math.degrees(v) for v in bounds]
    return out


def impact_sweep(model: Any, velocities: Sequence[float], params: Any = None) -> pd.DataFrame:
    """docs/model.md §3.2's table: characteristic points per entry velocity [m/s]."""
    from .structure import root_stress

    rows = []
    for v in velocities:
        r = model.simulate(params, v0=float(v))
        vals = r.params
        rs = root_stress(r.peak_decel_mps2, m=vals["m"], e=vals["e"])
        rows.append({"velocity_mps": float(v), "peak_decel_mps2": r.peak_decel_mps2,
                     "peak_decel_g": r.peak_decel_mps2 / vals["g"], "t_peak_s": r.t_peak_s,
                     "x_peak_m": r.x_peak_m, "plateau_mps2": r.plateau_mps2, "a_C_mps2": r.a_C_mps2,
                     "max_depth_m": r.x_max_m, "t_C_s": r.t_C_s, "root_stress_pa": rs.stress_pa,
                     "safety_factor": rs.safety_factor})
    return pd.DataFrame(rows)
