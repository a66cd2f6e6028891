"""Right-hand sides of the takeoff and impact models as scalar code (docs/model.md §2 and §3).

The functions here are plain Python first: the reference path (scipy ``solve_ivp``) calls the
Python originals (``.py_func``), and the fast path compiles the very same source with numba
(:func:`numba.njit`, ``cache=True``). Both therefore evaluate identical equations; only the
integrator differs. Built-in dynamic effects (``wing_aero``, ``water_inertia``, ``slosh``,
``added_mass``) are switched on by flags in the parameter vector.

Takeoff state (10): ``[x, y, qW, qB, s, xd, yd, qWd, qBd, sd]`` (``s`` is the slosh coordinate,
held at 0 without the slosh effect). Mode 0: free hinge; mode 1: latched (qB ≡ 0).
Impact state (2): ``[x, v]`` (submerged length [m], its rate [m/s]).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import _jit  # noqa: F401  (first: numba's cache goes to the user cache directory, not the package)
from numba import njit, types
from numba.extending import register_jitable
from numba.core.errors import NumbaExperimentalFeatureWarning



def quiet(fn):
    """Call a compiled function without numba's 'first-class function type is experimental' warning.

    Tuples of compiled effect hooks use numba's first-class function types; the feature works as
    needed here (tested), the warning would only repeat on every dispatch.
    """

    def wrapper(*args):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
            return fn(*args)

    wrapper.__name__ = getattr(fn, "__name__", "wrapper")
    wrapper.__doc__ = fn.__doc__
    wrapper.compiled = fn
    return wrapper

#: signature of a compiled effect hook (``Effect.jit``):
#: ``hook(t, z, aux, p, P, latched, Q, M)`` adds generalised forces to Q (5) and mass terms to M (5x5).
#: takeoff: z the 10 states, aux ``AUX_NAMES``, p the ``TK_NAMES`` vector; impact: z = [x, v],
#: aux = [V_S, A_f, F_B, F_V, m_eff, F_net], p the ``IM_NAMES`` vector, Q[0] force [N], M[0, 0] mass [kg].
#: P holds the effect's own values in ``PARAMS`` order.
EFFECT_SIG = types.void(types.float64, types.float64[::1], types.float64[::1], types.float64[::1],
                        types.float64[::1], types.int64, types.float64[::1], types.float64[:, ::1])
MAX_JIT = 6  # compiled effect hooks per model on the fast path (more run on the reference path)
# The hooks travel as a tuple of exactly the model's hooks (one compiled variant per tuple length, cached
# on disk) or as None when there are none: typing a tuple of functions costs ~0.1-0.5 ms per call.


def _noop_hook(t, z, aux, p, P, latched, Q, M):
    return None


noop_hook = njit(EFFECT_SIG, cache=True)(_noop_hook)

# ---------------------------------------------------------------------------- takeoff layout
TK_NAMES = (
    "T_ss", "tau", "t0", "qC", "L_WS", "h_WS", "S_B", "w_B", "w_T", "L_P", "eta", "k", "b", "C_D",
    "m_W", "m_B", "Lx_W", "Ly_W", "Lx_B", "Ly_B", "L_BM", "L_BS", "I_W", "I_B", "rho", "g", "L_I0",
    "wing_aero.on", "wing_aero.A_W", "wing_aero.L_AC", "wing_aero.rho_air", "wing_aero.c_bar", "wing_aero.C_m0",
    "water_inertia.on", "water_inertia.chi",
    "slosh.on", "slosh.f_s", "slosh.zeta_s",
)
(T_SS, TAU, T0, QC, L_WS, H_WS, S_B, W_B, W_T, L_P, ETA, K_C, B_C, C_D,
 M_W, M_B, LX_W, LY_W, LX_B, LY_B, L_BM, L_BS, I_W, I_B, RHO, G, L_I0,
 WA_ON, WA_A, WA_L, WA_RHO, WA_C, WA_CM0,
 WI_ON, WI_CHI,
 SL_ON, SL_F, SL_Z) = range(len(TK_NAMES))

#: derived signals the takeoff kernel reports per evaluation (column names with units)
AUX_NAMES = (
    "thetaB_rad", "L_I_m", "s_c_m", "m_P_kg", "T_N", "y_S_m", "F_buoy_N", "F_hydro_x_N", "F_hydro_y_N",
    "F_contact_n_N", "F_contact_drag_N", "m_in_kg", "F_aero_x_N", "F_aero_y_N",
    "r_c_x_m", "r_c_y_m", "r_S_x_m", "r_S_y_m", "r_P_x_m", "r_P_y_m",
)
N_AUX = len(AUX_NAMES)
NZ = 10  # takeoff state size
NQ = 5   # generalised coordinates (x, y, qW, qB, s)


# The takeoff kernel's parts: plain Python functions (the reference path calls them as they are, through
# ``takeoff_mf.py_func``) that numba inlines into the compiled kernel (``register_jitable(inline="always")``), so
# the compiled code and every floating-point operation, in its order, are those of one function.

@register_jitable(inline="always")
def immersion(y, sB, LBS):
    """Immersed length ``L_I`` of the body segment s in [0, L_BS] and its centre ``s_c`` (docs/model.md §2.3)."""
    yb = y - LBS * sB
    if y < 0.0 and yb < 0.0:
        LI = LBS
        sc = 0.5 * LBS
    elif y >= 0.0 and yb >= 0.0:
        LI = 0.0
        sc = 0.0
    else:
        sstar = y / sB
        if yb < 0.0:
            LI = LBS - sstar
            sc = 0.5 * (sstar + LBS)
        else:
            LI = sstar
            sc = 0.5 * sstar
    return LI, sc


@register_jitable(inline="always")
def mass_matrix(p, M, f, mW, mB, mP, m_in, rWx, rWy, rBx, rBy, rPx, rPy, rcx, rcy, LPs, sc):
    """Zero ``f`` and fill the 5x5 mass matrix ``M`` (without the slosh row); returns B's first moments.

    Returns ``(Sx_i, Sy_i, Sx_g, mt_g)``: first moments of B's inertial and heavy masses (``m_in`` has no
    weight) and the heavy total mass.
    """
    Sx_i = mB * rBx + mP * rPx + m_in * rcx        # first moments of B's inertial masses
    Sy_i = mB * rBy + mP * rPy + m_in * rcy
    Sx_g = mB * rBx + mP * rPx                     # ... of B's heavy masses (m_in has no weight)
    IBcm = p[I_B] - mB * (p[LX_B] ** 2 + p[LY_B] ** 2)
    JB = IBcm + mB * (rBx * rBx + rBy * rBy) + mP * LPs * LPs + m_in * sc * sc
    JW = p[I_W] + mW * (rWx * rWx + rWy * rWy)
    mt_i = mW + mB + mP + m_in
    mt_g = mW + mB + mP
    for i in range(5):
        f[i] = 0.0
        for j in range(5):
            M[i, j] = 0.0
    M[0, 0] = mt_i
    M[1, 1] = mt_i
    M[0, 2] = -(mW * rWy + Sy_i)
    M[0, 3] = -Sy_i
    M[1, 2] = mW * rWx + Sx_i
    M[1, 3] = Sx_i
    M[2, 2] = JW + JB
    M[2, 3] = JB
    M[3, 3] = JB
    M[2, 0] = M[0, 2]
    M[3, 0] = M[0, 3]
    M[2, 1] = M[1, 2]
    M[3, 1] = M[1, 3]
    M[3, 2] = M[2, 3]
    return Sx_i, Sy_i, Sx_g, mt_g


@register_jitable(inline="always")
def body_hydro(p, LI, xd, yd, thd, rcx, rcy, sB, cB):
    """Buoyancy ``F_B`` and the body's cross-flow drag (``F_hx``, ``F_hy``) at its immersed centre, and their
    moment about Wo; for ``L_I > 0``."""
    rho = p[RHO]
    FB = p[ETA] * rho * p[G] * p[S_B] * LI
    tau_B = rcx * FB
    vcx = xd - thd * rcy
    vcy = yd + thd * rcx
    vn = -vcx * sB + vcy * cB
    coef = -rho * p[W_B] * LI * math.sqrt(vcx * vcx + vcy * vcy) * vn
    Fhx = -coef * sB
    Fhy = coef * cB
    tau_h = rcx * Fhy - rcy * Fhx
    return FB, Fhx, Fhy, tau_B + tau_h


@register_jitable(inline="always")
def wing_contact(p, yS, xd, yd, qWd, rSx, rSy):
    """Normal force ``F_n`` (spring-damper, never pulling) and drag ``F_F`` of the wing's contact W_S with the
    water; for ``y_S < 0``."""
    ydS = yd + qWd * rSx
    Fn = -p[K_C] * yS - p[B_C] * ydS
    if Fn < 0.0:
        Fn = 0.0
    xdS = xd - qWd * rSy
    FF = -0.5 * p[C_D] * p[RHO] * p[W_T] * (-yS) * abs(xdS) * xdS
    return Fn, FF


@register_jitable(inline="always")
def wing_aero(p, xd, yd, qWd, cW, sW):
    """The ``wing_aero`` effect: the wing's air force (``F_Ax``, ``F_Ay``) and its moment about Wo."""
    rAx = -p[WA_L] * cW
    rAy = -p[WA_L] * sW
    vAx = xd - qWd * rAy
    vAy = yd + qWd * rAx
    vA2 = vAx * vAx + vAy * vAy
    vn = -vAx * sW + vAy * cW
    coef = -p[WA_RHO] * p[WA_A] * math.sqrt(vA2) * vn
    FAx = -coef * sW
    FAy = coef * cW
    return FAx, FAy, rAx * FAy - rAy * FAx + 0.5 * p[WA_RHO] * vA2 * p[WA_A] * p[WA_C] * p[WA_CM0]


