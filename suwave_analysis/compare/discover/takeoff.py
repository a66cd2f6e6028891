"""Discovery on takeoff trials: sensitivity library of generalised-force terms (see ``compare.discover.terms``).

The measured channels of a takeoff are marker positions, the double integral of the forces, so a
missing force is not visible in them directly. Each library term is a generalised force
``c * phi(states)`` on one coordinate (the hinge qB, the wing pitch qW, the heave y, the surge x) or
a thrust change along the thrust line, generated from the declared basis (``kinds.basis``:
monomials of each coordinate's angle or position and rate, with magnitudes, up to degree 2; the
immersed length for the heave; the thrust times monomials of degree 1 and its first-order lags),
added to the model as an effect; its column is the change of the residual per unit ``c``, and the
sparse regression of the baseline residual on these columns names the term (a first-order,
Gauss-Newton reading of "which force is missing").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np
from numba import njit

from ...errors import FitError, ModelError, SuwaveError
from ...kinds.base import rebind
from ...models import layout as K
from ...models.layout import add_body_force
from ...models.effects.base import Effect
from ...models.params import Parameter
from ..problem import ComparisonProblem
from ...kinds import basis as B
from ...kinds.basis import SIGN_EPS
from .terms import DiscoveryResult, Term, discover_terms

__all__ = ["LibraryForce", "TermSpec", "TAKEOFF_TERMS", "library_term", "takeoff_discovery"]


class LibraryForce(Effect):
    """A generalised force ``c phi(state)`` on one coordinate: one term of the discovery library.

    Not registered in the catalogue: built by :func:`library_term` for each monomial of the declared
    basis (``kinds.basis``). ``phi`` is a product of at most two factors ``sign(v)|v|^e``
    or ``|v|^e`` of the states (``x, y, qW, qB - 90 deg`` and their rates), the immersed length
    ``L_I`` and the thrust ``T``, optionally times a lag of the thrust
    (``T_ss shape(s; tau, tau_l) - T``, the first-order thrust through one more lag ``tau_l``). It acts on
    one coordinate (hinge torques until the latch) or as a thrust change along the thrust line. One
    compiled kernel (:func:`_jit_mono`) serves every term; the fixed parameters select the monomial.
    The coefficient's bounds are ``±1e3`` times its probe value (:func:`_probe`), never a blanket
    ``±1e6`` that a finite-difference probe of the bound range would turn into a force that breaks the
    integration.
    """

    name = "library_term"
    kinds = ("takeoff",)
    PARAMS = (Parameter("c", 0.0, "1", -1e6, 1e6, doc="coefficient of the library term"),
              Parameter("coord", 3.0, "1", 0.0, 5.0, vary=False, doc="coordinate (0-3), 5 = the thrust line"),
              Parameter("i1", -1.0, "1", -1.0, 11.0, vary=False, doc="variable of the first factor (-1: none)"),
              Parameter("e1", 1.0, "1", 0.0, 4.0, vary=False, doc="exponent of the first factor"),
              Parameter("o1", 1.0, "1", 0.0, 1.0, vary=False, doc="1: odd first factor sign(v)|v|^e"),
              Parameter("i2", -1.0, "1", -1.0, 11.0, vary=False, doc="variable of the second factor (-1: none)"),
              Parameter("e2", 1.0, "1", 0.0, 4.0, vary=False, doc="exponent of the second factor"),
              Parameter("o2", 1.0, "1", 0.0, 1.0, vary=False, doc="1: odd second factor"),
              Parameter("tl", 0.0, "s", 0.0, 1.0, vary=False, doc="lag of the thrust factor (0: none)"))


# the generic compiled term: z = (x, y, qW, qB, s, xd, yd, qWd, qBd, sd), aux[1] = L_I, aux[4] = T
# (models._kernels.AUX_NAMES); P = (c, coord, i1, e1, o1, i2, e2, o2, tl) in LibraryForce.PARAMS order
@njit(cache=True)
def _var(k: int, z: np.ndarray, aux: np.ndarray) -> float:
    if k == 3:
        return z[3] - math.pi / 2
    if k < 10:
        return z[k]
    return aux[1] if k == 10 else aux[4]


@njit(cache=True)
def _factor(v: float, e: float, odd: float) -> float:
    if e == 0.0:
        return math.tanh(v / SIGN_EPS)
    m = abs(v) ** e
    return -m if odd != 0.0 and v < 0.0 else m


@njit(cache=True)
def _jit_thrust_line(dT, aux, p, Q):
    """Add a thrust change dT [N] along the thrust line at B_M = L_BM xB."""
    th = aux[0]
    ang = th + p[K.QC]
    add_body_force(p[K.L_BM] * math.cos(th), p[K.L_BM] * math.sin(th), dT * math.cos(ang), dT * math.sin(ang), Q)


@njit(cache=True)
def _lagged_thrust(t: float, p: np.ndarray, tl: float) -> float:
    """T_ss [1 - (tau e^(-s/tau) - tl e^(-s/tl)) / (tau - tl)]: the first-order thrust through a lag tl."""
    s = t - p[K.T0]
    if s <= 0.0:
        return 0.0
    tau = p[K.TAU]
    if abs(tau - tl) < 1e-6 * tau:
        tl = tau * (1.0 - 1e-6)
    return p[K.T_SS] * (1.0 - (tau * math.exp(-s / tau) - tl * math.exp(-s / tl)) / (tau - tl))


def _jit_mono(t, z, aux, p, P, latched, Q, M):
    coord = int(P[1])
    if coord == 3 and latched != 0:
        return
    phi = 1.0
    if P[2] >= 0.0:
        phi *= _factor(_var(int(P[2]), z, aux), P[3], P[4])
    if P[5] >= 0.0:
        phi *= _factor(_var(int(P[5]), z, aux), P[6], P[7])
    if P[8] > 0.0:
        phi *= _lagged_thrust(t, p, P[8]) - aux[4]
    if coord == 5:
        _jit_thrust_line(P[0] * phi, aux, p, Q)
    else:
        Q[coord] += P[0] * phi


#: variables of the takeoff basis -> index of the generic kernel (z, then 10 = L_I, 11 = T)
VAR_INDEX = {"x": 0, "y": 1, "qW": 2, "qB": 3, "x_dot": 5, "y_dot": 6, "qW_dot": 7, "qB_dot": 8, "L_I": 10, "T": 11}
#: the declared takeoff basis: per coordinate, its variables (name, signed) and the rates that get sign()
COORDS: dict[str, tuple[int, tuple[tuple[str, bool], ...], tuple[str, ...], str, str]] = {
    "qB": (3, (("qB", True), ("qB_dot", True)), ("qB_dot",), "a hinge torque", "N*m"),
    "qW": (2, (("qW", True), ("qW_dot", True)), ("qW_dot",), "a torque on the wing pitch", "N*m"),
    "y": (1, (("y", True), ("y_dot", True), ("L_I", False)), ("y_dot",), "a vertical force", "N"),
    "x": (0, (("x", True), ("x_dot", True)), ("x_dot",), "a horizontal force", "N"),
}
#: thrust-line terms: T times the monomials of degree <= 1 of these, and T's first-order lags
LINE_VARIABLES = (("L_I", False), ("y_dot", True))
#: probe size of a term's generalised force (torque [N m], force [N], thrust change [N]) along the
#: baseline trajectory: clearly visible in the markers, still linear
PROBE_FORCE = {3: 1e-3, 2: 1e-3, 1: 0.03, 0: 0.03, 5: 0.05}


@dataclass(frozen=True)
class TermSpec:
    """One takeoff library term: its coordinate, factors (at most two), thrust lag and meaning."""

    coord: int
    factors: tuple[B.Factor, ...]
    tl: float
    info: Term

    def values(self) -> dict[str, float]:
        """The fixed parameter values that select this term in the compiled library kernel."""
        v: dict[str, float] = {"coord": float(self.coord), "tl": float(self.tl)}
        for j, f in enumerate(self.factors[:2], start=1):
            v.update({f"i{j}": float(VAR_INDEX[f.var]), f"e{j}": float(f.e), f"o{j}": float(f.odd)})
        return v

    def phi(self, sig: Mapping[str, np.ndarray], lagged: np.ndarray | None = None) -> np.ndarray:
        """The term evaluated on the signals ``sig`` (times the ``lagged`` signal for a lag term)."""
        out = B.evaluate(self.factors, sig) if self.factors else np.ones_like(next(iter(sig.values())))
        if self.tl > 0 and lagged is not None:
            out = out * lagged
        return out


def _takeoff_terms() -> dict[str, TermSpec]:
    out: dict[str, TermSpec] = {}
    for cname, (coord, variables, signs, words, unit) in COORDS.items():
        for mono in B.monomials(variables, B.DEGREE["takeoff"], sign_of=signs):
            name = B.monomial_name(mono)
            out[f"{cname}:{name}"] = TermSpec(coord, mono, 0.0, Term(
                f"Q_{cname} = c {name}", "*".join(f.var for f in mono), f"{words} proportional to {name}", unit))
    line = [()] + B.monomials(LINE_VARIABLES, 1)
    for mono in line:
        name = "*".join(["T"] + [f.name for f in mono])
        out[f"line:{name}"] = TermSpec(5, (B.Factor("T", 1, False, False),) + tuple(mono), 0.0, Term(
            f"dT = c {name} along the thrust line", "*".join(["T"] + [f.var for f in mono]),
            f"a thrust change along the thrust line proportional to {name}", "1"))
    for tau in B.LAG_TAUS_S:
        key = f"line:{B.lag_key(tau)}"
        out[key] = TermSpec(5, (), tau, Term(
            f"dT = c (L({tau * 1e3:g} ms) T - T) along the thrust line", "lag",
            f"a first-order lag of {tau * 1e3:g} ms on the thrust (rotor dynamics)", "1"))
    return out


#: every takeoff library term, generated from the declared basis: key -> TermSpec
TAKEOFF_TERMS: dict[str, TermSpec] = _takeoff_terms()
_COMPILED: list[Any] = []


def library_term(key: str, spec: TermSpec, probe: float) -> type[LibraryForce]:
    """The :class:`LibraryForce` subclass of one term, its coefficient bounded to ``±1e3 probe``."""
    if not _COMPILED:
        from ...models.layout import EFFECT_SIG

        _COMPILED.append(njit(EFFECT_SIG, cache=True)(_jit_mono))
    bound = 1e3 * abs(probe)
    fixed = spec.values()
    params = (Parameter("c", 0.0, spec.info.unit or "1", -bound, bound, doc=f"coefficient of {spec.info.name}"),
              *(p.with_value(fixed.get(p.name, p.value)) for p in LibraryForce.PARAMS[1:]))
    safe = "".join(ch if ch.isalnum() else "_" for ch in key)
    return type(f"LibraryForce_{safe}", (LibraryForce,), {
        "name": f"lib_{safe}", "PARAMS": params, "jit": staticmethod(_jit_mono), "_compiled_jit": _COMPILED[0]})


def _trajectory_signals(model: Any, values: Mapping[str, float]) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """The baseline's states, L_I and T along a simulation (for the probe sizes), and the lagged thrusts."""
    names = set(model.params())
    res = model.simulate({k: v for k, v in values.items() if k in names}, t_end=1.2,
                         t_eval=np.linspace(0.0, 1.2, 241))
    z, aux = np.asarray(res.states, float), np.asarray(res.aux, float)
    sig = {n: (z[:, i] - (math.pi / 2 if i == 3 else 0.0)) if i < 10 else aux[:, 1 if i == 10 else 4]
           for n, i in VAR_INDEX.items()}
    t = np.asarray(res.t_s, float)
    pre = t <= (res.latch_time_s if np.isfinite(res.latch_time_s) else np.inf)
    v = model.resolve({k: v for k, v in values.items() if k in names})
    pvec = model.vector(v)
    lags = {tau: np.array([_lagged_thrust(float(ti), pvec, tau) for ti in t]) - sig["T"] for tau in B.LAG_TAUS_S}
    return {**sig, "_lags": lags}, t, pre


