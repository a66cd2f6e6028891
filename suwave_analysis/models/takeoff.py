"""Planar two-body takeoff with a water particle, latch and outcome (docs/model.md §2).

Generalised coordinates q = [x, y, qW, qB] (pivot Wo position, wing pitch, body angle relative to
the wing) plus, with the ``slosh`` effect, the slosh coordinate s. The state is held at
q = (0, 0, 0, 90°) until the thrust onset t0; then M(q) q̈ = f(q, q̇, t) is integrated until the body
latches against the wing (qB crosses 0 while decreasing), the perfectly plastic latch map is
applied, and the latched vehicle is integrated as one rigid body to ``t_end``.

>>> r = TakeoffModel().simulate()
>>> r.outcome, round(r.latch_time_s, 4), round(r.latch_angle_deg, 2)
('success', 0.3916, 49.39)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Mapping

import numpy as np
import pandas as pd

from ..errors import ModelError, ParameterError
from ..markers import DEFAULT_MARKERS as _SIDECAR_MARKERS
from ..units import G, RHO_WATER
from . import _kernels as K
from .base import Model, SimulationResult
from .params import Parameter, Parameters
from .takeoff_solve import run_fast, run_reference
from .thrust import thrust_params

__all__ = ["TakeoffModel", "TakeoffResult", "TakeoffState", "takeoff_params", "Marker", "DEFAULT_MARKERS",
           "classify", "STATE_NAMES"]

STATE_NAMES = ("x", "y", "qW", "qB", "s", "xd", "yd", "qWd", "qBd", "sd")
Q0 = (0.0, 0.0, 0.0, math.pi / 2)          # docs/model.md §2.7
RTOL, ATOL, MAX_STEP = 1e-8, 1e-10, 4e-3    # docs/model.md §2.10
MAX_OUTPUT_SAMPLES = 1_000_000  #: longest default output grid of simulate (1000 s at 1 ms)
DEG = math.pi / 180.0


def _p(name, value, unit, lo, hi, doc, source, vary=True):
    return Parameter(name, value, unit, lo, hi, vary, doc, source)


def takeoff_params() -> Parameters:
    """Every parameter of docs/model.md §1–2 (SI, angles in rad)."""
    A = "ASSUMPTION (docs/model.md §2.2)"
    out = thrust_params()
    for p in (
        _p("qC", -5.12 * DEG, "rad", -math.pi / 2, math.pi / 2, "motor angle: thrust line = x̂B rotated by qC",
           "Table I"),
        _p("L_WS", 0.34, "m", 0.0, 2.0, "wing-water contact W_S (tip trailing edge) aft of Wo", A),
        _p("h_WS", 0.0, "m", -0.5, 0.5, "W_S offset along ŷW", A),
        _p("S_B", 0.0025, "m^2", 0.0, 0.1, "body cross-section", "ASSUMPTION (docs/model.md §2.4)"),
        _p("w_B", 0.05, "m", 0.0, 1.0, "body extent along ẑN (hydrodynamic plate width)",
           "ASSUMPTION (docs/model.md §2.4)"),
        _p("w_T", 0.20, "m", 0.0, 2.0, "wetted trailing-edge span of both tips", "ASSUMPTION (docs/model.md §2.4)"),
        _p("L_P", 0.10, "m", 0.0, 1.0, "lifted-water particle P aft of Wo along the body", A),
        _p("eta", 0.7, "1", 0.0, 1.0, "displaced fraction of the immersed volume", "paper"),
        _p("k", 890.0, "N/m", 0.0, 1e6, "wing-water contact stiffness", "Table I"),
        _p("b", 3.75, "N*s/m", 0.0, 1e5, "wing-water contact damping", "Table I"),
        _p("C_D", 2.0, "1", 0.0, 10.0, "wing-tip drag coefficient", "Table I"),
        _p("m_W", 0.263, "kg", 1e-4, 10.0, "wing mass", "Table I"),
        _p("m_B", 0.321, "kg", 1e-4, 10.0, "body mass", "Table I"),
        _p("Lx_W", 0.202, "m", -1.0, 1.0, "W_CM distance aft of Wo", "Table I"),
        _p("Ly_W", 0.002, "m", -1.0, 1.0, "W_CM signed offset along ŷW", "Table I"),
        _p("Lx_B", 0.049, "m", -1.0, 1.0, "B_CM distance aft of Wo", "Table I"),
        _p("Ly_B", -0.007, "m", -1.0, 1.0, "B_CM signed offset along ŷB", "Table I (signed, docs/model.md §2.1)"),
        _p("L_BM", 0.018, "m", -1.0, 1.0, "motor/thrust point B_M ahead of Wo", "Table I (sign: docs/model.md §2.1)"),
        _p("L_BS", 0.16, "m", 1e-3, 2.0, "body length aft of Wo (B_S)", "Table I"),
        _p("I_W", 0.00284, "kg*m^2", 1e-7, 1.0, "wing inertia about W_CM", "Table I (about W_CM, docs/model.md §2.1)"),
        _p("I_B", 0.0021, "kg*m^2", 1e-7, 1.0, "body inertia about Wo (I_B,cm derived)", "Table I"),
        _p("rho", RHO_WATER, "kg/m^3", 1.0, 2000.0, "water density", "docs/model.md", vary=False),
        _p("g", G, "m/s^2", 0.0, 20.0, "gravitational acceleration", "docs/model.md", vary=False),
    ):
        out.add(p)
    return out


def classify(latched: bool, latch_angle_deg: float, qW_max_deg: float) -> str:
    """Outcome of docs/model.md §2.9: success / flip / dive / no_latch."""
    if latched:
        if latch_angle_deg > 60.0:
            return "flip"
        if latch_angle_deg < 40.0:
            return "dive"
        return "success"
    return "flip" if qW_max_deg >= 90.0 else "no_latch"


@dataclass(frozen=True)
class Marker:
    """A marker fixed on body ``"W"`` or ``"B"`` at (u, v, z) [m]: u along x̂ of the body, v along ŷ, z along ẑN."""

    body: str
    u: float
    v: float
    z: float = 0.0

    def __post_init__(self) -> None:
        if self.body not in ("W", "B"):
            raise ModelError(f"marker body {self.body!r}: expected 'W' or 'B'")

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> "Marker":
        """From a sidecar table ``{body, u_mm, v_mm, z_mm}`` (or ``u``, ``v``, ``z`` in m)."""
        if "u_mm" in d:
            return cls(str(d["body"]), d["u_mm"] * 1e-3, d["v_mm"] * 1e-3, d.get("z_mm", 0.0) * 1e-3)
        return cls(str(d["body"]), float(d["u"]), float(d["v"]), float(d.get("z", 0.0)))


#: docs/model.md §6 default marker set (metres), from the one definition of the trial-file conventions
DEFAULT_MARKERS: dict[str, Marker] = {name: Marker.from_mapping(m) for name, m in _SIDECAR_MARKERS.items()}


class TakeoffState:
    """What a takeoff effect's hooks see at one evaluation (N-frame vectors from Wo, SI).

    Attributes: ``t``, ``z`` (10 states), ``q`` (5), ``qd`` (5), ``qW``, ``thetaB``, ``omega_W``,
    ``omega_B``, ``L_I``, ``s_c``, ``m_P``, ``T``, ``y_S``, ``r_c``, ``r_S``, ``r_P`` (2-vectors),
    ``latched`` and ``params`` (all values). Use :meth:`point_force` / :meth:`point_mass` to turn
    forces and masses at points into generalised terms.
    """

    def __init__(self, t: float, z: np.ndarray, aux: np.ndarray, values: Mapping[str, float], latched: bool):
        self.t = t
        self.z = z
        self.q = z[:5]
        self.qd = z[5:]
        self.qW = z[2]
        self.thetaB = aux[0]
        self.omega_W = z[7]
        self.omega_B = z[7] + z[8]
        self.L_I, self.s_c, self.m_P, self.T, self.y_S = aux[1], aux[2], aux[3], aux[4], aux[5]
        self.r_c = np.array([aux[14], aux[15]])
        self.r_S = np.array([aux[16], aux[17]])
        self.r_P = np.array([aux[18], aux[19]])
        self.params = values
        self.latched = latched

    def unit(self, body: str) -> tuple[np.ndarray, np.ndarray]:
        """(x̂, ŷ) of body ``"W"`` or ``"B"``."""
        a = self.qW if body == "W" else self.thetaB
        return np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])

    def jacobian(self, r: np.ndarray, body: str) -> np.ndarray:
        """2x5 Jacobian of a point at r (from Wo, N frame) on ``body`` w.r.t. (x, y, qW, qB, s)."""
        J = np.zeros((2, 5))
        J[0, 0] = J[1, 1] = 1.0
        J[:, 2] = (-r[1], r[0])
        if body == "B":
            J[:, 3] = (-r[1], r[0])
        return J

    def velocity(self, r: np.ndarray, body: str) -> np.ndarray:
        """N-frame velocity of the body-fixed point at r."""
        return self.jacobian(r, body) @ self.qd

    def point_force(self, F: Any, r: Any, body: str) -> np.ndarray:
        """Generalised force (5) of a force F applied at r on ``body``."""
        return self.jacobian(np.asarray(r, float), body).T @ np.asarray(F, float)

    def point_mass(self, m: float, r: Any, body: str) -> tuple[np.ndarray, np.ndarray]:
        """(mass-matrix term 5x5, bias 5) of a weightless point mass m at r on ``body``."""
        r = np.asarray(r, float)
        J = self.jacobian(r, body)
        w = self.omega_W if body == "W" else self.omega_B
        return m * J.T @ J, J.T @ (m * w * w * r)


@dataclass(frozen=True)
class TakeoffResult(SimulationResult):
    """A simulated takeoff.

    Attributes
    ----------
    t_s : ndarray
        Output times [s from the throttle command].
    states : ndarray (n, 10)
        ``STATE_NAMES`` at each time (x, y [m], qW, qB [rad], s [m] and their rates).
    aux : ndarray (n, len(AUX_NAMES))
        Derived signals: θB, L_I, m_P, T, y_S, forces (see :data:`_kernels.AUX_NAMES`).
    latch_time_s, latch_angle_deg : float
        NaN when the body never latched.
    outcome : str
        ``"success"``, ``"flip"``, ``"dive"`` or ``"no_latch"``.
    qW_max_deg : float
    stop_reason : str
        ``"t_end"``, ``"latch"`` (stop_at_latch), ``"over_rotation"`` or ``"sunk"``.
    """

    t_s: np.ndarray
    states: np.ndarray
    aux: np.ndarray
    latch_time_s: float
    latch_angle_deg: float
    outcome: str
    qW_max_deg: float
    stop_reason: str
    t_start_s: float
    z0: np.ndarray
    z_latch_pre: np.ndarray | None = None
    z_latch_post: np.ndarray | None = None
    params: dict = field(default_factory=dict)
    effects: tuple = ()
    method: str = "fast"
    n_steps: int = 0
    #: the derived signals' names (the columns of ``aux``) and the result's name in messages
    aux_names: ClassVar[tuple[str, ...]] = K.AUX_NAMES
    what: ClassVar[str] = "takeoff"

    def replace(self, **changes: Any) -> "TakeoffResult":
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)

    def __getattr__(self, name: str) -> np.ndarray:
        if name in STATE_NAMES:
            return self.states[:, STATE_NAMES.index(name)]
        raise AttributeError(name)

    @property
    def thetaB(self) -> np.ndarray:
        """Body pitch θB = qW + qB [rad]."""
        return self.aux[:, 0]

    @property
    def L_I(self) -> np.ndarray:
        """Immersed body length [m]."""
        return self.aux[:, 1]

    @property
    def m_P(self) -> np.ndarray:
        """Lifted water [kg]."""
        return self.aux[:, 3]

    @property
    def T(self) -> np.ndarray:
        """Thrust [N]."""
        return self.aux[:, 4]

    @property
    def latched(self) -> bool:
        """Whether the wing latched (a finite ``latch_time_s``)."""
        return math.isfinite(self.latch_time_s)

    def signal(self, name: str) -> np.ndarray:
        """A state (``STATE_NAMES``) or derived signal (:attr:`aux_names`) by name."""
        if name in STATE_NAMES:
            return self.states[:, STATE_NAMES.index(name)]
        if name in self.aux_names:
            return self.aux[:, self.aux_names.index(name)]
        raise ModelError(f"no {self.what} signal {name!r}; expected one of {', '.join(STATE_NAMES + self.aux_names)}")

    def columns(self) -> dict[str, np.ndarray]:
        """``{column name with unit: array}`` of the states and every derived signal (for ``to_pandas``)."""
        units = {"x": "m", "y": "m", "qW": "rad", "qB": "rad", "s": "m", "xd": "mps", "yd": "mps",
                 "qWd": "radps", "qBd": "radps", "sd": "mps"}
        cols = {f"{n}_{units[n]}": self.states[:, i] for i, n in enumerate(STATE_NAMES)
                if n not in ("s", "sd") or "slosh" in self.effects}
        cols.update({n: self.aux[:, i] for i, n in enumerate(self.aux_names)})
        return cols

    def summary(self) -> dict[str, Any]:
        """Outcome, latch time and the takeoff's scalar results (SI)."""
        return {"outcome": self.outcome,
                "latch_time_s": self.latch_time_s if self.latched else None,
                "latch_angle_deg": self.latch_angle_deg if self.latched else None,
                "qW_max_deg": self.qW_max_deg, "stop_reason": self.stop_reason,
                "params": dict(self.params), "effects": list(self.effects)}

    # ------------------------------------------------------------------ markers
    def _segments(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Knots (t, z) of the continuous pieces (before / after the latch)."""
        t, Z = np.asarray(self.t_s), np.asarray(self.states)
        if not self.latched:
            return [(t, Z)]
        tl = self.latch_time_s
        pre, post = t < tl, t > tl
        return [(np.append(t[pre], tl), np.vstack([Z[pre], self.z_latch_pre[None]])),
                (np.insert(t[post], 0, tl), np.vstack([self.z_latch_post[None], Z[post]]))]

    def states_at(self, t: Any) -> np.ndarray:
        """States at arbitrary times, by piecewise cubic Hermite interpolation of (q, q̇); NaN outside."""
        from scipy.interpolate import CubicHermiteSpline

        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.full((t.size, 10), np.nan)
        segs = self._segments()
        for k, (ts, Zs) in enumerate(segs):
            if ts.size < 2:
                continue
            sel = (t >= ts[0]) & (t <= ts[-1]) if k == len(segs) - 1 else (t >= ts[0]) & (t < ts[-1])
            if not sel.any():
                continue
            dZ = np.hstack([Zs[:, 5:], np.gradient(Zs[:, 5:], ts, axis=0)])
            out[sel] = CubicHermiteSpline(ts, Zs, dZ, axis=0)(t[sel])
        return out

    def marker_positions(self, marker_set: Mapping[str, Any] | None = None, t: Any = None, *,
                         frame: str = "N", water_level_m: float = 0.0) -> pd.DataFrame:
        """Positions of markers fixed on the bodies, and of the pivot Wo.

        Parameters
        ----------
        marker_set : mapping, optional
            ``name -> Marker`` (or a sidecar table ``{body, u_mm, v_mm, z_mm}``); default
            :data:`DEFAULT_MARKERS` (docs/model.md §6).
        t : array_like, optional
            Times [s]; default the result's own grid (exact). Other times are interpolated (cubic
            Hermite in q and q̇, separately before and after the latch).
        frame : {"N", "vicon"}
            ``N``: x flight direction, y up from the water surface, z = ẑN. ``vicon``: X = x,
            Y = −z, Z = y + water_level_m (Vicon lab axes, Z up).
        water_level_m : float
            Height of the water surface in the Vicon frame [m] (``frame="vicon"`` only).

        Returns
        -------
        DataFrame
            Index ``t_s``; columns ``"<name>.x"``, ``".y"``, ``".z"`` [m] for each marker and ``"Wo"``.
        """
        markers = DEFAULT_MARKERS if marker_set is None else {
            n: m if isinstance(m, Marker) else Marker.from_mapping(m) for n, m in marker_set.items()}
        if t is None:
            tt, Z = np.asarray(self.t_s), np.asarray(self.states)
        else:
            tt = np.atleast_1d(np.asarray(t, dtype=float))
            Z = self.states_at(tt)
        x, y, qW, th = Z[:, 0], Z[:, 1], Z[:, 2], Z[:, 2] + Z[:, 3]
        cols: dict[str, np.ndarray] = {}
        for name, mk in list(markers.items()) + [("Wo", Marker("W", 0.0, 0.0, 0.0))]:
            a = qW if mk.body == "W" else th
            px = x + mk.u * np.cos(a) - mk.v * np.sin(a)
            py = y + mk.u * np.sin(a) + mk.v * np.cos(a)
            pz = np.full_like(px, mk.z)
            if frame == "vicon":
                cols[f"{name}.x"], cols[f"{name}.y"], cols[f"{name}.z"] = px, -pz, py + water_level_m
            elif frame == "N":
                cols[f"{name}.x"], cols[f"{name}.y"], cols[f"{name}.z"] = px, py, pz
            else:
                raise ModelError(f"frame {frame!r}: expected 'N' or 'vicon'")
        return pd.DataFrame(cols, index=pd.Index(tt, name="t_s"))


class TakeoffModel(Model):
    """The takeoff model of docs/model.md §2 plus effects.

    Built-in effects with a compiled kernel (``wing_aero``, ``water_inertia``, ``slosh``) and
    parameter-only effects (``dead_time``) run on the fast path; effects with Python dynamics hooks
    run on the reference path (scipy ``solve_ivp`` RK45, the same equations).
    """

    kind: ClassVar[str] = "takeoff"

    def base_params(self) -> Parameters:
        """The takeoff model's parameters (docs/model.md §2, Table I), before effects."""
        return takeoff_params()

    def vector(self, values: Mapping[str, float]) -> np.ndarray:
        """The kernel's parameter vector (``_kernels.TK_NAMES``) for these values."""
        v = dict(values)
        for eff in self.effects:
            if eff.kernel is not None:
                v[f"{eff.kernel}.on"] = 1.0
        p = K.takeoff_vector(v)
        # L_I0 = L_I(t = 0) at the initial state (docs/model.md §2.5): the body hangs in the water
        p[K.L_I0] = _immersion(Q0[1], Q0[2] + Q0[3], v["L_BS"])
        return p

    # ------------------------------------------------------------------ pure right-hand side
    def evaluate(self, t: float, q: Any, qd: Any, params: Any = None, latched: bool = False) -> dict[str, Any]:
        """M, f, q̈ and the derived signals at one state (Python reference evaluation).

        Parameters
        ----------
        t : float
            Time from the command [s].
        q, qd : array_like
            ``(x, y, qW, qB[, s])`` and their rates.
        params : Parameters or mapping, optional
            Parameter values (default: the model's).
        latched : bool
            Evaluate the latched system (the body locked to the wing).

        Returns
        -------
        dict
            ``M``, ``f``, ``qdd`` and the derived signals by name.
        """
        values = self.resolve(params)
        p = self.vector(values)
        z = _state(q, qd)
        M, f, aux = self._mf_python(t, z, p, values, self._python_effects(), latched)
        idx = [0, 1, 2, 4] if latched else list(range(5))
        qdd = np.zeros(5)
        qdd[idx] = np.linalg.solve(M[np.ix_(idx, idx)], f[idx])
        return {"M": M, "f": f, "qdd": qdd, **{n: aux[i] for i, n in enumerate(K.AUX_NAMES)}}

    def rhs(self, t: float, x: Any, u: Mapping[str, float] | None = None, params: Any = None) -> np.ndarray:
        """dx/dt of the 10-state vector :data:`STATE_NAMES`: the model as a pure ``rhs(t, x, u, params)``.

        Parameters
        ----------
        t : float
            Time from the command [s].
        x : array_like (10)
            State ``x, y, qW, qB, s, xd, yd, qWd, qBd, sd``.
        u : mapping, optional
            Inputs: ``"T"`` thrust [N] (replaces the §1 step), ``"latched"`` (1 = rigid, qB ≡ 0).
        params : Parameters, mapping or None

        Returns
        -------
        ndarray, shape (10,)
            The state derivative.
        """
        u = dict(u or {})
        x = np.asarray(x, dtype=float)
        latched = bool(u.get("latched", 0))
        values = self.resolve(params)
        p = self.vector(values)
        if "T" in u:  # a constant thrust input: the step with its onset far in the past
            p[K.T_SS], p[K.T0], p[K.TAU] = float(u["T"]), t - 1e6, 1.0
        M, f, _ = self._mf_python(t, x, p, values, self._python_effects(), latched)
        idx = [0, 1, 2, 4] if latched else list(range(5))
        acc = np.zeros(5)
        acc[idx] = np.linalg.solve(M[np.ix_(idx, idx)], f[idx])
        return np.concatenate([x[5:], acc])

    def _prepare(self, values, py_eff, compiled_kernel=False):
        """What the Python right-hand side needs, computed once per simulation."""
        kernel = K.takeoff_mf if compiled_kernel else K.takeoff_mf.py_func
        return kernel, self._jit_python(values), [(e, e.local(values)) for e in py_eff]

    def _mf_python(self, t, z, p, values, py_eff, latched, prep=None):
        kernel, jits, effs = prep if prep is not None else self._prepare(values, py_eff)
        M = np.zeros((5, 5))
        f = np.zeros(5)
        aux = np.zeros(K.N_AUX)
        kernel(t, z, p, M, f, aux)
        for hook, P in jits:
            hook(t, z, aux, p, P, int(latched), f, M)
        if effs:
            apply_python_hooks(TakeoffState(t, z, aux, values, latched), effs, M, f)
        return M, f, aux

    # ------------------------------------------------------------------ simulation
    def simulate(self, params: Any = None, t_end: float = 1.2, t_eval: Any = None, *, method: str = "auto",
                 stop_at_latch: bool = False, z0: Any = None, rtol: float = RTOL, atol: float = ATOL,
                 max_step: float = MAX_STEP) -> TakeoffResult:
        """Simulate the takeoff.

        Parameters
        ----------
        params : Parameters, mapping of overrides, or None
        t_end : float
            End time [s from the command] (docs/model.md: 1.2 s).
        t_eval : array_like, optional
            Output times [s]; default every 1 ms from 0 to t_end.
        method : {"auto", "fast", "reference"}
            Compiled Dormand–Prince (fast) or scipy ``solve_ivp`` RK45 with a Python right-hand side.
        stop_at_latch : bool
            Stop at the latch (enough for outcome and latch angle; sweeps use it).
        z0 : array_like, optional
            Initial state (10 values, ``STATE_NAMES``) instead of docs/model.md §2.7's.
        rtol, atol, max_step : float
            Integrator settings (docs/model.md §2.10 defaults).

        Returns
        -------
        TakeoffResult
            The trajectory, derived signals, events and outcome.
        """
        values = self.resolve(params)
        p = self.vector(values)
        py_eff = self._python_effects()
        hybrid = method == "auto"  # an automatic fallback keeps the compiled base kernel under solve_ivp
        method = self._choose(method)
        if not t_end > 0:
            raise ModelError(f"t_end must be > 0 s, found {t_end!r}")
        if t_eval is None:
            n_out = int(round(t_end / 1e-3)) + 1
            if n_out > MAX_OUTPUT_SAMPLES:  # a huge t_end would allocate the grid and states before failing
                t_max = (MAX_OUTPUT_SAMPLES - 1) * 1e-3
                raise ParameterError(
                    f"t_end = {t_end:g} s asks for {n_out:,} output samples (every 1 ms); the limit is "
                    f"{MAX_OUTPUT_SAMPLES:,} (t_end <= {t_max:g} s), or pass a coarser t_eval",
                    name="t_end", found=t_end, expected=f"<= {t_max:g} s")
            t_eval = np.linspace(0.0, t_end, n_out)
        else:
            t_eval = np.atleast_1d(np.asarray(t_eval, dtype=float))
            if np.any(np.diff(t_eval) < 0):
                raise ModelError("t_eval must be increasing")
        zi = _state(Q0, np.zeros(4)) if z0 is None else np.asarray(z0, dtype=float).copy()
        if zi.shape != (10,):
            raise ModelError(f"z0: found {zi.shape[0]} values, expected 10 ({', '.join(STATE_NAMES)})")
        t_start = min(values["t0"], t_end)
        if method == "fast":
            out = run_fast(self, p, values, py_eff, zi, t_start, t_end, t_eval, stop_at_latch, rtol, atol, max_step)
        else:
            prep = self._prepare(values, py_eff, compiled_kernel=hybrid)
            out = run_reference(self, p, values, py_eff, zi, t_start, t_end, t_eval, stop_at_latch, rtol, atol,
                                 max_step, prep)
        Y, n_out, t_latch, z_pre, z_post, qW_max, reason, n_steps = out
        tt = t_eval[:n_out]
        Y = Y[:n_out]
        aux = np.empty((n_out, K.N_AUX))
        from . import _dopri  # the derived signals come from the base kernel alone (same in both paths)

        modes = (tt > t_latch).astype(np.int64) if math.isfinite(t_latch) else np.zeros(n_out, np.int64)
        _dopri.takeoff_aux(tt, np.ascontiguousarray(Y), p, aux, modes, None, np.zeros((1, 1)), 0)
        latched = math.isfinite(t_latch)
        lat_deg = math.degrees(z_pre[2]) if latched else math.nan
        qW_max_deg = math.degrees(qW_max)
        outcome = "flip" if (reason == "over_rotation" and not latched) else classify(latched, lat_deg, qW_max_deg)
        res = TakeoffResult(tt, Y, aux, t_latch, lat_deg, outcome, qW_max_deg, reason, t_start, zi,
                            z_pre if latched else None, z_post if latched else None, values,
                            tuple(e.name for e in self.effects), method, n_steps)
        for eff in self.effects:
            res = eff.measure(res, eff.local(values))
        return res

    def latch(self, params: Any = None) -> tuple[float, float, str]:
        """(latch time [s], latch angle [deg], outcome), stopping at the latch."""
        r = self.simulate(params, stop_at_latch=True, t_eval=np.empty(0))
        return r.latch_time_s, r.latch_angle_deg, r.outcome


def apply_python_hooks(state: Any, effs: list, M: np.ndarray, f: np.ndarray) -> None:
    """Add the ``mass``, ``forces`` and ``bias`` hooks of Python effects ``[(effect, local values)]`` to M and f."""
    for e, loc in effs:
        for hook, target in ((e.mass, M), (e.forces, f), (e.bias, f)):
            val = hook(state, loc)
            if val is not None:
                val = np.asarray(val, dtype=float)
                n = val.shape[0]
                if target.ndim == 2:
                    target[:n, :n] += val
                else:
                    target[:n] += val


def immersed_length(y: float, thetaB: float, L_BS: float) -> float:
    """Immersed body length L_I [m] of docs/model.md §2.3 for the pivot height y [m] and body pitch θB [rad]."""
    return _immersion(y, thetaB, L_BS)


def _immersion(y: float, thB: float, LBS: float) -> float:
    yb = y - LBS * math.sin(thB)
    if y < 0 and yb < 0:
        return LBS
    if y >= 0 and yb >= 0:
        return 0.0
    s = y / math.sin(thB)
    return LBS - s if yb < 0 else s


def _state(q: Any, qd: Any) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    z = np.zeros(10)
    z[: q.size] = q
    z[5: 5 + qd.size] = qd
    return z
