"""Energy bookkeeping of the righting model (docs/model.md §8.9): E = ½q̇ᵀMq̇ + U, and an audit.

U is gravity (W_CM, B_CM and P), the body buoyancy −ηρgS_B L_I y_c, the slab −ρ g w_W A_w y_w and
½ k y_S² at W_S while it is wet. The audit integrates, beside the state, the work W_nc of the
dissipative terms (the damping b, the tip drag C_D, the body plate w_B and the wing strips) and the
lifted-water term W_P = ∫ ṁ_P (½|v_P|² + g y_P) dt, which §2.5's bookkeeping (P without ṁ terms)
injects. With the thrust off, E − E0 − W_nc − W_P stays at round-off and integration-error level.

>>> from suwave_analysis.models.righting import RightingModel
>>> a = energy_audit(RightingModel(), damped=False, with_P=False)
>>> round(a["E0_J"], 4), a["max_error_J"] < 1e-7
(0.7408, True)
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..errors import ModelError
from . import _kernels as K
from . import _righting_kernels as R
from .takeoff import immersed_length

__all__ = ["mechanical_energy", "energy_audit", "audit_start"]

_DAMPING = ("b", "C_D", "w_B")   # set to 0 for an undamped audit (the wing strips are removed as well)


def _aux(model: Any, z: np.ndarray, p: np.ndarray, values: Mapping[str, float], latched: bool,
         prep: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return model.mf(values["t0"] - 1.0, z, p, values, latched, prep)   # thrust off: T = 0 before t0


def mechanical_energy(model: Any, z: Any, p: np.ndarray, values: Mapping[str, float], latched: bool = False,
                      prep: tuple | None = None) -> float:
    """E = ½q̇ᵀMq̇ + U [J] at state z (``STATE_NAMES``) with the kernel vector p (its L_I0)."""
    z = np.asarray(z, dtype=float)
    prep = model._prepare(values) if prep is None else prep
    M, _, aux = _aux(model, z, p, values, latched, prep)
    qd = z[5:].copy()
    if latched:
        qd[3] = 0.0
    kin = 0.5 * qd @ M @ qd
    g, y, qW, th = values["g"], z[1], z[2], z[2] + z[3]
    yW = y - values["Lx_W"] * math.sin(qW) + values["Ly_W"] * math.cos(qW)
    yB = y - values["Lx_B"] * math.sin(th) + values["Ly_B"] * math.cos(th)
    mP = aux[3]
    yP = y + aux[19]
    U = g * (values["m_W"] * yW + values["m_B"] * yB + mP * yP)
    LI, sc = aux[1], aux[2]
    if LI > 0.0:
        U -= values["eta"] * values["rho"] * g * values["S_B"] * LI * (y - sc * math.sin(th))
    U -= values["rho"] * g * values["w_W"] * aux[R.A_AW] * aux[R.A_YW]
    yS = aux[5]
    if yS < 0.0:
        U += 0.5 * values["k"] * yS * yS
    return float(kin + U)


def audit_start(model: Any, values: Mapping[str, float]) -> np.ndarray:
    """§8.9's start: the hanging state lifted 2 cm, with qW −10° and qB +15°, at rest."""
    from .righting_equilibria import solve_capsized

    z = solve_capsized("hanging", model, dict(values), stability=False).z0.copy()
    z[1] += 0.02
    z[2] -= math.radians(10.0)
    z[3] += math.radians(15.0)
    return z


def _mP_rate(z: np.ndarray, L0: float, values: Mapping[str, float]) -> float:
    """ṁ_P [kg/s] from the §2.3 immersion (exact where L_I is differentiable)."""
    LBS, y, th = values["L_BS"], z[1], z[2] + z[3]
    lifted = L0 - immersed_length(y, th, LBS)
    sB = math.sin(th)
    yb = y - LBS * sB
    if not 0.0 < lifted < LBS or (y < 0 and yb < 0) or (y >= 0 and yb >= 0):
        return 0.0
    thd = z[7] + z[8]
    ds = (z[6] * sB - y * math.cos(th) * thd) / (sB * sB)      # d/dt of s* = y / sin θB
    dLI = -ds if yb < 0 else ds
    return -(1.0 - values["eta"]) * values["rho"] * values["S_B"] * dLI


