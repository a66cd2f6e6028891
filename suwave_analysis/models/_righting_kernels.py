"""Right-hand side of the righting model as scalar code (docs/model.md §8).

The righting model is the §2 takeoff model (:func:`._kernels.takeoff_mf`, unchanged) plus the wing
forces of §8.2 (slab buoyancy clipped at the waterline, strip hydrodynamics with 16-point
Gauss–Legendre) and the §8.4 throttle pulse. As in :mod:`._kernels`, every function is plain Python
first (the reference path calls ``.py_func``) and compiled with numba for the fast path.

Parameter vector: :data:`RT_NAMES` = :data:`._kernels.TK_NAMES` followed by the righting parameters,
so the takeoff kernel and every compiled takeoff effect hook read it unchanged. Derived signals:
:data:`RT_AUX_NAMES` = :data:`._kernels.AUX_NAMES` followed by the wing-force signals.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels import (AUX_NAMES, G, L_BM, L_WS, N_AUX, QC, RHO, T0, T_SS, TAU, TK_NAMES, accelerations,
                       conserve_momenta, takeoff_mf)

RT_EXTRA = ("t_c", "e_W", "w_W")
RT_NAMES = TK_NAMES + RT_EXTRA
T_C, E_W, W_W = (len(TK_NAMES) + i for i in range(len(RT_EXTRA)))

RT_AUX_EXTRA = ("F_Bw_N", "x_w_m", "y_w_m", "A_w_m2", "F_strip_N", "M_strip_Nm", "s_a_m", "s_b_m",
                "l_wet_m", "Q_strip_x_N", "Q_strip_y_N")
RT_AUX_NAMES = AUX_NAMES + RT_AUX_EXTRA
N_RT_AUX = len(RT_AUX_NAMES)
(A_FBW, A_XW, A_YW, A_AW, A_FS, A_MS, A_SA, A_SB, A_LWET, A_QSX, A_QSY) = (N_AUX + i for i in range(len(RT_AUX_EXTRA)))

#: 16-point Gauss–Legendre nodes and weights on [-1, 1] (docs/model.md §8.2)
GL_X, GL_W = np.polynomial.legendre.leggauss(16)


@njit(cache=True)
def pulse_thrust(t, p):
    """The §8.4 throttle pulse: the §1 step, cut at t_c and spun down with the same τ [N]."""
    tau = p[TAU]
    if t <= p[T_C]:
        dt = t - p[T0]
        return p[T_SS] * -math.expm1(-dt / tau) if dt >= 0.0 else 0.0
    dc = p[T_C] - p[T0]
    Tc = p[T_SS] * -math.expm1(-dc / tau) if dc >= 0.0 else 0.0
    return Tc * math.exp(-(t - p[T_C]) / tau)


@njit(cache=True)
def _clipped_edge(xa, ya, xb, yb):
    """Green's-theorem terms (2A, 6A x_c, 6A y_c) of the edge a→b clipped to y <= 0.

    The closing pieces along the waterline (y = 0) add nothing to any of the three integrals, so the
    clipped polygon's area and centroid are sums of the clipped edges of the original one
    (Sutherland–Hodgman against one half-plane, accumulated edge by edge).
    """
    a_in = ya <= 0.0
    b_in = yb <= 0.0
    if not a_in and not b_in:
        return 0.0, 0.0, 0.0
    if a_in != b_in:
        r = ya / (ya - yb)
        xc = xa + r * (xb - xa)
        if a_in:
            xb, yb = xc, 0.0
        else:
            xa, ya = xc, 0.0
    cr = xa * yb - xb * ya
    return cr, (xa + xb) * cr, (ya + yb) * cr


@njit(cache=True)
def slab_buoyancy(x, y, c, s, p):
    """Slab of §8.2 clipped to y <= 0: (area A_w [m²], centroid x_w, y_w [m], N frame, absolute).

    ``c``, ``s`` are cos qW and sin qW.
    """
    h = 0.5 * p[E_W]
    L = p[L_WS]
    # corners (u, v) = (0, +h), (0, -h), (-L, -h), (-L, +h) in N
    x0, y0 = x - h * s, y + h * c
    x1, y1 = x + h * s, y - h * c
    x2, y2 = x - L * c + h * s, y - L * s - h * c
    x3, y3 = x - L * c - h * s, y - L * s + h * c
    a0, b0, c0 = _clipped_edge(x0, y0, x1, y1)
    a1, b1, c1 = _clipped_edge(x1, y1, x2, y2)
    a2, b2, c2 = _clipped_edge(x2, y2, x3, y3)
    a3, b3, c3 = _clipped_edge(x3, y3, x0, y0)
    area2 = a0 + a1 + a2 + a3
    if area2 == 0.0:
        return 0.0, x, 0.0
    return 0.5 * abs(area2), (b0 + b1 + b2 + b3) / (3.0 * area2), (c0 + c1 + c2 + c3) / (3.0 * area2)


@njit(cache=True)
def wetted_interval(y, cW, sW, p):
    """Wetted stations (s_a, s_b) of §8.2 (lower face under water); s_b <= s_a when dry."""
    L = p[L_WS]
    h0 = y - 0.5 * p[E_W] * abs(cW)  # lower-face height at s: h0 - s sin qW
    if sW == 0.0:
        return (0.0, L) if h0 < 0.0 else (0.0, 0.0)
    s0 = h0 / sW
    if sW > 0.0:  # wetted for s > s0
        a = s0 if s0 > 0.0 else 0.0
        return a, (L if a < L else a)
    b = s0 if s0 < L else L  # wetted for s < s0
    return 0.0, (b if b > 0.0 else 0.0)


@njit(cache=True)
def strip_force(z, c, s, p, sa, sb):
    """(F_n along ŷW [N], M_n about Wo [N m]) of the strip hydrodynamics on [sa, sb] (§8.2).

    ``c``, ``s`` are cos qW and sin qW.
    """
    if sb <= sa:
        return 0.0, 0.0
    xd = z[5]
    yd = z[6]
    qWd = z[7]
    vt = xd * c + yd * s
    vn0 = -xd * s + yd * c
    half = 0.5 * (sb - sa)
    mid = 0.5 * (sb + sa)
    Fi = 0.0
    Mi = 0.0
    for k in range(GL_X.size):
        st = mid + half * GL_X[k]
        vn = vn0 - st * qWd
        q = math.sqrt(vt * vt + vn * vn) * vn * GL_W[k]
        Fi += q
        Mi += st * q
    k = p[RHO] * p[W_W] * half
    return -k * Fi, k * Mi


@njit(cache=True)
def righting_mf(t, z, p, M, f, aux):
    """Fill M (5x5), f (5) and aux (:data:`RT_AUX_NAMES`) of the righting model at (t, z)."""
    takeoff_mf(t, z, p, M, f, aux)
    x = z[0]
    y = z[1]
    qW = z[2]
    # ---------------------------------------------------------------- thrust: the §8.4 pulse replaces the step
    T = pulse_thrust(t, p)
    dT = T - aux[4]
    if dT != 0.0:
        th = aux[0]
        ang = th + p[QC]
        Fx = dT * math.cos(ang)
        Fy = dT * math.sin(ang)
        tq = p[L_BM] * (math.cos(th) * Fy - math.sin(th) * Fx)
        f[0] += Fx
        f[1] += Fy
        f[2] += tq
        f[3] += tq
        aux[4] = T
    # ---------------------------------------------------------------- slab buoyancy (on W)
    cW = math.cos(qW)
    sW = math.sin(qW)
    Aw, xw, yw = slab_buoyancy(x, y, cW, sW, p)
    FBw = p[RHO] * p[G] * p[W_W] * Aw
    f[1] += FBw
    f[2] += (xw - x) * FBw
    # ---------------------------------------------------------------- strip hydrodynamics (on W)
    sa, sb = wetted_interval(y, cW, sW, p)
    Fn, Mn = strip_force(z, cW, sW, p, sa, sb)
    Qx = -Fn * sW
    Qy = Fn * cW
    f[0] += Qx
    f[1] += Qy
    f[2] += Mn
    aux[A_FBW] = FBw
    aux[A_XW] = xw - x
    aux[A_YW] = yw
    aux[A_AW] = Aw
    aux[A_FS] = Fn
    aux[A_MS] = Mn
    aux[A_SA] = sa
    aux[A_SB] = sb
    aux[A_LWET] = sb - sa if sb > sa else 0.0
    aux[A_QSX] = Qx
    aux[A_QSY] = Qy


@njit(cache=True)
def righting_mf_all(t, z, p, M, f, aux, mode, efns, eP, n_eff):
    """righting_mf plus the compiled effect hooks ``efns[:n_eff]``."""
    righting_mf(t, z, p, M, f, aux)
    if efns is not None:
        for k in range(n_eff):
            efns[k](t, z, aux, p, eP[k], mode, f, M)


@njit(cache=True)
def righting_rhs(t, z, p, mode, dz, M, f, aux, A, b, sol, efns, eP, n_eff):
    """dz/dt of the righting state in ``mode``; work arrays are reused."""
    righting_mf_all(t, z, p, M, f, aux, mode, efns, eP, n_eff)
    accelerations(mode, z, M, f, A, b, sol, dz)


@njit(cache=True)
def righting_latch_map(t, z, p, M, f, aux, A, b, sol, efns, eP, n_eff):
    """§8.5 / §2.8 latch: qB := 0, generalised momenta of every coordinate but qB conserved."""
    z[3] = 0.0
    righting_mf_all(t, z, p, M, f, aux, 1, efns, eP, n_eff)
    conserve_momenta(z, M, A, b, sol)


@njit(cache=True)
def righting_aux(t_arr, Z, p, out, mode_arr, efns, eP, n_eff):
    """Derived signals (:data:`RT_AUX_NAMES`) at every output row."""
    M = np.empty((5, 5))
    f = np.empty(5)
    aux = np.empty(N_RT_AUX)
    for r in range(t_arr.size):
        righting_mf_all(t_arr[r], Z[r], p, M, f, aux, mode_arr[r], efns, eP, n_eff)
        for j in range(N_RT_AUX):
            out[r, j] = aux[j]


def righting_vector(values) -> np.ndarray:
    """The righting parameter vector (layout :data:`RT_NAMES`) from a value mapping; effects off when absent."""
    p = np.zeros(len(RT_NAMES))
    for i, name in enumerate(RT_NAMES):
        if name in values:
            p[i] = values[name]
    return p
