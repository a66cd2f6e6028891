"""Capsized equilibria of the righting model and their linear stability (docs/model.md §8.3).

Each state solves the static equations with T = 0, q̇ = 0, x = 0 and m_P = 0: f_y = f_qW = f_qB = 0
(latched: f_y = f_qW = 0 with qB = 0; with the ``slosh`` effect also f_s = 0), by ``fsolve``
(xtol 1e−14) from the §8.3 starting points. The
stability report is the eigen-decomposition of the central-difference Jacobian of the full right-hand
side (steps 1e−7 in each coordinate and rate, the m_P rule included with L_I0 = L_I of the state).

>>> from suwave_analysis.models.righting import RightingModel
>>> s = solve_capsized("hanging", RightingModel())
>>> round(s.y_m, 7), round(s.qW_deg, 4), round(s.qB_deg, 4), round(s.growth_rate_per_s, 3)
(0.0053524, 180.0118, 288.6762, 6.267)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..errors import ModelError
from . import _righting_kernels as R
from .takeoff import immersed_length

__all__ = ["CapsizedState", "solve_capsized", "GUESSES", "JACOBIAN_STEP", "NEUTRAL_RATE"]

#: fsolve starting points (y [m], qW [deg], qB [deg]) of docs/model.md §8.3
GUESSES: dict[str, tuple[float, ...]] = {"hanging": (0.005, 180.0, 290.0), "latched": (0.005, 180.0),
                                         "forward": (0.003, 180.0, 182.0)}
JACOBIAN_STEP = 1e-7   # central differences in each coordinate and rate (docs/model.md §8.3)
#: |max Re λ| below this fraction of the largest |λ| reads as neutrally stable: the linearisation of
#: quadratic damping (|v| v) has no damping term, so the stable floating states have Re λ ≈ 0 up to
#: the finite-difference error of the Jacobian.
NEUTRAL_RATE = 1e-3


@dataclass(frozen=True)
class CapsizedState:
    """An inverted equilibrium (SI; angles also in degrees) with residuals and its linear stability.

    Attributes
    ----------
    kind : str  ``"hanging"``, ``"latched"`` or ``"forward"``
    y_m, qW_deg, qB_deg, thetaB_deg : float  pivot height, wing pitch, hinge angle, θB mod 360
    L_I0_m, F_B_N, F_Bw_N, y_S_m : float  immersed body length, body and wing buoyancy, W_S height
    residual_N : float  largest |static residual| [N or N m]
    eigenvalues : ndarray  of the linearised right-hand side [1/s]
    growth_rate_per_s : float  largest real part
    frequencies_rad_s : list of float  distinct |Im λ| of the oscillatory modes, largest first
    stability : str  ``"unstable"``, ``"neutrally stable"`` or ``"stable"``
    z0 : ndarray (10)  the state (x = 0, rates 0)
    latched : bool
    """

    kind: str
    y_m: float
    qW_deg: float
    qB_deg: float
    thetaB_deg: float
    L_I0_m: float
    F_B_N: float
    F_Bw_N: float
    y_S_m: float
    residual_N: float
    eigenvalues: np.ndarray = field(repr=False)
    growth_rate_per_s: float
    frequencies_rad_s: list
    stability: str
    z0: np.ndarray = field(repr=False)
    latched: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (without the eigenvalues and the state vector)."""
        return {"kind": self.kind, "y_m": self.y_m, "qW_deg": self.qW_deg, "qB_deg": self.qB_deg,
                "thetaB_deg": self.thetaB_deg, "L_I0_m": self.L_I0_m, "F_B_N": self.F_B_N,
                "F_Bw_N": self.F_Bw_N, "y_S_m": self.y_S_m, "residual_N": self.residual_N,
                "growth_rate_per_s": self.growth_rate_per_s, "frequencies_rad_s": self.frequencies_rad_s,
                "stability": self.stability, "latched": self.latched}


def _z(y: float, qW: float, qB: float, s: float = 0.0) -> np.ndarray:
    z = np.zeros(10)
    z[1], z[2], z[3], z[4] = y, qW, qB, s
    return z


_CACHE: dict[tuple, "CapsizedState"] = {}
_CACHE_SIZE = 256


