"""The two integrators of the takeoff model (docs/model.md §2.10): compiled and scipy reference.

Both integrate the free phase to the latch (or over-rotation, or sinking), apply the plastic latch
map and integrate the latched phase; both return ``(Y, i_event, t_latch, z_pre, z_post, qW_max, reason,
steps)`` for :meth:`~suwave_analysis.models.takeoff.TakeoffModel.simulate`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError
from . import _kernels as K

__all__ = ["run_fast", "run_reference"]

_REASON = {1: "over_rotation", 2: "sunk"}


def run_fast(model, p, values, py_eff, z0, t_start, t_end, t_eval, stop_at_latch, rtol, atol, max_step):
    """The compiled path: Dormand-Prince 5(4) with the takeoff kernels, the latch map between the phases."""
    from . import _dopri

    n = t_eval.size
    Y = np.empty((n, 10))
    i0 = int(np.searchsorted(t_eval, t_start, side="left"))
    Y[:i0] = z0
    jargs = model._jit_args(values)
    direction = np.array([-1, 1, -1], dtype=np.int64)
    ev_t = np.full(3, np.nan)
    status, t1, z1, i_ev, ns1, _, event, qW_max = _dopri.integrate_q(
        0, 0, t_start, z0, t_end, p, t_eval, i0, Y, rtol, atol, max_step, direction,
        np.array([True, True, True]), ev_t, 2, *jargs)
    if status < 0:
        raise ModelError(f"takeoff integration failed at t = {t1:.6f} s (step size underflow)")
    nan = math.nan
    if status == 0:
        return Y, i_ev, nan, None, None, qW_max, "t_end", ns1
    if event != 0:
        return Y, i_ev, nan, None, None, qW_max, _REASON[event], ns1
    z_pre = np.asarray(z1).copy()
    z_post = z_pre.copy()
    _kern_latch(t1, z_post, p, jargs)
    if stop_at_latch:
        return Y, i_ev, t1, z_pre, z_post, qW_max, "latch", ns1
    status, t2, z2, i_ev, ns2, _, event, qW_max2 = _dopri.integrate_q(
        0, 1, t1, z_post, t_end, p, t_eval, i_ev, Y, rtol, atol, max_step, direction,
        np.array([False, False, True]), ev_t, 2, *jargs)
    if status < 0:
        raise ModelError(f"takeoff integration failed at t = {t2:.6f} s (step size underflow)")
    reason = "t_end" if status == 0 else _REASON[event]
    return Y, i_ev, t1, z_pre, z_post, max(qW_max, qW_max2), reason, ns1 + ns2


def _kern_latch(t, z, p, jargs):
    M = np.empty((5, 5))
    f = np.empty(5)
    aux = np.empty(K.N_AUX)
    A = np.empty((5, 5))
    b = np.empty(5)
    sol = np.empty(5)
    K.quiet(K.latch_map)(t, z, p, M, f, aux, A, b, sol, *jargs)


def run_reference(model, p, values, py_eff, z0, t_start, t_end, t_eval, stop_at_latch, rtol, atol, max_step,
                   prep=None):
    """The straightforward implementation: scipy solve_ivp RK45 with a Python right-hand side."""
    from scipy.integrate import solve_ivp

    def make_rhs(latched):
        idx = [0, 1, 2, 4] if latched else [0, 1, 2, 3, 4]

        def rhs(t, z):
            M, f, _ = model._mf_python(t, z, p, values, py_eff, latched, prep)
            dz = np.empty(10)
            dz[:5] = z[5:]
            acc = np.zeros(5)
            acc[idx] = np.linalg.solve(M[np.ix_(idx, idx)], f[idx])
            dz[5:] = acc
            if latched:
                dz[3] = 0.0
            return dz

        return rhs

    def ev_latch(t, z):
        return z[3]

    ev_latch.terminal, ev_latch.direction = True, -1

    def ev_over(t, z):
        return z[2] - math.radians(170.0)

    ev_over.terminal, ev_over.direction = True, 1

    def ev_sunk(t, z):
        return z[1] + 0.3

    ev_sunk.terminal, ev_sunk.direction = True, -1

    n = t_eval.size
    Y = np.full((n, 10), np.nan)
    i0 = int(np.searchsorted(t_eval, t_start, side="left"))
    Y[:i0] = z0
    sol = solve_ivp(make_rhs(False), (t_start, t_end), z0, method="RK45", rtol=rtol, atol=atol,
                    max_step=max_step, dense_output=True, events=[ev_latch, ev_over, ev_sunk])
    if sol.status < 0:
        raise ModelError(f"takeoff integration failed: {sol.message}")
    t1 = float(sol.t[-1])
    sel = (t_eval >= t_start) & (t_eval <= t1)
    Y[sel] = sol.sol(t_eval[sel]).T
    i_ev = int(np.count_nonzero(t_eval <= t1))
    qW_max = float(max(np.max(sol.y[2]), z0[2]))
    steps = sol.t.size - 1
    nan = math.nan
    hit = [k for k in range(3) if sol.t_events[k].size]
    if not hit:
        return Y, i_ev, nan, None, None, qW_max, "t_end", steps
    if hit[0] != 0:
        return Y, i_ev, nan, None, None, qW_max, _REASON[hit[0]], steps
    z_pre = np.asarray(sol.y_events[0][0], dtype=float).copy()
    z_post = z_pre.copy()
    z_post[3] = 0.0
    M, _, _ = model._mf_python(t1, z_post, p, values, py_eff, True, prep)
    r = [0, 1, 2, 4]
    mom = (M @ z_post[5:])[r]
    z_post[5:] = 0.0
    z_post[[5, 6, 7, 9]] = np.linalg.solve(M[np.ix_(r, r)], mom)
    if stop_at_latch:
        return Y, i_ev, t1, z_pre, z_post, qW_max, "latch", steps
    sol2 = solve_ivp(make_rhs(True), (t1, t_end), z_post, method="RK45", rtol=rtol, atol=atol,
                     max_step=max_step, dense_output=True, events=[ev_sunk])
    t2 = float(sol2.t[-1])
    sel = (t_eval > t1) & (t_eval <= t2)
    Y[sel] = sol2.sol(t_eval[sel]).T
    i_ev = int(np.count_nonzero(t_eval <= t2))
    qW_max = max(qW_max, float(np.max(sol2.y[2])))
    reason = "sunk" if sol2.t_events[0].size else "t_end"
    return Y, i_ev, t1, z_pre, z_post, qW_max, reason, steps + sol2.t.size - 1