@register_jitable(inline="always")
def slosh_row(p, M, f, mP, s, sd, thd, sB, cB, LPs):
    """The ``slosh`` effect: the s-row of ``M`` and ``f`` and its coupling; returns the Coriolis force
    ``2 m_P ṡ θ̇B`` (along ŷB)."""
    cor = 2.0 * mP * sd * thd
    M[0, 4] = -mP * cB
    M[1, 4] = -mP * sB
    M[4, 0] = -cB                       # the s-row is written per unit mass
    M[4, 1] = -sB
    M[4, 4] = 1.0
    w = 2.0 * math.pi * p[SL_F]
    f[4] = p[G] * sB + LPs * thd * thd - w * w * s - 2.0 * p[SL_Z] * w * sd
    return cor


@register_jitable(inline="always")
def fill_aux(aux, th, LI, sc, mP, T, yS, FB, Fhx, Fhy, Fn, FF, m_in, FAx, FAy, rcx, rcy, rSx, rSy, rPx, rPy):
    """Write the derived signals :data:`AUX_NAMES` into ``aux``."""
    aux[0] = th
    aux[1] = LI
    aux[2] = sc
    aux[3] = mP
    aux[4] = T
    aux[5] = yS
    aux[6] = FB
    aux[7] = Fhx
    aux[8] = Fhy
    aux[9] = Fn
    aux[10] = FF
    aux[11] = m_in
    aux[12] = FAx
    aux[13] = FAy
    aux[14] = rcx
    aux[15] = rcy
    aux[16] = rSx
    aux[17] = rSy
    aux[18] = rPx
    aux[19] = rPy