def solve_capsized(kind: str, model: Any, params: Any = None, *, stability: bool = True) -> CapsizedState:
    """Solve one capsized equilibrium of docs/model.md §8.3 and report its linear stability.

    (:func:`suwave_analysis.models.righting.capsized_state` is the same with the base model as default.)

    Parameters
    ----------
    kind : {"hanging", "latched", "forward"}
    model : RightingModel
        With its effects.
    params : mapping or Parameters, optional
        Overrides (SI); the equilibrium is solved again for them (a full value mapping of ``model``,
        as :meth:`Model.resolve` returns it, is used as is).
    stability : bool
        Compute the linear stability report (False: ``eigenvalues`` empty, ``stability`` ``"not computed"``).

    Solutions are remembered per (kind, model, values, stability): sweeps and repeated runs solve once.

    Returns
    -------
    CapsizedState
        The equilibrium state, its residual and the linear stability report.
    """
    if kind not in GUESSES:
        raise ModelError(f"capsized state {kind!r}: expected one of {', '.join(GUESSES)}")
    values = params if isinstance(params, dict) and set(model.params()) <= set(params) else model.resolve(params)
    key = (kind, repr(model), tuple(type(e) for e in model.effects), tuple(sorted(values.items())), stability)
    hit = _CACHE.get(key)
    if hit is None:
        hit = _solve(kind, model, values, stability)
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = hit
    return hit


def _solve(kind: str, model: Any, values: Mapping[str, float], stability: bool) -> CapsizedState:
    from scipy.optimize import fsolve

    latched = kind == "latched"
    t_rest = values["t0"] - 1.0   # before the onset: T = 0
    p0 = model.vector(values, 0.0)  # L_I0 = 0: m_P = 0 at every state
    prep = model._prepare(values)
    rows = [1, 2] if latched else [1, 2, 3]
    slosh = any(e.kernel == "slosh" for e in model.effects)  # the slosh coordinate s rests too (f_s = 0)
    if slosh:
        rows.append(4)

    def state(u: np.ndarray) -> np.ndarray:
        return _z(u[0], u[1], 0.0 if latched else u[2], u[-1] if slosh else 0.0)

    def residual(u: np.ndarray) -> np.ndarray:
        _, f, _ = model.mf(t_rest, state(u), p0, values, latched, prep)
        return f[rows]

    g = GUESSES[kind]
    u0 = np.array([g[0]] + [math.radians(a) for a in g[1:]] + ([0.0] if slosh else []))
    u, _, ier, msg = fsolve(residual, u0, xtol=1e-14, full_output=True)
    res = float(np.max(np.abs(residual(u))))
    if ier != 1 and res > 1e-9:
        raise ModelError(f"capsized state {kind!r}: fsolve did not converge from {g} ({msg.strip()}); "
                         f"residual {res:.3g}")
    z0 = state(u)
    L0 = immersed_length(z0[1], z0[2] + z0[3], values["L_BS"])
    p = model.vector(values, L0)
    _, _, aux = model.mf(t_rest, z0, p, values, latched, prep)
    if stability:
        lam = _eigen(model, t_rest, z0, p, values, latched, prep, slosh)
        rate = float(np.max(lam.real))
        scale = float(np.max(np.abs(lam)))
        verdict = ("unstable" if rate > NEUTRAL_RATE * scale else
                   "stable" if rate < -NEUTRAL_RATE * scale else "neutrally stable")
        freqs = sorted({round(abs(float(v.imag)), 6) for v in lam if abs(v.imag) > NEUTRAL_RATE * scale},
                       reverse=True)
    else:
        lam, rate, verdict, freqs = np.empty(0, complex), math.nan, "not computed", []
    th = math.degrees(z0[2] + z0[3]) % 360.0
    return CapsizedState(kind, float(z0[1]), math.degrees(z0[2]), math.degrees(z0[3]), th, float(aux[1]),
                         float(aux[6]), float(aux[R.A_FBW]), float(aux[5]), res, lam, rate, freqs, verdict,
                         z0, latched)


def _eigen(model: Any, t: float, z0: np.ndarray, p: np.ndarray, values: Mapping[str, float], latched: bool,
           prep: tuple, slosh: bool = False) -> np.ndarray:
    """Eigenvalues of the central-difference Jacobian over (x, y, qW[, qB][, s]) and their rates."""
    coords = ([0, 1, 2] if latched else [0, 1, 2, 3]) + ([4] if slosh else [])
    idx = coords + [5 + c for c in coords]
    n = len(idx)
    J = np.zeros((n, n))
    for j, k in enumerate(idx):
        zp, zm = z0.copy(), z0.copy()
        zp[k] += JACOBIAN_STEP
        zm[k] -= JACOBIAN_STEP
        d = (model.dz(t, zp, p, values, latched, prep) - model.dz(t, zm, p, values, latched, prep))
        J[:, j] = d[idx] / (2.0 * JACOBIAN_STEP)
    return np.linalg.eigvals(J)

