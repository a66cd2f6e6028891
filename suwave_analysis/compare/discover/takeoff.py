"""Discovery on takeoff trials: sensitivity library of generalised-force terms (see ``compare.discover.terms``).

The measured channels of a takeoff are marker positions, the double integral of the forces, so a
missing force is not visible in them directly. Each library term is a generalised force
``c * phi(states)`` on one coordinate (the hinge qB, the wing pitch qW, the heave y, the surge x),
added to the model as an effect; its column is the change of the residual per unit ``c``
(``discover.sensitivity_columns``), and the sparse regression of the baseline residual on these
columns names the term (a first-order, Gauss-Newton reading of "which force is missing").
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Callable, ClassVar, Mapping

import numpy as np
from numba import njit

from ...errors import FitError, SuwaveError
from ...kinds.base import rebind
from ...models import layout as K
from ...models.layout import add_body_force
from ...models.effects.base import Effect
from ...models.params import Parameter
from ..problem import ComparisonProblem
from .terms import DiscoveryResult, Term, discover_terms

__all__ = ["LibraryForce", "TAKEOFF_TERMS", "takeoff_discovery"]


class LibraryForce(Effect):
    """A generalised force ``c phi(state)`` on one coordinate: one term of the discovery library.

    Not registered in the catalogue: built by :func:`takeoff_discovery` for each term, with bounds
    scaled to the term (``±1e3`` times its probe coefficient, :func:`_step`: the coefficient that
    visibly but still linearly changes the motion), never a blanket ``±1e6`` that a finite-difference
    probe of the bound range would turn into a force that breaks the integration.
    """

    name = "library_term"
    kinds = ("takeoff",)
    PARAMS = (Parameter("c", 0.0, "1", -1e6, 1e6, doc="coefficient of the library term"),)
    phi: ClassVar[Callable[[Any], float]]
    coord: ClassVar[int] = 3

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray | None:
        c = p["c"]
        if c == 0.0:
            return None
        if self.coord < 0:  # a force at a point of the body: phi returns its generalised forces
            return c * np.asarray(type(self).phi(state), float)
        Q = np.zeros(5)
        if self.coord == 3 and state.latched:
            return None
        Q[self.coord] = c * type(self).phi(state)
        return Q


def _term(key: str, coord: int, phi: Callable[[Any], float], unit: str = "1") -> type[LibraryForce]:
    bound = _BOUND.get(key, 1e3 * _step(coord, key))
    params = (Parameter("c", 0.0, unit or "1", -bound, bound, doc="coefficient of the library term"),)
    attrs: dict[str, Any] = {"phi": staticmethod(phi), "coord": coord, "name": f"lib_{key}", "PARAMS": params}
    if key in _JIT:  # the compiled path (docs/models.md): ~100x faster than the Python hook
        attrs.update(jit=staticmethod(_JIT[key]), forces=None)
    return type(f"LibraryForce_{key}", (LibraryForce,), attrs)


# compiled (numba) forms of the library terms: z = (x, y, qW, qB, s, xd, yd, qWd, qBd, sd),
# aux[1] = L_I, aux[4] = T (models._kernels.AUX_NAMES); P[0] = c. Hinge (qB) torques act until the latch.
def _jit_qBd(t, z, aux, p, P, latched, Q, M):
    if latched == 0:
        Q[3] += P[0] * z[8]


def _jit_qBd_abs(t, z, aux, p, P, latched, Q, M):
    if latched == 0:
        Q[3] += P[0] * abs(z[8]) * z[8]


def _jit_sgn_qBd(t, z, aux, p, P, latched, Q, M):
    if latched == 0:
        Q[3] += P[0] * math.tanh(z[8] / 0.5)


def _jit_qB(t, z, aux, p, P, latched, Q, M):
    if latched == 0:
        Q[3] += P[0] * (z[3] - math.pi / 2)


def _jit_T_qB(t, z, aux, p, P, latched, Q, M):
    if latched == 0:
        Q[3] += P[0] * aux[4]


def _jit_T_LI(t, z, aux, p, P, latched, Q, M):
    if latched == 0:
        Q[3] += P[0] * aux[4] * aux[1]


def _jit_qWd(t, z, aux, p, P, latched, Q, M):
    Q[2] += P[0] * z[7]


def _jit_LI_y(t, z, aux, p, P, latched, Q, M):
    Q[1] += P[0] * aux[1]


def _jit_LI_yd(t, z, aux, p, P, latched, Q, M):
    Q[1] += P[0] * aux[1] * z[6]


def _jit_yd_abs(t, z, aux, p, P, latched, Q, M):
    Q[1] += P[0] * abs(z[6]) * z[6]


def _jit_xd_abs(t, z, aux, p, P, latched, Q, M):
    Q[0] += P[0] * abs(z[5]) * z[5]


@njit(cache=True)
def _jit_thrust_line(dT, aux, p, Q):
    """Add a thrust change dT [N] along the thrust line at B_M = L_BM xB."""
    th = aux[0]
    ang = th + p[K.QC]
    add_body_force(p[K.L_BM] * math.cos(th), p[K.L_BM] * math.sin(th), dT * math.cos(ang), dT * math.sin(ang), Q)


def _jit_T_line(t, z, aux, p, P, latched, Q, M):
    _jit_thrust_line(P[0] * aux[4], aux, p, Q)


def _jit_T_LI_line(t, z, aux, p, P, latched, Q, M):
    _jit_thrust_line(P[0] * aux[4] * aux[1], aux, p, Q)


def _jit_T_yd_line(t, z, aux, p, P, latched, Q, M):
    _jit_thrust_line(P[0] * aux[4] * z[6], aux, p, Q)


def _thrust_line(state: Any, dT: float) -> np.ndarray:
    """Generalised forces of a thrust change ``dT`` [N] along the thrust line at B_M."""
    v = state.params
    xb, _ = state.unit("B")
    ang = state.thetaB + v["qC"]
    return state.point_force(dT * np.array([math.cos(ang), math.sin(ang)]), v["L_BM"] * xb, "B")


_JIT: dict[str, Callable[..., None]] = {
    "T_line": _jit_T_line, "T_LI_line": _jit_T_LI_line, "T_yd_line": _jit_T_yd_line,
    "qBd": _jit_qBd, "qBd_abs": _jit_qBd_abs, "sgn_qBd": _jit_sgn_qBd, "qB": _jit_qB, "T_qB": _jit_T_qB,
    "T_LI": _jit_T_LI, "qWd": _jit_qWd, "LI_y": _jit_LI_y, "LI_yd": _jit_LI_yd, "yd_abs": _jit_yd_abs,
    "xd_abs": _jit_xd_abs,
}


def _sgn(x: float) -> float:
    return math.tanh(x / 0.5)


#: key -> (coordinate index, phi, Term)
TAKEOFF_TERMS: dict[str, tuple[int, Callable[[Any], float], Term]] = {
    "qBd": (3, lambda s: s.qd[3], Term("Q_qB = c qB_dot", "qB_dot", "a torque opposing the hinge rate (hinge damping)",
                                     "N*m*s/rad")),
    "qBd_abs": (3, lambda s: abs(s.qd[3]) * s.qd[3],
                Term("Q_qB = c |qB_dot| qB_dot", "qB_dot", "a torque growing with the square of the hinge rate",
                     "N*m*s^2/rad^2")),
    "sgn_qBd": (3, lambda s: _sgn(s.qd[3]), Term("Q_qB = c sign(qB_dot)", "qB_dot",
                                                "a constant torque against the hinge motion (dry friction)", "N*m")),
    "qB": (3, lambda s: s.q[3] - math.pi / 2, Term("Q_qB = c (qB - 90 deg)", "qB",
                                                  "a torque pulling the body back to hanging (hinge spring)",
                                                  "N*m/rad")),
    "qWd": (2, lambda s: s.qd[2], Term("Q_qW = c qW_dot", "qW_dot", "a torque opposing the wing pitch rate",
                                     "N*m*s/rad")),
    "T_qB": (3, lambda s: s.T, Term("Q_qB = c T", "T", "a hinge torque proportional to the thrust", "m")),
    "T_LI": (3, lambda s: s.T * s.L_I, Term("Q_qB = c T L_I", "T*L_I",
                                           "a thrust effect that depends on the immersion depth", "1")),
    # thrust changes along the thrust line (every coordinate the thrust drives, not one)
    "T_line": (-1, lambda s: _thrust_line(s, s.T), Term("dT = c T along the thrust line", "T",
                                                        "a thrust gain error (more or less thrust than modelled)",
                                                        "1")),
    "T_LI_line": (-1, lambda s: _thrust_line(s, s.T * s.L_I),
                  Term("dT = c T L_I along the thrust line", "T*L_I",
                       "a thrust that changes with the immersed length (propeller or inlet near the water)",
                       "1/m")),
    "T_yd_line": (-1, lambda s: _thrust_line(s, s.T * s.qd[1]),
                  Term("dT = c T y_dot along the thrust line", "T*y_dot",
                       "a thrust that changes with the climb rate (inflow)", "s/m")),
    "LI_y": (1, lambda s: s.L_I, Term("Q_y = c L_I", "L_I", "a vertical force proportional to the immersed length",
                                    "N/m")),
    "LI_yd": (1, lambda s: s.L_I * s.qd[1], Term("Q_y = c L_I y_dot", "L_I*y_dot",
                                               "a heave damping proportional to the wetted length", "N*s/m^2")),
    "yd_abs": (1, lambda s: abs(s.qd[1]) * s.qd[1], Term("Q_y = c |y_dot| y_dot", "y_dot",
                                                       "a vertical drag proportional to |v| v", "kg/m")),
    "xd_abs": (0, lambda s: abs(s.qd[0]) * s.qd[0], Term("Q_x = c |x_dot| x_dot", "x_dot",
                                                       "a horizontal drag proportional to |v| v", "kg/m")),
}


def takeoff_discovery(view: Any, values: Mapping[str, float], model: Any, *,
                      terms: Mapping[str, tuple[int, Callable[[Any], float], Term]] | None = None,
                      jac: np.ndarray | None = None) -> DiscoveryResult:
    """Sensitivity-library discovery at the baseline fit (one extra simulation per term and trial).

    Parameters
    ----------
    view : ProblemView
        The baseline problem view (``compare.diagnose.adapters``).
    values : mapping
        Baseline fitted values.
    model : Model
        The baseline model (each term is added to it).
    jac : ndarray, optional
        Jacobian of the weighted residual for the fitted parameters: the library is projected off it
        (:func:`~suwave_analysis.compare.discover.terms.discover_terms`).
    """
    problem = view.problem
    r0 = np.asarray(problem.residual(values), float)
    cols: dict[str, np.ndarray] = {}
    meta: dict[str, Term] = {}
    skipped: list[str] = []
    classes: dict[str, type[LibraryForce]] = {}
    lib = terms or TAKEOFF_TERMS
    for key, (coord, phi, info) in lib.items():
        cls = _term(key, coord, phi, info.unit)
        eff = cls()
        m = model + eff
        h = _step(coord, key)
        v = dict(values)
        v[f"{eff.name}.c"] = h
        try:
            # c is probed, not fitted: no fit names (no degeneracy probes, no extra simulations)
            meas = rebind(problem.measurements, m)
            prob = ComparisonProblem(problem.trials, m, [], measurements=meas) if meas is not None \
                else ComparisonProblem(problem.trials, m, [])
            r1 = np.asarray(prob.residual(v), float)
        except (SuwaveError, ValueError, ArithmeticError):
            skipped.append(key)  # a term that destabilises the integration is left out of the library
            continue
        # residual = (pred - meas)/sigma; a missing term with coefficient c means meas - pred = c * dpred/dc
        cols[key] = (r1 - r0) / h
        meta[key] = info
        classes[key] = cls
    if not cols:
        raise FitError(f"takeoff discovery: every library term failed to simulate ({', '.join(skipped)})")
    y = -r0
    ok = np.isfinite(y)
    for k in cols:
        ok &= np.isfinite(cols[k])
    fitted = np.asarray(jac, float)[ok] if jac is not None and np.shape(jac)[:1] == y.shape else None
    out = discover_terms(y[ok], {k: c[ok] for k, c in cols.items()}, meta, fitted=fitted)
    scale = view.noise_rms
    out.rmse_before *= scale
    out.rmse_after *= scale
    # each named term carries its effect (a fresh LibraryForce) so the diagnosis can refit it
    effect_of = {info.name: classes[key] for key, info in meta.items()}
    out.terms, out.alternatives = ([replace(d, rmse=d.rmse * scale, effect=effect_of[d.term]() if d.term in effect_of
                                            else None) for d in terms] for terms in (out.terms, out.alternatives))
    return out


def _step(coord: int, key: str) -> float:
    """A coefficient giving a clearly visible but still linear change of the motion."""
    return {"qBd": 2e-4, "qBd_abs": 2e-5, "sgn_qBd": 5e-4, "qB": 1e-3, "qWd": 2e-4, "T_qB": 1e-4,
            "T_LI": 1e-3, "LI_y": 0.5, "LI_yd": 1.0, "yd_abs": 0.01, "xd_abs": 0.01,
            "T_line": 0.01, "T_LI_line": 0.1, "T_yd_line": 0.005}.get(key, 1e-3)


#: thrust-line terms: a physical bound (the thrust at most doubled or cancelled) instead of 1e3 probes
_BOUND = {"T_line": 1.0, "T_LI_line": 10.0, "T_yd_line": 0.5}
