"""Water-impact (nose-first dive) model, docs/model.md §3.

x is the submerged length [m, positive into the water], v = dx/dt, and the deceleration
a_dec = -d²x/dt² (positive while braking):

    m a_dec = C_B ρ g V_S(x) + C_V A_f(x) |v| v − m g
    wedge (half-angle φ from the dive axis, thickness e):  V_S = e tanφ x²,     A_f = 2 e tanφ x
    cone (half-angle θ):                                   V_S = π tan²θ x³/3,  A_f = π tan²θ x²
    sphere (hemisphere of radius R on a cylinder of radius R):
        x <= R:  V_S = π x² (R − x/3),                  A_f = π (2 R x − x²)
        x >  R:  V_S = 2/3 π R³ + π R² (x − R),         A_f = π R²

An accelerometer on the vehicle reads the specific force a_dec + g along the dive axis (0 in free
fall). Effects add mass (``mass`` hook, kg) and force (``forces`` hook, N into the water).

The wedge and cone are in the compiled kernel (``_kernels.impact_forces``); the sphere runs as a
compiled hook of the same signature (:func:`_sphere_nose_hook`) placed before every effect hook, with
the kernel's own nose switched off, so that ``V_S``, ``A_f``, ``F_B`` and ``F_V`` seen by effects and
returned by the aux kernel are the sphere's.

>>> r = ImpactModel().simulate(v0=10.0)
>>> round(r.peak_decel_mps2, 1), round(r.x_max_m, 3), round(r.t_C_s, 4)
(116.1, 0.6, 0.1101)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import ModelError
from ..units import G, RHO_WATER
from . import _kernels as K
from .base import Model, SimulationResult
from .params import Parameter, Parameters

__all__ = ["ImpactModel", "ImpactResult", "ImpactState", "characteristic_points", "impact_params",
           "sphere_volume_area", "GEOMETRIES"]

GEOMETRIES = ("wedge", "cone", "sphere")

GRID_S = 1e-4      # the 0.1 ms grid of docs/model.md §3.2
RTOL = 1e-9
ATOL = 1e-12
MAX_STEP = 5e-4
T_GUARD = 5.0      # longest integration when t_end is None [s]


def impact_params() -> Parameters:
    """m, C_B, C_V, e, phi, cone_half_angle, R_nose, rho, g of docs/model.md §3.1 (C_B and C_V vary by default)."""
    return Parameters([
        Parameter("m", 0.584, "kg", 1e-3, 100.0, vary=False, doc="vehicle mass (m_W + m_B, latched)",
                  source="Table I"),
        Parameter("C_B", 0.6, "1", 0.0, 10.0, doc="buoyancy coefficient of the submerged volume", source="paper"),
        Parameter("C_V", 50.0, "kg/m^3", 0.0, 1e4, doc="velocity (drag) coefficient", source="paper"),
        Parameter("e", 0.01605, "m", 1e-4, 0.5, vary=False, doc="wing thickness (wedge)",
                  source="ASSUMPTION (docs/model.md §3.1)"),
        Parameter("phi", math.radians(60.0), "rad", 1e-3, math.radians(89.9), vary=False,
                  doc="wedge half-angle from the dive axis (90° − sweep)", source="ASSUMPTION (docs/model.md §3.1)"),
        Parameter("cone_half_angle", math.radians(30.0), "rad", 1e-3, math.radians(89.0), vary=False,
                  doc="half-angle of a conical nose (geometry 'cone')",
                  source="ASSUMPTION (cone geometry; not in the paper)"),
        Parameter("R_nose", 0.022225, "m", 1e-4, 1.0, vary=False,
                  doc="radius of a hemispherical nose on a cylinder of the same radius (geometry 'sphere')",
                  source="ASSUMPTION (sphere geometry; not in the paper; 44.45 mm diameter of the "
                         "harrislab-brown/IMpack water-entry impactor)"),
        Parameter("rho", RHO_WATER, "kg/m^3", 1.0, 2000.0, vary=False, doc="water density", source="docs/model.md"),
        Parameter("g", G, "m/s^2", 0.0, 20.0, vary=False, doc="gravitational acceleration", source="docs/model.md"),
    ])


@dataclass(frozen=True)
class ImpactState:
    """What an impact effect's ``mass``/``forces`` hooks see at one instant.

    Attributes: ``t`` [s], ``x`` [m], ``v`` [m/s], ``V_S`` [m^3], ``A_f`` [m^2], ``F_B``, ``F_V`` [N],
    ``params`` (all model values).
    """

    t: float
    x: float
    v: float
    V_S: float
    A_f: float
    F_B: float
    F_V: float
    params: Mapping[str, float]


def sphere_volume_area(x: Any, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Submerged volume and waterline area of a hemisphere of radius ``R`` on a cylinder of radius ``R``.

    Parameters
    ----------
    x : array_like
        Submerged length [m] (negative values count as 0).
    R : float
        Nose radius [m].

    Returns
    -------
    V_S, A_f : ndarray
        ``π x² (R − x/3)`` and ``π (2 R x − x²)`` for x <= R [m³, m²]; beyond the hemisphere
        ``2/3 π R³ + π R² (x − R)`` and ``π R²`` (both continuous at x = R, A_f with zero slope).
    """
    x = np.clip(np.asarray(x, dtype=float), 0.0, None)
    cap = x <= R
    V = np.where(cap, math.pi * x * x * (R - x / 3.0), 2.0 / 3.0 * math.pi * R ** 3 + math.pi * R * R * (x - R))
    A = np.where(cap, math.pi * (2.0 * R * x - x * x), math.pi * R * R)
    return V, A