@njit(cache=True)
def takeoff_mf(t, z, p, M, f, aux):
    """Fill the 5x5 mass matrix ``M``, the generalised forces ``f`` and ``aux`` at (t, z)."""
    y = z[1]
    qW = z[2]
    qB = z[3]
    s = z[4]
    xd = z[5]
    yd = z[6]
    qWd = z[7]
    qBd = z[8]
    sd = z[9]
    th = qW + qB
    thd = qWd + qBd
    cW = math.cos(qW)
    sW = math.sin(qW)
    cB = math.cos(th)
    sB = math.sin(th)
    g = p[G]
    rho = p[RHO]
    mW = p[M_W]
    mB = p[M_B]
    LBS = p[L_BS]
    eta = p[ETA]
    SB = p[S_B]
    # points (vectors from Wo in N); x̂W=(cW,sW), ŷW=(-sW,cW), x̂B=(cB,sB), ŷB=(-sB,cB)
    rWx = -p[LX_W] * cW - p[LY_W] * sW
    rWy = -p[LX_W] * sW + p[LY_W] * cW
    rBx = -p[LX_B] * cB - p[LY_B] * sB
    rBy = -p[LX_B] * sB + p[LY_B] * cB
    LI, sc = immersion(y, sB, LBS)
    lifted = p[L_I0] - LI
    if lifted < 0.0:
        lifted = 0.0
    elif lifted > LBS:
        lifted = LBS
    mP = (1.0 - eta) * rho * SB * lifted
    slosh = p[SL_ON] != 0.0
    LPs = p[L_P] + s if slosh else p[L_P]
    rPx = -LPs * cB
    rPy = -LPs * sB
    rcx = -sc * cB
    rcy = -sc * sB
    m_in = 0.0
    if p[WI_ON] != 0.0 and LI > 0.0:
        m_in = p[WI_CHI] * (1.0 - eta) * rho * SB * LI
    Sx_i, Sy_i, Sx_g, mt_g = mass_matrix(p, M, f, mW, mB, mP, m_in, rWx, rWy, rBx, rBy, rPx, rPy, rcx, rcy, LPs, sc)
    # ------------------------------------------------------------------ gravity and inertial bias
    fx = mW * qWd * qWd * rWx + thd * thd * Sx_i
    fy = mW * qWd * qWd * rWy + thd * thd * Sy_i - mt_g * g
    tW = -g * (mW * rWx + Sx_g)  # moments on the qW row (all bodies)
    tB = -g * Sx_g               # moments on the qB row (body B only)
    # ------------------------------------------------------------------ thrust at B_M = +L_BM x̂B
    dt = t - p[T0]
    T = p[T_SS] * -math.expm1(-dt / p[TAU]) if dt >= 0.0 else 0.0
    ang = th + p[QC]
    FTx = T * math.cos(ang)
    FTy = T * math.sin(ang)
    tau_T = p[L_BM] * (cB * FTy - sB * FTx)
    fx += FTx
    fy += FTy
    tW += tau_T
    tB += tau_T
    # ------------------------------------------------------------------ buoyancy and body hydrodynamics
    FB = 0.0
    Fhx = 0.0
    Fhy = 0.0
    if LI > 0.0:
        FB, Fhx, Fhy, tau = body_hydro(p, LI, xd, yd, thd, rcx, rcy, sB, cB)
        fx += Fhx
        fy += FB + Fhy
        tW += tau
        tB += tau
    # ------------------------------------------------------------------ wing-water contact at W_S
    rSx = -p[L_WS] * cW - p[H_WS] * sW
    rSy = -p[L_WS] * sW + p[H_WS] * cW
    yS = y + rSy
    Fn = 0.0
    FF = 0.0
    if yS < 0.0:
        Fn, FF = wing_contact(p, yS, xd, yd, qWd, rSx, rSy)
        fx += FF
        fy += Fn
        tW += rSx * Fn - rSy * FF
    # ------------------------------------------------------------------ effect: wing_aero (on W)
    FAx = 0.0
    FAy = 0.0
    if p[WA_ON] != 0.0:
        FAx, FAy, tau_A = wing_aero(p, xd, yd, qWd, cW, sW)
        fx += FAx
        fy += FAy
        tW += tau_A
    # ------------------------------------------------------------------ effect: slosh coordinate s
    if slosh:
        cor = slosh_row(p, M, f, mP, s, sd, thd, sB, cB, LPs)
        fx += -cor * sB
        fy += cor * cB
        tW += -cor * LPs
        tB += -cor * LPs
    else:
        M[4, 4] = 1.0
    f[0] = fx
    f[1] = fy
    f[2] = tW
    f[3] = tB
    fill_aux(aux, th, LI, sc, mP, T, yS, FB, Fhx, Fhy, Fn, FF, m_in, FAx, FAy, rcx, rcy, rSx, rSy, rPx, rPy)


