"""A compiled Dormand–Prince 5(4) integrator with dense output and event root-finding.

It is scipy's ``RK45`` (same tableau, error norm, step-size control, quartic dense output and
initial-step heuristic) written with numba so that a whole takeoff simulation runs in compiled
code. The right-hand side is chosen by ``model`` (0 takeoff, 1 impact, 2 righting) among the kernels of
:mod:`._kernels` and :mod:`._righting_kernels`; events are the model's switching surfaces (latch,
over-rotation, sinking, v = 0; righting: both latch faces, dive, qW = 90° and 10°).
Compiled functions are cached on disk (``cache=True``, in the user cache directory: :mod:`._jit`): the first
call in a fresh environment compiles for a few seconds, later processes load the cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels import L_BS, N_AUX, impact_rhs, impact_total, quiet, takeoff_mf_all, takeoff_rhs
from ._righting_kernels import N_RT_AUX, righting_rhs

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
N_EVENTS = 3   # takeoff and impact; the righting model has 5 (the size of ``direction`` decides)
QW_RIGHT_V = math.pi / 2          # the wing passes vertical (docs/model.md §8.6)
QW_RIGHT_U = math.radians(10.0)   # the wing comes down flat (docs/model.md §8.6)
QW_OVER = math.radians(170.0)  # over-rotation before a latch (docs/model.md §2.9)
Y_SUNK = -0.3                  # sunk (docs/model.md §2.9)


@njit(cache=True)
def _fun(model, mode, t, z, p, dz, M, f, aux, A, b, sol, work, efns, eP, n_eff):
    if model == 0:
        takeoff_rhs(t, z, p, mode, dz, M, f, aux, A, b, sol, efns, eP, n_eff)
    elif model == 2:
        righting_rhs(t, z, p, mode, dz, M, f, aux, A, b, sol, efns, eP, n_eff)
    else:
        impact_rhs(t, z, p, dz, work, f, M, efns, eP, n_eff)


@njit(cache=True)
def _events(model, mode, z, p, g):
    if model == 2:               # righting (docs/model.md §8.5-8.6)
        if mode == 0:
            g[0] = z[3]              # lower face: qB decreasing through 0
            g[1] = z[3] - 2.0 * math.pi  # upper face: qB increasing through 360°
        else:
            g[0] = 1.0
            g[1] = -1.0
        g[2] = z[1] + p[L_BS]        # dive: y < -L_BS
        g[3] = z[2] - QW_RIGHT_V     # t_V (decreasing, not terminal)
        g[4] = z[2] - QW_RIGHT_U     # t_U (decreasing, not terminal)
    elif model == 0:
        if mode == 0:
            g[0] = z[3]              # qB: the latch (decreasing through 0)
            g[1] = z[2] - QW_OVER    # qW > 170° before a latch
        else:
            g[0] = 1.0
            g[1] = -1.0
        g[2] = z[1] - Y_SUNK         # y < -0.3 m
    else:
        g[0] = z[1]                  # v = 0: point C (decreasing)
        g[1] = z[0]                  # x = 0 again: the wing left the water
        g[2] = 1.0


@njit(cache=True)
def _rms(v, n):
    acc = 0.0
    for i in range(n):
        acc += v[i] * v[i]
    return math.sqrt(acc / n)


@njit(cache=True)
def _dense(Q, t_old, h, y_old, t, out):
    x = (t - t_old) / h
    x2 = x * x
    x3 = x2 * x
    x4 = x3 * x
    for i in range(y_old.size):
        out[i] = y_old[i] + h * (Q[i, 0] * x + Q[i, 1] * x2 + Q[i, 2] * x3 + Q[i, 3] * x4)


# integrate's parts, compiled inline into it (``inline="always"``: one compiled function, operations unchanged)

@njit(cache=True, inline="always")
def _initial_step(model, mode, t, y, p, K, M, f, aux, A, b, sol, work, efns, eP, n_eff, err, y_tmp, rtol, atol,
                  interval, max_step):
    """scipy's ``select_initial_step`` from ``f0 = K[0]`` (evaluates the model once more, into ``K[1]``)."""
    n = y.size
    for i in range(n):
        err[i] = atol + abs(y[i]) * rtol
        y_tmp[i] = y[i] / err[i]
    d0 = _rms(y_tmp, n)
    for i in range(n):
        y_tmp[i] = K[0, i] / err[i]
    d1 = _rms(y_tmp, n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        y_tmp[i] = y[i] + h0 * K[0, i]
    _fun(model, mode, t + h0, y_tmp, p, K[1], M, f, aux, A, b, sol, work, efns, eP, n_eff)
    for i in range(n):
        y_tmp[i] = (K[1, i] - K[0, i]) / err[i]
    d2 = _rms(y_tmp, n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1, interval, max_step)


@njit(cache=True, inline="always")
def _rk_step(model, mode, t, y, h, t_new, p, K, y_tmp, y_new, err, M, f, aux, A, b, sol, work, efns, eP, n_eff,
             rtol, atol):
    """One Dormand-Prince step of size ``h`` to ``t_new``: the stages ``K``, ``y_new`` and the error norm."""
    n = y.size
    for s in range(1, 6):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            y_tmp[i] = y[i] + h * acc
        _fun(model, mode, t + _C[s] * h, y_tmp, p, K[s], M, f, aux, A, b, sol, work, efns, eP, n_eff)
    for i in range(n):
        acc = 0.0
        for j in range(6):
            acc += _B[j] * K[j, i]
        y_new[i] = y[i] + h * acc
    _fun(model, mode, t_new, y_new, p, K[6], M, f, aux, A, b, sol, work, efns, eP, n_eff)
    for i in range(n):
        acc = 0.0
        for j in range(7):
            acc += _E[j] * K[j, i]
        sc = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        err[i] = acc * h / sc
    return _rms(err, n)


@njit(cache=True, inline="always")
def _dense_coefficients(K, Q):
    """The dense-output coefficients ``Q = K^T P`` of the accepted step."""
    for i in range(Q.shape[0]):
        for j in range(4):
            acc = 0.0
            for s in range(7):
                acc += K[s, i] * _P[s, j]
            Q[i, j] = acc


@njit(cache=True, inline="always")
def _event_root(model, mode, k, t, t_new, h, y, Q, p, ga, gb, y_tmp, g_tmp):
    """The time of event ``k`` in (t, t_new]: Illinois (modified regula falsi) on the dense output."""
    a_t = t
    b_t = t_new
    side = 0
    for _ in range(100):
        c_t = (a_t * gb - b_t * ga) / (gb - ga)
        if not (a_t < c_t < b_t):
            c_t = 0.5 * (a_t + b_t)
        _dense(Q, t, h, y, c_t, y_tmp)
        _events(model, mode, y_tmp, p, g_tmp)
        gc = g_tmp[k]
        if gc == 0.0:
            a_t = c_t
            b_t = c_t
            break
        if (gc > 0.0) == (gb > 0.0):
            b_t = c_t
            gb = gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a_t = c_t
            ga = gc
            if side == 1:
                gb *= 0.5
            side = 1
        if b_t - a_t <= 4.0 * 2.220446049250313e-16 * abs(b_t) + 1e-15:
            break
    return b_t if abs(gb) < abs(ga) else a_t


@njit(cache=True, inline="always")
def _outputs(t_eval, i_eval, t_stop, t, t_new, h, y, y_new, Q, Y, y_tmp):
    """Fill ``Y`` at the output times in (t, t_stop]; returns the next unfilled output index."""
    n = y.size
    while i_eval < t_eval.size and t_eval[i_eval] <= t_stop:
        te = t_eval[i_eval]
        if te <= t:
            for i in range(n):
                Y[i_eval, i] = y[i]
        elif te == t_new:
            for i in range(n):
                Y[i_eval, i] = y_new[i]
        else:
            _dense(Q, t, h, y, te, y_tmp)
            for i in range(n):
                Y[i_eval, i] = y_tmp[i]
        i_eval += 1
    return i_eval


@njit(cache=True)
def integrate(model, mode, t_start, z_start, t_end, p, t_eval, i_eval, Y, rtol, atol, max_step,
              direction, terminal, ev_t, track, efns, eP, n_eff):
    """Integrate from (t_start, z_start) to t_end or the first terminal event.

    Fills ``Y[i]`` for the ``t_eval[i]`` (from index ``i_eval``) that fall in (t_start, t_stop], and
    ``ev_t[k]`` with the first time of each non-terminal event ``k`` (left as is when none).
    ``efns[:n_eff]`` are compiled effect hooks (``_kernels.EFFECT_SIG``), their parameters the rows of ``eP``.

    Returns
    -------
    status : int   0 reached t_end, 1 terminal event, -1 step size underflow
    t_stop : float
    z_stop : ndarray
    i_eval : int   next unfilled output index
    n_steps, n_fev : int
    event : int    index of the terminal event (-1 when none)
    track_max : float   largest value of z[track] at the accepted steps (track >= 0)
    """
    n = z_start.size
    M = np.empty((5, 5))
    f = np.empty(5)
    aux = np.empty(N_RT_AUX)  # the longest derived-signal vector (righting extends takeoff's)
    A = np.empty((5, 5))
    b = np.empty(5)
    sol = np.empty(5)
    work = np.empty(6)
    K = np.empty((7, n))
    Q = np.empty((n, 4))
    y = z_start.copy()
    y_new = np.empty(n)
    y_tmp = np.empty(n)
    err = np.empty(n)
    n_events = direction.size
    g_old = np.empty(n_events)
    g_new = np.empty(n_events)
    g_tmp = np.empty(n_events)
    t = t_start
    n_fev = 0
    n_steps = 0
    track_max = y[track] if track >= 0 else 0.0
    # f0 and the initial step (scipy's select_initial_step)
    _fun(model, mode, t, y, p, K[0], M, f, aux, A, b, sol, work, efns, eP, n_eff)
    n_fev += 1
    _events(model, mode, y, p, g_old)
    interval = t_end - t
    if interval <= 0.0:
        return 0, t, y, i_eval, 0, n_fev, -1, track_max
    h_abs = _initial_step(model, mode, t, y, p, K, M, f, aux, A, b, sol, work, efns, eP, n_eff, err, y_tmp, rtol,
                          atol, interval, max_step)
    n_fev += 1
    while True:
        # ---------------------------------------------------------------- one accepted step
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return -1, t, y, i_eval, n_steps, n_fev, -1, track_max
            h = h_abs
            t_new = t + h
            if t_new > t_end:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)
            en = _rk_step(model, mode, t, y, h, t_new, p, K, y_tmp, y_new, err, M, f, aux, A, b, sol, work, efns, eP,
                          n_eff, rtol, atol)
            n_fev += 6
            if en < 1.0:
                if en == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * en ** -0.2)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * en ** -0.2)
            rejected = True
        n_steps += 1
        _dense_coefficients(K, Q)
        # ---------------------------------------------------------------- events in (t, t_new]
        _events(model, mode, y_new, p, g_new)
        t_hit = np.inf
        k_hit = -1
        for k in range(n_events):
            up = g_old[k] <= 0.0 and g_new[k] >= 0.0
            down = g_old[k] >= 0.0 and g_new[k] <= 0.0
            fire = (direction[k] > 0 and up) or (direction[k] < 0 and down) or (direction[k] == 0 and (up or down))
            if not fire or g_old[k] == g_new[k]:
                continue
            root = _event_root(model, mode, k, t, t_new, h, y, Q, p, g_old[k], g_new[k], y_tmp, g_tmp)
            if terminal[k]:
                if root < t_hit:
                    t_hit = root
                    k_hit = k
            elif math.isnan(ev_t[k]) and not (model == 2 and k == 4 and not root > ev_t[3]):
                ev_t[k] = root  # (righting: t_U is the first qW = 10° crossing after t_V)
        t_stop = t_new if k_hit < 0 else t_hit
        # ---------------------------------------------------------------- outputs in (t, t_stop]
        i_eval = _outputs(t_eval, i_eval, t_stop, t, t_new, h, y, y_new, Q, Y, y_tmp)
        if k_hit >= 0:
            _dense(Q, t, h, y, t_hit, y_tmp)
            if track >= 0 and y_tmp[track] > track_max:
                track_max = y_tmp[track]
            return 1, t_hit, y_tmp.copy(), i_eval, n_steps, n_fev, k_hit, track_max
        for i in range(n):
            y[i] = y_new[i]
            K[0, i] = K[6, i]
        for k in range(n_events):
            g_old[k] = g_new[k]
        t = t_new
        if track >= 0 and y[track] > track_max:
            track_max = y[track]
        if t >= t_end:
            return 0, t, y, i_eval, n_steps, n_fev, -1, track_max


