"""The two integrators of the righting model (docs/model.md §8.5–8.7).

:func:`run_fast` drives the compiled Dormand–Prince of :mod:`._dopri` (model 2); :func:`run_reference`
is the plain implementation with scipy ``solve_ivp`` RK45 and a Python right-hand side. Both root-find
the same events: the lower and upper latch faces and the dive (terminal), qW = 90° and qW = 10°
downwards (not terminal, in both phases). After a latch the §2.8 map is applied and the rigid vehicle
is integrated to t_end. Each returns a dict: ``Y`` (states on the output grid), ``n_out``, ``t_latch``,
``face``, ``z_pre``, ``z_post``, ``t_V``, ``t_U``, ``reason`` (``"t_end"`` or ``"dive"``), ``n_steps``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..errors import ModelError
from . import _kernels as K
from . import _righting_kernels as R

__all__ = ["run_fast", "run_reference", "latch_map_python"]

_DIRECTION = np.array([-1, 1, -1, -1, -1], dtype=np.int64)   # lower, upper, dive, t_V, t_U
_FACES = ("lower", "upper")


def _out(Y, n_out, t_latch=math.nan, face=None, z_pre=None, z_post=None, t_V=math.nan, t_U=math.nan,
         reason="t_end", n_steps=0) -> dict[str, Any]:
    return {"Y": Y, "n_out": n_out, "t_latch": float(t_latch), "face": face, "z_pre": z_pre, "z_post": z_post,
            "t_V": float(t_V), "t_U": float(t_U), "reason": reason, "n_steps": int(n_steps)}


def run_fast(model: Any, p: np.ndarray, values: Mapping[str, float], z0: np.ndarray, latched: bool,
             t_start: float, t_end: float, t_eval: np.ndarray, rtol: float, atol: float,
             max_step: float) -> dict[str, Any]:
    """Compiled integration (model 2 of :func:`._dopri.integrate`)."""
    from . import _dopri

    Y = np.empty((t_eval.size, 10))
    i0 = int(np.searchsorted(t_eval, t_start, side="left"))
    Y[:i0] = z0
    jargs = model._jit_args(values)
    ev_t = np.full(5, np.nan)
    mode = 1 if latched else 0
    terminal = np.array([not latched, not latched, True, False, False])
    status, t1, z1, i_ev, ns1, _, event, _ = _dopri.integrate_q(
        2, mode, t_start, z0, t_end, p, t_eval, i0, Y, rtol, atol, max_step, _DIRECTION, terminal, ev_t, -1,
        *jargs)
    if status < 0:
        raise ModelError(f"righting integration failed at t = {t1:.6f} s (step size underflow)")
    if status == 0 or event == 2:
        return _out(Y, i_ev, t_V=ev_t[3], t_U=ev_t[4], reason="t_end" if status == 0 else "dive", n_steps=ns1)
    z_pre = np.asarray(z1).copy()
    z_post = z_pre.copy()
    M, f, aux = np.empty((5, 5)), np.empty(5), np.empty(R.N_RT_AUX)
    A, b, sol = np.empty((5, 5)), np.empty(5), np.empty(5)
    K.quiet(R.righting_latch_map)(t1, z_post, p, M, f, aux, A, b, sol, *jargs)
    face = _FACES[event]
    status, t2, _, i_ev, ns2, _, _, _ = _dopri.integrate_q(
        2, 1, t1, z_post, t_end, p, t_eval, i_ev, Y, rtol, atol, max_step, _DIRECTION,
        np.array([False, False, True, False, False]), ev_t, -1, *jargs)
    if status < 0:
        raise ModelError(f"righting integration failed at t = {t2:.6f} s (step size underflow)")
    return _out(Y, i_ev, t1, face, z_pre, z_post, ev_t[3], ev_t[4],
                "t_end" if status == 0 else "dive", ns1 + ns2)


def latch_map_python(model: Any, t: float, z: np.ndarray, p: np.ndarray, values: Mapping[str, float],
                     prep: tuple | None = None) -> np.ndarray:
    """The §2.8 map in Python: qB := 0, momenta of x, y, qW (and s) conserved, q̇B := 0."""
    zp = np.asarray(z, dtype=float).copy()
    zp[3] = 0.0
    M, _, _ = model.mf(t, zp, p, values, True, prep)
    r = [0, 1, 2, 4]
    mom = (M @ zp[5:])[r]
    zp[5:] = 0.0
    zp[[5, 6, 7, 9]] = np.linalg.solve(M[np.ix_(r, r)], mom)
    return zp


def _event(fun, direction: int, terminal: bool):
    fun.direction, fun.terminal = direction, terminal
    return fun


def run_reference(model: Any, p: np.ndarray, values: Mapping[str, float], z0: np.ndarray, latched: bool,
                  t_start: float, t_end: float, t_eval: np.ndarray, rtol: float, atol: float, max_step: float,
                  prep: tuple | None = None) -> dict[str, Any]:
    """scipy ``solve_ivp`` RK45 with the Python right-hand side (the same equations)."""
    from scipy.integrate import solve_ivp

    LBS = values["L_BS"]
    ev_lower = _event(lambda t, z: z[3], -1, True)
    ev_upper = _event(lambda t, z: z[3] - 2.0 * math.pi, 1, True)
    ev_dive = _event(lambda t, z: z[1] + LBS, -1, True)
    ev_V = _event(lambda t, z: z[2] - math.pi / 2, -1, False)
    ev_U = _event(lambda t, z: z[2] - math.radians(10.0), -1, False)
    Y = np.full((t_eval.size, 10), np.nan)
    i0 = int(np.searchsorted(t_eval, t_start, side="left"))
    Y[:i0] = z0
    crossings_V: list[float] = []
    crossings_U: list[float] = []

    def phase(t_a: float, z_a: np.ndarray, lat: bool, first: bool) -> Any:
        events = [ev_dive, ev_V, ev_U] if lat else [ev_lower, ev_upper, ev_dive, ev_V, ev_U]
        sol = solve_ivp(lambda t, z: model.dz(t, z, p, values, lat, prep), (t_a, t_end), z_a, method="RK45",
                        rtol=rtol, atol=atol, max_step=max_step, dense_output=True, events=events)
        if sol.status < 0:
            raise ModelError(f"righting integration failed: {sol.message}")
        t_b = float(sol.t[-1])
        sel = ((t_eval >= t_a) if first else (t_eval > t_a)) & (t_eval <= t_b)
        Y[sel] = sol.sol(t_eval[sel]).T
        crossings_V.extend(sol.t_events[-2].tolist())
        crossings_U.extend(sol.t_events[-1].tolist())
        return sol

    def events_VU() -> tuple[float, float]:
        t_V = crossings_V[0] if crossings_V else math.nan
        after = [t for t in crossings_U if t > t_V] if crossings_V else []
        return t_V, (after[0] if after else math.nan)

    sol = phase(t_start, z0, latched, True)
    steps = sol.t.size - 1
    n_out = int(np.count_nonzero(t_eval <= sol.t[-1]))
    hit = [k for k in range(len(sol.t_events) - 2) if sol.t_events[k].size]
    if not hit or (latched and hit) or hit[0] == 2:
        dived = bool(hit) and (latched or hit[0] == 2)
        return _out(Y, n_out, t_V=events_VU()[0], t_U=events_VU()[1], reason="dive" if dived else "t_end",
                    n_steps=steps)
    face = _FACES[hit[0]]
    t1 = float(sol.t[-1])
    z_pre = np.asarray(sol.y_events[hit[0]][0], dtype=float).copy()
    z_post = latch_map_python(model, t1, z_pre, p, values, prep)
    sol2 = phase(t1, z_post, True, False)
    n_out = int(np.count_nonzero(t_eval <= sol2.t[-1]))
    t_V, t_U = events_VU()
    return _out(Y, n_out, t1, face, z_pre, z_post, t_V, t_U, "dive" if sol2.t_events[0].size else "t_end",
                steps + sol2.t.size - 1)