@njit(cache=True)
def solve_small(A, b, n, out):
    """Solve A[:n,:n] x = b[:n] by Gaussian elimination with partial pivoting (A and b are destroyed)."""
    for k in range(n):
        piv = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                piv = i
        if piv != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[piv, j]
                A[piv, j] = tmp
            tmp = b[k]
            b[k] = b[piv]
            b[piv] = tmp
        d = A[k, k]
        for i in range(k + 1, n):
            fac = A[i, k] / d
            if fac != 0.0:
                for j in range(k, n):
                    A[i, j] -= fac * A[k, j]
                b[i] -= fac * b[k]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * out[j]
        out[i] = acc / A[i, i]


@njit(cache=True)
def takeoff_mf_all(t, z, p, M, f, aux, mode, efns, eP, n_eff):
    """takeoff_mf plus the compiled effect hooks ``efns[:n_eff]`` (parameters in the rows of eP)."""
    takeoff_mf(t, z, p, M, f, aux)
    if efns is not None:  # None: no hooks (numba prunes this branch at compile time)
        for k in range(n_eff):
            efns[k](t, z, aux, p, eP[k], mode, f, M)


@njit(cache=True, inline="always")
def accelerations(mode, z, M, f, A, b, sol, dz):
    """dz from M, f in ``mode`` (0 free hinge, 1 latched: row and column qB dropped); work arrays reused.

    The takeoff's and the righting's right-hand side (:mod:`._righting_kernels`) both end here.
    """
    for i in range(5):
        dz[i] = z[5 + i]
    if mode == 0:
        for i in range(5):
            b[i] = f[i]
            for j in range(5):
                A[i, j] = M[i, j]
        solve_small(A, b, 5, sol)
        for i in range(5):
            dz[5 + i] = sol[i]
    else:  # latched: drop row and column qB
        for ii in range(4):
            i = ii if ii < 3 else 4
            b[ii] = f[i]
            for jj in range(4):
                j = jj if jj < 3 else 4
                A[ii, jj] = M[i, j]
        solve_small(A, b, 4, sol)
        dz[3] = 0.0
        dz[8] = 0.0
        dz[5] = sol[0]
        dz[6] = sol[1]
        dz[7] = sol[2]
        dz[9] = sol[3]