_CB, _CV, _RHO, _G = K.IM_CB, K.IM_CV, K.IM_RHO, K.IM_G


def _sphere_nose_hook(t, z, aux, p, P, latched, Q, M):
    """Buoyancy and drag of the sphere nose (``P = [R_nose]``) as an impact hook (``_kernels.EFFECT_SIG``).

    Writes V_S, A_f, F_B, F_V into ``aux[0:4]`` for the hooks after it and adds −(F_B + F_V) to ``Q[0]``.
    """
    x = z[0] if z[0] > 0.0 else 0.0
    v = z[1]
    R = P[0]
    if x <= R:
        VS = math.pi * x * x * (R - x / 3.0)
        Af = math.pi * (2.0 * R * x - x * x)
    else:
        VS = 2.0 / 3.0 * math.pi * R * R * R + math.pi * R * R * (x - R)
        Af = math.pi * R * R
    FB = p[_CB] * p[_RHO] * p[_G] * VS
    FV = p[_CV] * Af * abs(v) * v
    Q[0] -= FB + FV
    aux[0] = VS
    aux[1] = Af
    aux[2] = FB
    aux[3] = FV


@lru_cache(maxsize=1)
def _sphere_hook_compiled() -> Any:
    from numba import njit

    return njit(K.EFFECT_SIG, cache=True)(_sphere_nose_hook)