@njit(cache=True)
def takeoff_aux(t_arr, Z, p, out, mode_arr, efns, eP, n_eff):
    """Derived signals (``AUX_NAMES``) at every output row."""
    M = np.empty((5, 5))
    f = np.empty(5)
    aux = np.empty(N_AUX)
    for r in range(t_arr.size):
        takeoff_mf_all(t_arr[r], Z[r], p, M, f, aux, mode_arr[r], efns, eP, n_eff)
        for j in range(N_AUX):
            out[r, j] = aux[j]


@njit(cache=True)
def impact_aux(t_arr, Z, p, out, efns, eP, n_eff):
    """[V_S, A_f, F_B, F_V, m_eff, F_net] at every output row (m_eff and F_net with the effect hooks)."""
    work = np.empty(6)
    Q = np.empty(5)
    M = np.empty((5, 5))
    for r in range(Z.shape[0]):
        meff, F = impact_total(t_arr[r], Z[r], p, work, Q, M, efns, eP, n_eff)
        for j in range(4):
            out[r, j] = work[j]
        out[r, 4] = meff
        out[r, 5] = F


# Python-facing entry points (the raw compiled functions stay available as ``.compiled``)
integrate_q = quiet(integrate)
takeoff_aux_q = quiet(takeoff_aux)
impact_aux_q = quiet(impact_aux)