@njit(cache=True)
def takeoff_rhs(t, z, p, mode, dz, M, f, aux, A, b, sol, efns, eP, n_eff):
    """dz/dt of the takeoff state in ``mode`` (0 free hinge, 1 latched); work arrays are reused."""
    takeoff_mf_all(t, z, p, M, f, aux, mode, efns, eP, n_eff)
    accelerations(mode, z, M, f, A, b, sol, dz)


@njit(cache=True)
def latch_map(t, z, p, M, f, aux, A, b, sol, efns, eP, n_eff):
    """Perfectly plastic latch (docs/model.md §2.8): momenta of every coordinate but qB are conserved."""
    z[3] = 0.0
    takeoff_mf_all(t, z, p, M, f, aux, 1, efns, eP, n_eff)
    conserve_momenta(z, M, A, b, sol)


@njit(cache=True)
def conserve_momenta(z, M, A, b, sol):
    """The latch's velocity jump: with qB held, the generalised momenta of x, y, qW and s are conserved.

    ``M`` is the mass matrix at the latched configuration (computed by the caller's ``mf_all``).
    """
    for ii in range(4):
        i = ii if ii < 3 else 4
        acc = 0.0
        for j in range(5):
            acc += M[i, j] * z[5 + j]
        b[ii] = acc
        for jj in range(4):
            j = jj if jj < 3 else 4
            A[ii, jj] = M[i, j]
    solve_small(A, b, 4, sol)
    z[5] = sol[0]
    z[6] = sol[1]
    z[7] = sol[2]
    z[8] = 0.0
    z[9] = sol[3]