def characteristic_points(t: np.ndarray, a_dec: np.ndarray, t_C: float, a_C: float) -> dict[str, Any]:
    """Points A, B, C of docs/model.md §3.2 from a_dec on the 0.1 ms grid.

    Parameters
    ----------
    t, a_dec : ndarray
        Grid times [s] from entry (t <= t_C) and the deceleration there [m/s^2].
    t_C, a_C : float
        Time of v = 0 [s] and the deceleration then [m/s^2].

    Returns
    -------
    dict
        ``A`` = (t, a) the grid maximum between entry and C (C itself included), ``B`` = plateau (median
        over t_A + ¼(t_C − t_A) … t_A + ¾(t_C − t_A)) or None when A is at C, ``C`` = (t_C, a_C).
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(a_dec, dtype=float)
    keep = t < t_C
    tt = np.append(t[keep], t_C)
    aa = np.append(a[keep], a_C)
    i = int(np.argmax(aa))
    t_A, a_A = float(tt[i]), float(aa[i])
    B = None
    if i < tt.size - 1:
        lo, hi = t_A + 0.25 * (t_C - t_A), t_A + 0.75 * (t_C - t_A)
        sel = (tt >= lo) & (tt <= hi)
        if sel.any():
            B = float(np.median(aa[sel]))
    return {"A": (t_A, a_A), "B": B, "C": (float(t_C), float(a_C)), "A_index": i}


@dataclass(frozen=True)
class ImpactResult(SimulationResult):
    """A simulated dive: signals on a time grid (from entry) and the characteristic points.

    Attributes
    ----------
    t_s, x_m, v_mps, a_dec_mps2, specific_force_mps2 : ndarray
        Time [s], depth [m], velocity [m/s], deceleration [m/s^2], accelerometer specific force along
        the dive axis [m/s^2] (a_dec + g).
    t_C_s, x_max_m : float
        Time and depth of v = 0 (point C); NaN if v never reached 0.
    peak_decel_mps2, t_peak_s, x_peak_m : float
        Point A.
    plateau_mps2 : float or None
        Point B (None when the peak is at C).
    a_C_mps2 : float
    v0_mps : float
    """

    t_s: np.ndarray
    x_m: np.ndarray
    v_mps: np.ndarray
    a_dec_mps2: np.ndarray
    specific_force_mps2: np.ndarray
    t_C_s: float
    x_max_m: float
    peak_decel_mps2: float
    t_peak_s: float
    x_peak_m: float
    plateau_mps2: float | None
    a_C_mps2: float
    v0_mps: float
    params: dict = field(default_factory=dict)
    effects: tuple = ()
    geometry: str = "wedge"
    method: str = "fast"

    _signals: ClassVar[dict[str, str]] = {"x_m": "x_m", "v_mps": "v_mps", "a_dec_mps2": "a_dec_mps2",
                                          "specific_force_mps2": "specific_force_mps2"}

    def replace(self, **changes: Any) -> "ImpactResult":
        """A copy with some fields changed (for sensor effects)."""
        return replace(self, **changes)

    @property
    def points(self) -> dict[str, Any]:
        """``{"A": (t, a), "B": a or None, "C": (t, a)}``."""
        return {"A": (self.t_peak_s, self.peak_decel_mps2), "B": self.plateau_mps2, "C": (self.t_C_s, self.a_C_mps2)}

    def summary(self) -> dict[str, Any]:
        """Entry speed, maximum depth, peak deceleration and points A, B, C of the simulated drop (SI)."""
        return {"velocity_mps": self.v0_mps, "max_depth_m": self.x_max_m, "peak_decel_mps2": self.peak_decel_mps2,
                "peak_decel_g": self.peak_decel_mps2 / G, "t_peak_s": self.t_peak_s, "x_peak_m": self.x_peak_m,
                "plateau_mps2": self.plateau_mps2, "a_C_mps2": self.a_C_mps2, "t_C_s": self.t_C_s,
                "geometry": self.geometry, "params": dict(self.params), "effects": list(self.effects)}


class ImpactModel(Model):
    """Eq. 12 of the paper as docs/model.md §3 writes it, with a wedge, cone or sphere nose, plus effects.

    Parameters
    ----------
    effects : sequence of Effect
    geometry : {"wedge", "cone", "sphere"}
        ``"sphere"``: a hemisphere of radius ``R_nose`` on a cylinder of that radius
        (:func:`sphere_volume_area`).
    """

    kind: ClassVar[str] = "impact"

    def __init__(self, effects: Any = (), geometry: str = "wedge") -> None:
        if geometry not in GEOMETRIES:
            raise ModelError(f"impact geometry {geometry!r}: expected 'wedge', 'cone' or 'sphere'")
        self.geometry = geometry
        super().__init__(effects)

    def base_params(self) -> Parameters:
        """The impact model's parameters (docs/model.md §3), before effects."""
        return impact_params()

    def __repr__(self) -> str:
        extra = " + ".join(self.effect_names())
        return f"ImpactModel(geometry={self.geometry!r})" + (f" + {extra}" if extra else "")

    def rhs(self, t: float, x: Any, u: Mapping[str, float] | None = None, params: Any = None) -> np.ndarray:
        """d/dt of the state ``[x, v]`` (depth [m], velocity [m/s]): the model as ``rhs(t, x, u, params)``.

        ``u`` is unused (the dive has no inputs); accepted for a uniform interface.
        """
        values = self.resolve(params)
        rhs = self._rhs_python(self.vector(values), values, self._python_effects())
        return rhs(t, np.asarray(x, dtype=float))

    def vector(self, values: Mapping[str, float]) -> np.ndarray:
        """The kernel's parameter vector for these values."""
        v = dict(values)
        v["geometry"] = 0.0 if self.geometry in ("wedge", "sphere") else 1.0
        if self.geometry == "sphere":
            v["e"] = 0.0  # the kernel's wedge is switched off; the sphere hook supplies V_S and A_f
        for eff in self.effects:
            if eff.kernel is not None:
                v[f"{eff.kernel}.on"] = 1.0
        return K.impact_vector(v)

    def volume_area(self, values: Mapping[str, float], x: Any) -> tuple[np.ndarray, np.ndarray]:
        """Submerged volume V_S [m³] and waterline area A_f [m²] of the nose at depth ``x`` [m] (docs/model.md §3.1).

        The formulas the integrator uses (the kernel's wedge and cone, :func:`sphere_volume_area`), evaluated
        outside it: for the paper procedure's inversion at points A and C.
        """
        xs = np.asarray(x, dtype=float)
        if self.geometry == "sphere":
            return sphere_volume_area(xs, float(values["R_nose"]))
        p = self.vector({**self.params().valuesdict(), **dict(values)})
        out = np.empty(6)
        V, A = np.empty(xs.size), np.empty(xs.size)
        for i, xi in enumerate(xs.ravel()):
            K.impact_forces.py_func(float(xi), 0.0, p, out)
            V[i], A[i] = out[0], out[1]
        return V.reshape(xs.shape), A.reshape(xs.shape)

    def simulate(self, params: Any = None, v0: float = 10.0, t_end: float | None = None,
                 t_eval: Any = None, method: str = "auto") -> ImpactResult:
        """Simulate a dive entering at ``v0`` [m/s].

        Parameters
        ----------
        params : Parameters, mapping or None
        v0 : float
            Entry speed [m/s] (> 0).
        t_end : float, optional
            End time [s]; default: stop at point C (v = 0). Past C the wing rises (|v| v drag) and the
            run stops if it leaves the water.
        t_eval : array_like, optional
            Output times [s]; default the 0.1 ms grid up to the end (C included).
        method : {"auto", "fast", "reference"}
            ``fast``: compiled integrator; ``reference``: scipy ``solve_ivp`` RK45 with a Python
            right-hand side; ``auto``: fast unless a Python effect needs the reference.

        Returns
        -------
        ImpactResult
            The dive's trajectory, forces and events (point C).
        """
        if not v0 > 0:
            raise ModelError(f"impact velocity must be > 0 m/s, found {v0!r}")
        values = self.resolve(params)
        p = self.vector(values)
        py_eff = self._python_effects()
        method = self._choose(method)
        stop_at_C = t_end is None
        t_stop = T_GUARD if stop_at_C else float(t_end)
        grid = np.arange(0.0, t_stop + 0.5 * GRID_S, GRID_S)
        if method == "fast":
            Tg, Z, t_C, z_C = self._fast(p, values, v0, t_stop, grid, stop_at_C)
        else:
            Tg, Z, t_C, z_C = self._reference(p, values, py_eff, v0, t_stop, grid, stop_at_C)
        a_dec = -self._accel(Tg, Z, p, values, py_eff)
        if math.isfinite(t_C):
            a_C = float(-self._accel(np.array([t_C]), z_C[None, :], p, values, py_eff)[0])
            pts = characteristic_points(Tg, a_dec, t_C, a_C)
            x_max = float(z_C[0])
            t_A, a_A = pts["A"]
            i = pts["A_index"]
            x_A = float(Z[i, 0]) if i < np.count_nonzero(Tg < t_C) else x_max
            B = pts["B"]
        else:
            a_C = x_max = math.nan
            i = int(np.argmax(a_dec))
            t_A, a_A, x_A, B = float(Tg[i]), float(a_dec[i]), float(Z[i, 0]), None
        if t_eval is not None:
            te = np.atleast_1d(np.asarray(t_eval, dtype=float))
            out_t, out_Z = self._resample(te, p, values, py_eff, v0, method)
            out_a = -self._accel(out_t, out_Z, p, values, py_eff)
        else:
            keep = Tg < t_C if stop_at_C and math.isfinite(t_C) else np.ones(Tg.size, bool)
            out_t, out_Z, out_a = Tg[keep], Z[keep], a_dec[keep]
            if stop_at_C and math.isfinite(t_C):
                out_t = np.append(out_t, t_C)
                out_Z = np.vstack([out_Z, z_C[None, :]])
                out_a = np.append(out_a, a_C)
        g = values["g"]
        res = ImpactResult(out_t, out_Z[:, 0].copy(), out_Z[:, 1].copy(), out_a, out_a + g, float(t_C), x_max,
                           float(a_A), float(t_A), float(x_A), B, float(a_C), float(v0), values,
                           tuple(e.name for e in self.effects), self.geometry, method)
        for eff in self.effects:
            res = eff.measure(res, eff.local(values))
        return res

    # ------------------------------------------------------------------ sphere nose as the first hook
    def fast_path_possible(self) -> bool:
        if self.geometry != "sphere":
            return super().fast_path_possible()
        return not self._python_effects() and len(self._jit_effects()) + 1 <= K.MAX_JIT

    def _jit_args(self, values: Mapping[str, float]) -> tuple:
        fns, eP, n = super()._jit_args(values)
        if self.geometry != "sphere":
            return fns, eP, n
        rows = np.zeros((n + 1, max(1, eP.shape[1])))
        rows[0, 0] = values["R_nose"]
        rows[1:, : eP.shape[1]] = eP[:n]
        return (_sphere_hook_compiled(),) + tuple(fns or ()), rows, n + 1

    def _jit_python(self, values: Mapping[str, float]) -> list:
        out = super()._jit_python(values)
        if self.geometry == "sphere":
            out = [(_sphere_nose_hook, np.array([values["R_nose"]]))] + out
        return out

    # ------------------------------------------------------------------ internals
    def _resample(self, te, p, values, py_eff, v0, method):
        t_stop = float(te.max())
        if method == "fast":
            Tg, Z, _, _ = self._fast(p, values, v0, t_stop, np.sort(te), False)
        else:
            Tg, Z, _, _ = self._reference(p, values, py_eff, v0, t_stop, np.sort(te), False)
        order = np.argsort(te)
        outZ = np.full((te.size, 2), np.nan)
        outZ[order[: Tg.size]] = Z
        return te, outZ

    def _fast(self, p, values, v0, t_stop, grid, stop_at_C):
        from . import _dopri

        jargs = self._jit_args(values)
        z0 = np.array([0.0, float(v0)])
        Y = np.empty((grid.size, 2))
        direction = np.array([-1, -1, 0], dtype=np.int64)
        terminal = np.array([stop_at_C, True, False])
        ev_t = np.full(3, np.nan)
        status, t_end, z_end, n_out, _, _, event, _ = _dopri.integrate_q(
            1, 0, 0.0, z0, t_stop, p, grid, 0, Y, RTOL, ATOL, MAX_STEP, direction, terminal, ev_t, -1, *jargs)
        if status < 0:
            raise ModelError(f"impact integration failed at t = {t_end:.6f} s (step size underflow)")
        if stop_at_C:
            t_C = t_end if event == 0 else math.nan
            z_C = np.asarray(z_end)
        else:
            t_C = ev_t[0]
            z_C = np.array([np.nan, np.nan])
            if math.isfinite(t_C):  # the state at C from a short re-run (cheap)
                Y2 = np.empty((0, 2))
                _, _, z_C, _, _, _, _, _ = _dopri.integrate_q(
                    1, 0, 0.0, z0, t_stop, p, np.empty(0), 0, Y2, RTOL, ATOL, MAX_STEP, direction,
                    np.array([True, True, False]), np.full(3, np.nan), -1, *jargs)
        return grid[:n_out], Y[:n_out], t_C, np.asarray(z_C)

    def _rhs_python(self, p, values, py_eff):
        forces = K.impact_forces.py_func
        locs = [e.local(values) for e in py_eff]
        jits = self._jit_python(values)
        work = np.empty(6)

        def rhs(t, z):
            forces(z[0], z[1], p, work)
            meff, F = work[4], work[5]
            if jits:
                Q, Mx = np.zeros(5), np.zeros((5, 5))
                for hook, P in jits:
                    hook(t, z, work, p, P, 0, Q, Mx)
                meff, F = meff + Mx[0, 0], F + Q[0]
            if py_eff:
                st = ImpactState(t, z[0], z[1], work[0], work[1], work[2], work[3], values)
                for e, loc in zip(py_eff, locs):
                    dm = e.mass(st, loc)
                    dF = e.forces(st, loc)
                    meff += 0.0 if dm is None else float(dm)
                    F += 0.0 if dF is None else float(dF)
            return np.array([z[1], F / meff])

        return rhs

    def _reference(self, p, values, py_eff, v0, t_stop, grid, stop_at_C):
        from scipy.integrate import solve_ivp

        rhs = self._rhs_python(p, values, py_eff)

        def ev_C(t, z):
            return z[1]

        ev_C.terminal = stop_at_C
        ev_C.direction = -1

        def ev_exit(t, z):
            return z[0] if t > 0 else 1.0

        ev_exit.terminal = True
        ev_exit.direction = -1
        sol = solve_ivp(rhs, (0.0, t_stop), [0.0, float(v0)], method="RK45", rtol=RTOL, atol=ATOL,
                        max_step=MAX_STEP, dense_output=True, events=[ev_C, ev_exit])
        if sol.status < 0:
            raise ModelError(f"impact integration failed: {sol.message}")
        t_last = sol.t[-1]
        keep = grid[grid <= t_last]
        Z = sol.sol(keep).T if keep.size else np.empty((0, 2))
        if sol.t_events[0].size:
            t_C = float(sol.t_events[0][0])
            z_C = sol.y_events[0][0]
        else:
            t_C, z_C = math.nan, np.array([np.nan, np.nan])
        return keep, Z, t_C, np.asarray(z_C, dtype=float)

    def _accel(self, t, Z, p, values, py_eff) -> np.ndarray:
        """d²x/dt² at each row (the fast aux kernel, plus Python effects)."""
        from . import _dopri

        if Z.shape[0] == 0:
            return np.empty(0)
        out = np.empty((Z.shape[0], 6))
        _dopri.impact_aux_q(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(Z), p, out,
                          *self._jit_args(values))
        meff, F = out[:, 4].copy(), out[:, 5].copy()
        for e in py_eff:
            loc = e.local(values)
            for r in range(Z.shape[0]):
                st = ImpactState(float(t[r]), Z[r, 0], Z[r, 1], out[r, 0], out[r, 1], out[r, 2], out[r, 3], values)
                dm, dF = e.mass(st, loc), e.forces(st, loc)
                meff[r] += 0.0 if dm is None else float(dm)
                F[r] += 0.0 if dF is None else float(dF)
        return F / meff