def _probe(spec: TermSpec, sig: Mapping[str, Any], pre: np.ndarray) -> float:
    """The coefficient whose generalised force has the rms :data:`PROBE_FORCE` along the baseline."""
    phi = spec.phi({k: v for k, v in sig.items() if not k.startswith("_")}, sig["_lags"].get(spec.tl))
    sel = pre if spec.coord == 3 else np.ones_like(pre)
    r = float(np.sqrt(np.mean(phi[sel] ** 2))) if sel.any() else 0.0
    return PROBE_FORCE[spec.coord] / r if r > 0 and math.isfinite(r) else 0.0


def takeoff_discovery(view: Any, values: Mapping[str, float], model: Any, *,
                      terms: Mapping[str, TermSpec] | None = None,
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
    terms : mapping, optional
        The library (default :data:`TAKEOFF_TERMS`, the declared basis).
    jac : ndarray, optional
        Jacobian of the weighted residual for the fitted parameters: the library is projected off it
        (:func:`~suwave_analysis.compare.discover.terms.discover_terms`).

    Returns
    -------
    DiscoveryResult
        The selected terms with their coefficients, stability and refit.
    """
    if getattr(model, "kind", LibraryForce.kinds[0]) not in LibraryForce.kinds:  # e.g. the righting model
        raise ModelError(f"discovery has no declared library for the {model.kind} model (docs/diagnose.md)")
    problem = view.problem
    r0 = np.asarray(problem.residual(values), float)
    cols: dict[str, np.ndarray] = {}
    meta: dict[str, Term] = {}
    skipped: list[str] = []
    classes: dict[str, type[LibraryForce]] = {}
    sig, _, pre = _trajectory_signals(model, values)
    for key, spec in (terms or TAKEOFF_TERMS).items():
        h = _probe(spec, sig, pre)
        if not h > 0:
            continue  # a term that vanishes along the baseline trajectory cannot be probed
        cls = library_term(key, spec, h)
        eff = cls()
        m = model + eff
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
        meta[key] = spec.info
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