# ---------------------------------------------------------------------------- impact layout
IM_NAMES = ("m", "C_B", "C_V", "e", "phi", "geometry", "cone_half_angle", "rho", "g",
            "added_mass.on", "added_mass.mu_a")
(IM_M, IM_CB, IM_CV, IM_E, IM_PHI, IM_GEOM, IM_CONE, IM_RHO, IM_G, AM_ON, AM_MU) = range(len(IM_NAMES))


@njit(cache=True)
def impact_forces(x, v, p, out):
    """out = [V_S, A_f, F_B, F_V, effective mass, net force into the water]."""
    xc = x if x > 0.0 else 0.0
    if p[IM_GEOM] == 0.0:  # wedge: V_S = e tanφ x², A_f = 2 e tanφ x
        K = p[IM_E] * math.tan(p[IM_PHI])
        VS = K * xc * xc
        Af = 2.0 * K * xc
    else:                  # cone: V_S = π tan²θ x³/3, A_f = π tan²θ x²
        k2 = math.pi * math.tan(p[IM_CONE]) ** 2
        VS = k2 * xc * xc * xc / 3.0
        Af = k2 * xc * xc
    m = p[IM_M]
    FB = p[IM_CB] * p[IM_RHO] * p[IM_G] * VS
    FV = p[IM_CV] * Af * abs(v) * v
    meff = m
    F = m * p[IM_G] - FB - FV
    if p[AM_ON] != 0.0:
        meff += p[AM_MU] * xc
        if xc > 0.0:  # momentum given to the added mass mu_a x: d(m_a v)/dt - m_a dv/dt = mu_a |v| v
            F -= p[AM_MU] * abs(v) * v
    out[0] = VS
    out[1] = Af
    out[2] = FB
    out[3] = FV
    out[4] = meff
    out[5] = F


@njit(cache=True)
def impact_total(t, z, p, work, Q, M, efns, eP, n_eff):
    """(effective mass, net force) with the compiled effect hooks."""
    impact_forces(z[0], z[1], p, work)
    meff = work[4]
    F = work[5]
    if efns is not None:  # None: no hooks (numba prunes this branch at compile time)
        for i in range(5):
            Q[i] = 0.0
            for j in range(5):
                M[i, j] = 0.0
        for k in range(n_eff):
            efns[k](t, z, work, p, eP[k], 0, Q, M)
        meff += M[0, 0]
        F += Q[0]
    return meff, F


@njit(cache=True)
def impact_rhs(t, z, p, dz, work, Q, M, efns, eP, n_eff):
    meff, F = impact_total(t, z, p, work, Q, M, efns, eP, n_eff)
    dz[0] = z[1]
    dz[1] = F / meff


def python_kernels():
    """The uncompiled originals (for the reference path): (takeoff_mf, impact_forces)."""
    return takeoff_mf.py_func, impact_forces.py_func


def takeoff_vector(values) -> np.ndarray:
    """The takeoff parameter vector (layout :data:`TK_NAMES`) from a value mapping; effects off when absent."""
    p = np.zeros(len(TK_NAMES))
    for i, name in enumerate(TK_NAMES):
        if name in values:
            p[i] = values[name]
    return p


def impact_vector(values) -> np.ndarray:
    """The impact parameter vector (layout :data:`IM_NAMES`)."""
    p = np.zeros(len(IM_NAMES))
    for i, name in enumerate(IM_NAMES):
        if name in values:
            p[i] = values[name]
    return p
