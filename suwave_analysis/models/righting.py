"""Righting of a capsized wing (docs/model.md §8): the §2 model plus wing hydrostatics and strips.

The vehicle floats upside down, the body hanging from the nose hinge into the water
(:func:`capsized_state`). The §8.4 throttle pulse lifts the nose, the wing turns
over its trailing edge and falls onto its upright side; the body latches on either face of the wing
(§8.5). The run ends at ``t_end`` = 4 s or at a dive (y < −L_BS), and the outcome is classified over
the last second (§8.6): ``righted``, ``not_righted``, ``tumble`` or ``dive``.

>>> r = RightingModel().simulate()
>>> r.outcome, round(r.t_vertical_s, 4), round(r.t_righted_s, 4), r.latch_face
('righted', 0.4909, 0.7839, 'lower')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import ModelError
from . import _kernels as K
from . import _righting_kernels as R
from .base import Model
from .params import Parameter, Parameters
from .righting_equilibria import CapsizedState, solve_capsized
from .takeoff import STATE_NAMES, TakeoffResult, TakeoffState, apply_python_hooks, immersed_length, takeoff_params

__all__ = ["RightingModel", "RightingResult", "RightingState", "capsized_state", "righting_params", "classify_righting", "STARTS",
           "RIGHTED_BAND_DEG", "SETTLE_BAND_DEG"]

RTOL, ATOL, MAX_STEP = 1e-8, 1e-10, 4e-3   # docs/model.md §8.7
T_END = 4.0                                 # docs/model.md §8.6
GRID_S = 1e-3                               # the outcome grid (docs/model.md §8.6)
RIGHTED_BAND_DEG = 30.0                     # |w| <= 30° over the last second: righted
SETTLE_BAND_DEG = 2.0                       # t_settled band
RETURN_BAND_DEG = 90.0                      # |qW(t_end) - qW(t0)| < 90°: not_righted
STARTS = ("hanging", "latched", "forward")
DEG = math.pi / 180.0


def righting_params() -> Parameters:
    """docs/model.md §1–2 parameters plus the §8 ones (t_c, e_W, w_W); SI, angles in rad."""
    A = "ASSUMPTION (docs/model.md §8.2)"
    out = takeoff_params()
    out.add(Parameter("t_c", 0.30, "s", 0.0, 100.0, doc="throttle cut of the righting pulse (from the command)",
                      source="ASSUMPTION (docs/model.md §8.4)"))
    out.add(Parameter("e_W", 0.01605, "m", 1e-5, 0.2, doc="wing slab thickness", source=A))
    out.add(Parameter("w_W", 0.35, "m", 0.0, 5.0, doc="wing slab mean span", source=A))
    return out


def capsized_state(kind: str = "hanging", model: Any = None, params: Any = None, *,
                   stability: bool = True) -> CapsizedState:
    """A capsized equilibrium of docs/model.md §8.3 with its residual and linear stability report.

    Parameters
    ----------
    kind : {"hanging", "latched", "forward"}
    model : RightingModel, optional
        With its effects (default: the base model).
    params : mapping or Parameters, optional
        Overrides (SI); the equilibrium is solved again for them.
    stability : bool
        Compute the linear stability report.

    See :func:`~.righting_equilibria.solve_capsized`.

    Returns
    -------
    CapsizedState
        The equilibrium state, its residual and the linear stability report.
    """
    return solve_capsized(kind, RightingModel() if model is None else model, params, stability=stability)


def classify_righting(t: np.ndarray, qW: np.ndarray, t_start: float, t_end: float, dived: bool) -> dict:
    """Outcome and t_settled of docs/model.md §8.6 from qW [rad] on the 1 ms grid ``t`` [s].

    Returns ``{"outcome", "t_settled_s", "qW_min_deg"}``; t_settled is NaN for a dive.
    """
    sel = t >= t_start - 1e-12
    ts, q = t[sel], qW[sel]
    qmin = math.degrees(float(np.min(q))) if q.size else math.nan
    if dived or not q.size:
        return {"outcome": "dive", "t_settled_s": math.nan, "qW_min_deg": qmin}
    w = np.degrees(_wrap(q))
    last = ts >= t_end - 1.0 - 1e-9
    if np.all(np.abs(w[last]) <= RIGHTED_BAND_DEG):
        outcome = "righted"
    elif abs(math.degrees(q[-1] - q[0])) < RETURN_BAND_DEG:
        outcome = "not_righted"
    else:
        outcome = "tumble"
    off = np.abs(np.degrees(_wrap(np.radians(w - w[-1])))) > SETTLE_BAND_DEG
    t_settled = float(ts[np.nonzero(off)[0][-1]]) if off.any() else float(ts[0])
    return {"outcome": outcome, "t_settled_s": t_settled, "qW_min_deg": qmin}


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles [rad] wrapped into (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2 * np.pi)


class RightingState(TakeoffState):
    """What a righting effect's Python hooks see: :class:`TakeoffState` plus the §8.2 wing signals.

    Extra attributes: ``F_Bw`` (slab buoyancy [N]), ``s_a``, ``s_b`` (wetted stations [m]), ``l_wet``
    (wetted chord length [m]), ``F_strip`` (strip normal force along ŷW [N]).
    """

    def __init__(self, t: float, z: np.ndarray, aux: np.ndarray, values: Mapping[str, float], latched: bool):
        super().__init__(t, z, aux, values, latched)
        self.F_Bw = aux[R.A_FBW]
        self.s_a, self.s_b, self.l_wet = aux[R.A_SA], aux[R.A_SB], aux[R.A_LWET]
        self.F_strip = aux[R.A_FS]


@dataclass(frozen=True)
class RightingResult(TakeoffResult):
    """A simulated righting (the takeoff result's signals and marker helpers, plus the §8.6 events).

    Extra attributes
    ----------------
    start : str  the capsized start (``"hanging"``, ``"latched"``, ``"forward"`` or ``"custom"``)
    t_vertical_s, t_righted_s, t_settled_s : float  t_V, t_U, t_settled (NaN when absent)
    latch_face : str or None  ``"lower"`` / ``"upper"`` (None: no latch during the run)
    qW_min_deg, y_min_m : float  extremes on the 1 ms grid from t0
    start_latched : bool  the run starts latched (the latched capsize)
    """

    start: str = "hanging"
    t_vertical_s: float = math.nan
    t_righted_s: float = math.nan
    t_settled_s: float = math.nan
    latch_face: str | None = None
    qW_min_deg: float = math.nan
    y_min_m: float = math.nan
    start_latched: bool = False
    aux_names: ClassVar[tuple[str, ...]] = R.RT_AUX_NAMES
    what: ClassVar[str] = "righting"

    def initial_state(self) -> dict[str, float]:
        """{y_m, qW_deg, qB_deg} of the start state."""
        return {"y_m": float(self.z0[1]), "qW_deg": math.degrees(self.z0[2]), "qB_deg": math.degrees(self.z0[3])}

    def summary(self) -> dict[str, Any]:
        """Outcome, event times, latch, extremes, start state, parameters and effects (JSON-ready; None when absent)."""
        def opt(v: float) -> float | None:
            return v if math.isfinite(v) else None

        return {"outcome": self.outcome, "t_vertical_s": opt(self.t_vertical_s),
                "t_righted_s": opt(self.t_righted_s), "t_settled_s": opt(self.t_settled_s),
                "latch_face": self.latch_face, "latch_time_s": opt(self.latch_time_s),
                "latch_angle_deg": opt(self.latch_angle_deg), "qW_min_deg": opt(self.qW_min_deg),
                "y_min_m": opt(self.y_min_m), "start": self.start, "initial_state": self.initial_state(),
                "stop_reason": self.stop_reason, "method": self.method, "params": dict(self.params),
                "effects": list(self.effects)}


class RightingModel(Model):
    """The righting model of docs/model.md §8 plus effects.

    Every takeoff effect composes with ``+`` (the righting model is the §2 model plus wing forces), and
    so do the righting effects (``wing_skin_friction``). Compiled effects run on the fast path (the
    compiled Dormand–Prince of :mod:`._dopri`), others on the reference path (scipy ``solve_ivp``
    RK45 with the same equations in Python).
    """

    kind: ClassVar[str] = "righting"

    def base_params(self) -> Parameters:
        """docs/model.md §1–2 and §8 parameters (:func:`righting_params`)."""
        return righting_params()

    def vector(self, values: Mapping[str, float], L_I0: float = 0.0) -> np.ndarray:
        """The kernel's parameter vector (``_righting_kernels.RT_NAMES``) with L_I0 [m] (§8.1)."""
        v = dict(values)
        for eff in self.effects:
            if eff.kernel is not None:
                v[f"{eff.kernel}.on"] = 1.0
        p = R.righting_vector(v)
        p[K.L_I0] = L_I0
        return p

    # ------------------------------------------------------------------ pure right-hand side
    def _prepare(self, values: Mapping[str, float], compiled_kernel: bool = True) -> tuple:
        kernel = R.righting_mf if compiled_kernel else R.righting_mf.py_func
        effs = [(e, e.local(values)) for e in self._python_effects()]
        return kernel, self._jit_python(values), effs

    def mf(self, t: float, z: np.ndarray, p: np.ndarray, values: Mapping[str, float], latched: bool,
           prep: tuple | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M 5x5, f 5, aux) at (t, z) with every effect (Python evaluation of the kernels)."""
        kernel, jits, effs = prep if prep is not None else self._prepare(values)
        M = np.zeros((5, 5))
        f = np.zeros(5)
        aux = np.zeros(R.N_RT_AUX)
        kernel(t, z, p, M, f, aux)
        for hook, P in jits:
            hook(t, z, aux, p, P, int(latched), f, M)
        if effs:
            apply_python_hooks(RightingState(t, z, aux, values, latched), effs, M, f)
        return M, f, aux

    def dz(self, t: float, z: np.ndarray, p: np.ndarray, values: Mapping[str, float], latched: bool,
           prep: tuple | None = None) -> np.ndarray:
        """dz/dt of the 10-state vector (``STATE_NAMES``) in the free (False) or latched (True) mode."""
        M, f, _ = self.mf(t, z, p, values, latched, prep)
        idx = [0, 1, 2, 4] if latched else [0, 1, 2, 3, 4]
        out = np.empty(10)
        out[:5] = z[5:]
        acc = np.zeros(5)
        acc[idx] = np.linalg.solve(M[np.ix_(idx, idx)], f[idx])
        out[5:] = acc
        if latched:
            out[3] = 0.0
        return out

    def rhs(self, t: float, x: Any, u: Mapping[str, float] | None = None, params: Any = None) -> np.ndarray:
        """dx/dt of :data:`STATE_NAMES` as a pure ``rhs(t, x, u, params)``.

        ``u`` may hold ``"latched"`` (1: rigid, qB ≡ 0) and ``"L_I0"`` [m] (the lifted-water reference,
        default L_I of ``x``).
        """
        u = dict(u or {})
        z = np.asarray(x, dtype=float)
        values = self.resolve(params)
        L0 = float(u.get("L_I0", immersed_length(z[1], z[2] + z[3], values["L_BS"])))
        return self.dz(t, z, self.vector(values, L0), values, bool(u.get("latched", 0)))

    # ------------------------------------------------------------------ simulation
    def simulate(self, params: Any = None, t_end: float = T_END, *, start: str = "hanging", z0: Any = None,
                 latched: bool = False, method: str = "auto", rtol: float = RTOL, atol: float = ATOL,
                 max_step: float = MAX_STEP) -> RightingResult:
        """Simulate the righting manoeuvre.

        Parameters
        ----------
        params : Parameters, mapping of overrides, or None
        t_end : float
            End time [s from the command] (docs/model.md §8.6: 4 s); output every 1 ms from 0.
        start : {"hanging", "latched", "forward"}
            The capsized equilibrium to start from (docs/model.md §8.3), solved for these parameters.
        z0 : array_like, optional
            A custom start state (10 values, ``STATE_NAMES``) instead of ``start``.
        latched : bool
            Whether the custom ``z0`` is latched (qB ≡ 0); the ``start`` states set it themselves.
        method : {"auto", "fast", "reference"}
            Compiled Dormand–Prince (fast) or scipy ``solve_ivp`` RK45 with a Python right-hand side.
        rtol, atol, max_step : float
            Integrator settings (docs/model.md §8.7 defaults).

        Returns
        -------
        RightingResult
            The trajectory, derived signals, events and outcome.
        """
        from .righting_run import run_fast, run_reference

        values = self.resolve(params)
        hybrid = method == "auto"
        method = self._choose(method)
        if not t_end > 0 or t_end > 1000.0:
            raise ModelError(f"t_end must be in (0, 1000] s, found {t_end!r}")
        if z0 is None:
            if start not in STARTS:
                raise ModelError(f"start {start!r}: expected one of {', '.join(STARTS)}")
            eq = solve_capsized(start, self, values, stability=False)
            zi, latched = eq.z0.copy(), eq.latched
        else:
            zi = np.asarray(z0, dtype=float).copy()
            if zi.shape != (10,):
                raise ModelError(f"z0: found {zi.size} values, expected 10 ({', '.join(STATE_NAMES)})")
            start = "custom"
        p = self.vector(values, immersed_length(zi[1], zi[2] + zi[3], values["L_BS"]))
        t_eval = np.linspace(0.0, t_end, int(round(t_end / GRID_S)) + 1)
        t_start = min(values["t0"], t_end)
        if method == "fast":
            run = run_fast(self, p, values, zi, latched, t_start, t_end, t_eval, rtol, atol, max_step)
        else:
            prep = self._prepare(values, compiled_kernel=hybrid)
            run = run_reference(self, p, values, zi, latched, t_start, t_end, t_eval, rtol, atol, max_step, prep)
        return self._result(run, p, values, zi, latched, start, t_start, t_end, t_eval, method)

    def _result(self, run: dict, p, values, zi, latched, start, t_start, t_end, t_eval, method) -> RightingResult:
        n = run["n_out"]
        tt, Y = t_eval[:n], np.ascontiguousarray(run["Y"][:n])
        t_l = run["t_latch"]
        modes = np.ones(n, np.int64) if latched else (
            (tt > t_l).astype(np.int64) if math.isfinite(t_l) else np.zeros(n, np.int64))
        aux = np.empty((n, R.N_RT_AUX))
        R.righting_aux(tt, Y, p, aux, modes, None, np.zeros((1, 1)), 0)
        cls = classify_righting(tt, Y[:, 2], t_start, t_end, run["reason"] == "dive")
        sel = tt >= t_start - 1e-12
        y_min = float(np.min(Y[sel, 1])) if sel.any() else math.nan
        lat = math.isfinite(t_l)
        res = RightingResult(
            tt, Y, aux, t_l, math.degrees(run["z_pre"][2]) if lat else math.nan, cls["outcome"],
            math.degrees(float(np.max(Y[sel, 2]))) if sel.any() else math.nan, run["reason"], t_start, zi,
            run["z_pre"] if lat else None, run["z_post"] if lat else None, values,
            tuple(e.name for e in self.effects), method, run["n_steps"],
            start=start, t_vertical_s=run["t_V"], t_righted_s=run["t_U"], t_settled_s=cls["t_settled_s"],
            latch_face=run["face"], qW_min_deg=cls["qW_min_deg"], y_min_m=y_min, start_latched=bool(latched))
        for eff in self.effects:
            res = eff.measure(res, eff.local(values))
        return res

    def outcome(self, params: Any = None, **kwargs: Any) -> str:
        """The §8.6 outcome of one run (sweeps use it).

        Parameters
        ----------
        params : Parameters, mapping of overrides, or None
        **kwargs
            Passed to :meth:`simulate`.

        Returns
        -------
        str
            ``righted``, ``dive``, ``stuck`` ... (docs/model.md §8.6).
        """
        return self.simulate(params, **kwargs).outcome