def _powers(model, z, p, values, prep, damped):
    """(dissipative power [W], lifted-water power [W]) at z, free hinge."""
    M, f, aux = _aux(model, z, p, values, False, prep)
    xd, yd, qWd = z[5], z[6], z[7]
    thd = z[7] + z[8]
    P_nc = 0.0
    if damped:
        rcx, rcy = aux[14], aux[15]
        P_nc += aux[7] * (xd - thd * rcy) + aux[8] * (yd + thd * rcx)            # body plate F_h
        rSx, rSy, yS = aux[16], aux[17], aux[5]
        if yS < 0.0:
            P_nc += aux[10] * (xd - qWd * rSy)                                    # tip drag (Eq. 4)
            P_nc += (aux[9] + values["k"] * yS) * (yd + qWd * rSx)               # contact damping part
        P_nc += aux[R.A_QSX] * xd + aux[R.A_QSY] * yd + aux[R.A_MS] * qWd       # wing strips
    mdot = _mP_rate(z, p[K.L_I0], values)
    rPx, rPy = aux[18], aux[19]
    vP2 = (xd - thd * rPy) ** 2 + (yd + thd * rPx) ** 2
    P_P = mdot * (0.5 * vP2 + values["g"] * (z[1] + rPy))
    return P_nc, P_P, M, f, aux


def energy_audit(model: Any, *, damped: bool, with_P: bool, z0: Any = None, t_span: float = 2.0,
                 rtol: float = 1e-10, atol: float = 1e-12, max_step: float = 1e-3,
                 params: Any = None) -> dict[str, Any]:
    """Integrate with the thrust off from ``z0`` (default :func:`audit_start`) to the first latch.

    Parameters
    ----------
    damped : bool  keep b, C_D, w_B and the wing strips (False: all four are removed)
    with_P : bool  keep the lifted water P (False: L_I0 = 0, so m_P ≡ 0)
    t_span : float  longest span [s] (the run ends at its first latch face)
    model : RightingModel
        The model (its effects, if any, are kept).
    z0 : array_like, optional
        Start state (10 values); default :func:`audit_start`.
    rtol, atol : float
        Tolerances of the reference integration.
    max_step : float
        Longest step [s].
    params : mapping, optional
        Parameter values over the model's defaults.

    Returns
    -------
    dict  ``span_s``, ``E0_J``, ``W_nc_J``, ``W_P_J``, ``max_error_J`` (max |E − E0 − W_nc − W_P|
    over the accepted steps), ``latched`` (a latch face ended the run).
    """
    from scipy.integrate import solve_ivp

    values = dict(model.resolve(params))
    values["T_ss"] = 0.0
    if not damped:
        values.update({n: 0.0 for n in _DAMPING})
    z0 = audit_start(model, values) if z0 is None else np.asarray(z0, dtype=float)
    if z0.shape != (10,):
        raise ModelError(f"energy_audit: z0 has {z0.size} values, expected 10")
    L0 = immersed_length(z0[1], z0[2] + z0[3], values["L_BS"]) if with_P else 0.0
    p = model.vector(values, L0)
    prep = model._prepare(values)

    def rhs(t, u):
        z = u[:10]
        P_nc, P_P, M, f, aux = _powers(model, z, p, values, prep, damped)
        if not damped:   # remove the strip forces (the other dissipative terms are zeroed by their parameters)
            f = f.copy()
            f[0] -= aux[R.A_QSX]
            f[1] -= aux[R.A_QSY]
            f[2] -= aux[R.A_MS]
        out = np.empty(12)
        out[:5] = z[5:]
        out[5:10] = np.linalg.solve(M, f)
        out[10], out[11] = P_nc, P_P
        return out

    def lower(t, u):
        return u[3]

    def upper(t, u):
        return u[3] - 2.0 * math.pi

    lower.terminal, lower.direction = True, -1
    upper.terminal, upper.direction = True, 1
    u0 = np.concatenate([z0, [0.0, 0.0]])
    sol = solve_ivp(rhs, (0.0, t_span), u0, method="RK45", rtol=rtol, atol=atol, max_step=max_step,
                    events=[lower, upper])
    E0 = mechanical_energy(model, z0, p, values, False, prep)
    err = 0.0
    for k in range(sol.t.size):
        u = sol.y[:, k]
        E = mechanical_energy(model, u[:10], p, values, False, prep)
        err = max(err, abs(E - E0 - u[10] - u[11]))
    end = sol.y[:, -1]
    return {"span_s": float(sol.t[-1]), "E0_J": E0, "W_nc_J": float(end[10]), "W_P_J": float(end[11]),
            "max_error_J": float(err), "latched": bool(sol.t_events[0].size or sol.t_events[1].size)}
