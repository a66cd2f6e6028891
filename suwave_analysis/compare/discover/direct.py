"""Discovery on impact and thrust trials: the measured channel is itself a force (see ``compare.discover.terms``).

The residual (measured minus predicted accelerometer or load-cell signal) is regressed directly on
the library of :func:`~suwave_analysis.compare.discover.terms.signal_library` (functions of the model's
depth, velocity, deceleration, thrust, time) plus, at the residual's spectral peaks, modes excited by the predicted signal and steady sinusoids. Each
named term carries an effect so that the diagnosis can add it to the model and refit it with the
model's parameters and nuisances (the ladder rung ``base + discovered: <term>``):

* :class:`WetForceTerm`: an impact term in the depth and velocity (``x^a v^b |v|^k``) read as a force
  in the dynamics, so that it also changes the trajectory;
* :class:`DirectTerm`: a sensor effect adding ``c * phi(signals)`` to the predicted channel (bias,
  drift, gain, lag, and every thrust term: the thrust model is algebraic), ``phi`` the library
  column computed from the simulation itself;
* :class:`SensorMode`: for a resonance, a lightly damped mode at the discovered frequency excited by
  the predicted channel (``y'' + 2 zeta w y' + w^2 y = w^2 f``, measured ``f + g (y - f)``), whose
  frequency, damping and strength are refitted.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, ClassVar, Mapping

import numpy as np

from ...kinds.registry import declared, get_kind
from ...models import layout as K
from ...models.effects.filters import resonator2
from ...models.effects.base import Effect
from ...models.params import Parameter
from ...kinds import basis as B
from .terms import DiscoveryResult, Term, discover_terms, signal_library, spectral_peaks

__all__ = ["DirectTerm", "SensorMode", "WetForceTerm", "direct_discovery"]

#: damping ratios of the resonance columns (one group per frequency: the best-fitting one is named)
MODE_ZETAS = B.MODE_ZETAS


def _library(kind: str) -> Any:
    """The kind's direct-discovery library (``kinds.<kind>.LIBRARY``)."""
    return get_kind(kind).library


class DirectTerm(Effect):
    """SENSOR: a discovered term added to the predicted channel, ``f_m = f + c phi(signals)``.

    Built by :func:`direct_discovery` for one library key (a subclass per term); ``phi`` is the
    library column of :func:`~suwave_analysis.compare.discover.terms.signal_library` evaluated on the
    simulation, so the refit sees the same regressor the discovery did.
    """

    name = "lib_direct"
    sensor = True
    kinds = declared("library")
    PARAMS = (Parameter("c", 0.0, "1", -1e6, 1e6, doc="coefficient of the discovered term"),)
    key: ClassVar[str] = "const"
    kind: ClassVar[str] = "impact"

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        c = p["c"]
        if c == 0.0:
            return result
        lib = _library(self.kind)
        cols, _ = signal_library(self.kind, np.asarray(result.t_s, float), lib.result_signals(result), keys=[self.key])
        ch = lib.channel
        y = np.asarray(getattr(result, ch), float)
        return result.replace(**{ch: y + c * np.nan_to_num(cols[self.key])})

    @classmethod
    def rung_starts(cls, coefficient: float) -> list[dict[str, float]]:
        """One start, the regression's value: the predicted channel is linear in ``c``."""
        return [{"c": float(coefficient) if np.isfinite(coefficient) else 0.0}]


def _bound(c0: float) -> float:
    """Bounds of a discovered coefficient: ``±1e3`` times the regression's value (never a blanket 1e6
    when there is one: a probe of the bound range must not break the integration)."""
    return 1e3 * abs(c0) if np.isfinite(c0) and c0 != 0.0 else 1e6


def _wet_force_jit(t, z, aux, p, P, latched, Q, M):
    """P = (c, a, b, k): F = -c m x^a v^b |v|^k while x > 0 (so the deceleration grows by c phi)."""
    x = z[0]
    if x <= 0.0:
        return
    v = z[1]
    phi = x ** P[1] * (v if P[2] != 0.0 else 1.0) * abs(v) ** P[3]
    Q[0] += -P[0] * p[K.IM_M] * phi


class WetForceTerm(Effect):
    """A discovered impact force in the dynamics, ``F = -c m x^a v^b |v|^k`` while the nose is wet.

    The library column ``x^a v^b |v|^k`` read as a force: it changes the deceleration by ``c phi``
    and, through it, the depth and velocity (a term added to the measured channel only would not).
    The exponents are fixed per term (a subclass each, :func:`wet_force_term`); ``c`` is refitted.
    """

    name = "lib_force"
    kinds = ("impact",)
    PARAMS = (Parameter("c", 0.0, "1", -1e6, 1e6, doc="coefficient of the discovered force term"),
              Parameter("a", 0.0, "1", 0.0, 3.0, vary=False, doc="exponent of the depth"),
              Parameter("b", 0.0, "1", 0.0, 1.0, vary=False, doc="1: times the velocity"),
              Parameter("k", 0.0, "1", 0.0, 2.0, vary=False, doc="exponent of the speed |v|"))
    jit = staticmethod(_wet_force_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> float:
        if state.x <= 0.0:
            return 0.0
        v = state.v
        return -p["c"] * state.params["m"] * state.x ** p["a"] * (v if p["b"] else 1.0) * abs(v) ** p["k"]


def _force_exponents() -> dict[str, tuple[int, int, int]]:
    """Impact library keys that are forces (every monomial of x and v): exponents (a, b, k) of
    ``x^a v^b |v|^k`` (an odd factor of v is ``v |v|^(e-1)``, an even one ``|v|^e``)."""
    out = {}
    for mono in B.monomials((("x", False), ("v", True)), B.DEGREE["impact"]):
        a = next((f.e for f in mono if f.var == "x"), 0)
        fv = next((f for f in mono if f.var == "v"), None)
        b, k = (0, 0) if fv is None else ((1, fv.e - 1) if fv.odd else (0, fv.e))
        out[B.monomial_name(mono)] = (a, b, k)
    return out


#: impact library keys that are forces: exponents (a, b, k) of x^a v^b |v|^k
FORCE_TERMS = _force_exponents()


def wet_force_term(key: str, c0: float, unit: str) -> WetForceTerm:
    """The :class:`WetForceTerm` of one impact library key (bounded to ``±1e3 |c0|``)."""
    a, b, k = FORCE_TERMS[key]
    bound = _bound(c0)
    params = (Parameter("c", 0.0, unit or "1", -bound, bound, doc=f"coefficient of the discovered force {key}"),
              *WetForceTerm.PARAMS[1:])
    cls = type(f"WetForceTerm_{key}", (WetForceTerm,), {"PARAMS": params})
    return cls(a=float(a), b=float(b), k=float(k))


def direct_term(kind: str, key: str, c0: float, unit: str) -> type[DirectTerm]:
    """The :class:`DirectTerm` subclass of one library key, bounded to ``±1e3 |c0|``."""
    bound = _bound(c0)
    params = (Parameter("c", 0.0, unit or "1", -bound, bound, doc=f"coefficient of the discovered term {key}"),)
    return type(f"DirectTerm_{kind}_{key}", (DirectTerm,), {"key": key, "kind": kind, "PARAMS": params})


class SensorMode(Effect):
    """SENSOR: a discovered resonance, a mode at ``f_n`` excited by the predicted channel.

    ``f_m = f + g (y - f)``, ``y'' + 2 zeta w y' + w^2 y = w^2 f``, ``w = 2 pi f_n``: ``g`` [1] how much
    of the mode the sensor sees (0 = none), ``f_n`` [Hz] within ±20 % of the discovered peak,
    ``zeta`` [1] its damping ratio.
    """

    name = "lib_mode"
    sensor = True
    kinds = declared("library")
    PARAMS = (Parameter("g", 0.0, "1", -0.5, 3.0, doc="fraction of the mode the sensor sees"),
              Parameter("f_n", 20.0, "Hz", 16.0, 24.0, doc="natural frequency of the discovered mode"),
              Parameter("zeta", 0.05, "1", 0.005, 0.5, doc="damping ratio of the discovered mode"))
    strength: ClassVar[str] = "g"
    kind: ClassVar[str] = "impact"
    f_peak: ClassVar[float] = 20.0
    zeta0: ClassVar[float] = 0.05

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        if p["g"] == 0.0:
            return result
        ch = _library(self.kind).channel
        f = np.asarray(getattr(result, ch), float)
        y = resonator2(np.asarray(result.t_s, float), f, p["f_n"], p["zeta"])
        return result.replace(**{ch: f + p["g"] * (y - f)})

    @classmethod
    def rung_starts(cls, coefficient: float) -> list[dict[str, float]]:
        """Start points of the refit: the regression's strength, and a tenth of it, at the discovered
        frequency and damping."""
        g0 = float(np.clip(coefficient, -0.5, 3.0)) if np.isfinite(coefficient) else 0.3
        return [{"g": g, "f_n": cls.f_peak, "zeta": cls.zeta0} for g in dict.fromkeys((g0, 0.1 * g0, 0.3))]


def sensor_mode(kind: str, f_hz: float, zeta: float = 0.05) -> type[SensorMode]:
    """The :class:`SensorMode` subclass of one discovered frequency [Hz] and damping ratio."""
    params = (SensorMode.PARAMS[0],
              Parameter("f_n", f_hz, "Hz", 0.8 * f_hz, 1.2 * f_hz, doc="natural frequency of the discovered mode"),
              SensorMode.PARAMS[2].with_value(zeta))
    return type(f"SensorMode_{kind}", (SensorMode,), {"kind": kind, "f_peak": float(f_hz), "zeta0": float(zeta),
                                                     "PARAMS": params})


def _reference_time(problem: Any, values: Mapping[str, float], trial: str) -> float:
    from ..problem import NUISANCE_SEP

    for key in ("t_cmd", "t_entry"):
        name = f"{trial}{NUISANCE_SEP}{key}"
        if name in values:
            return float(values[name])
    m = next(m for m in problem.measurements if m.name == trial)
    return float(m.window[0])


def _trial_series(kind: str, view: Any, values: Mapping[str, float]) -> list[tuple]:
    """Per trial and channel: (time from the reference event, measured − predicted, signals, sigma,
    rows of the problem's residual)."""
    problem = view.problem
    res = problem.channel_residuals(values)
    sigs = problem.signals(values)
    rows = {(trial, ch): slice(a, b) for trial, ch, a, b in problem.layout}
    out = []
    for trial, chans in res.items():
        df = sigs[trial]
        s_ref = _reference_time(problem, values, trial)
        for ch, (t, r, sigma, _) in chans.items():
            s = np.asarray(t, float) - s_ref
            get = lambda k: np.nan_to_num(np.asarray(df[k], float)) if k in df else np.zeros_like(s)  # noqa: E731
            sig = _library(kind).measured_signals(get)
            out.append((s, -np.asarray(r, float), sig, sigma, rows[(trial, ch)]))
    return out


def residual_peaks(series: list[tuple], n_peaks: int = 2, tol: float = 0.15) -> list[float]:
    """Spectral peaks [Hz] the trials' residuals share.

    Each trial's residual gives its strongest peaks (:func:`~suwave_analysis.compare.discover.terms.spectral_peaks`);
    peaks within ``tol`` (relative) of each other are one cluster, scored by the sum of the excess
    rms (over the noise) of the trials that show it, so that a resonance seen in the strongly excited
    trials wins over a noise peak of one quiet trial. Returns the median frequency of the
    ``n_peaks`` best clusters.
    """
    found: list[tuple[float, float]] = []
    for s, y, _, sigma, *_ in series:
        ok = np.isfinite(y)
        weight = max(float(np.sqrt(np.mean((y[ok] / sigma) ** 2))) - 1.0, 0.0) + 1e-3 if ok.any() else 0.0
        found += [(f, weight) for f in spectral_peaks(s[ok], y[ok], n_peaks=n_peaks)]
    clusters: list[list[tuple[float, float]]] = []
    for f, w in sorted(found):
        if clusters and f <= clusters[-1][0][0] * (1.0 + tol):
            clusters[-1].append((f, w))
        else:
            clusters.append([(f, w)])
    clusters.sort(key=lambda c: -sum(w for _, w in c))
    return [float(np.median([f for f, _ in c])) for c in clusters[:n_peaks]]


def direct_discovery(kind: str, view: Any, values: Mapping[str, float],
                     jac: np.ndarray | None = None) -> DiscoveryResult:
    """Stack every trial's measured-minus-predicted residual and its library, then sparse-regress.

    Parameters
    ----------
    kind : {"impact", "thrust"}
    view : ProblemView
        The baseline problem (``compare.diagnose.adapters``).
    values : mapping
        Fitted values (of the baseline, or of the model discovery looks at).
    jac : ndarray, optional
        Jacobian of the weighted residual for the fitted parameters (rows of ``view.residual``): the
        library is projected off it (:func:`~suwave_analysis.compare.discover.terms.discover_terms`).

    Returns
    -------
    DiscoveryResult
        Terms best first, each with its effect (:class:`DirectTerm` or :class:`SensorMode`).
    """
    series = _trial_series(kind, view, values)
    peaks = residual_peaks(series)
    ys, cols_all, terms_all, jrows = [], {}, {}, []
    for s, y, sig, sigma, rows in series:
        if jac is not None and np.size(jac):
            jrows.append(np.asarray(jac, float)[rows])
        cols, terms = signal_library(kind, s, sig)
        fs = 1.0 / float(np.median(np.diff(s))) if s.size > 1 else 0.0
        # modes on the declared frequency grid and at the residual's shared peaks
        for f in sorted(set(B.MODE_FREQS_HZ) | set(peaks)):
            seen = f < 0.45 * fs  # a mode above this trial's Nyquist band is not seen in it (a zero column)
            g = f"res{f:.1f}"
            dep = f"resonance {f:.1f} Hz"
            # a mode excited by the predicted signal (its amplitude follows each trial's excitation)
            for zeta in MODE_ZETAS:
                key = f"mode_{g}_z{zeta:g}"
                cols[key] = resonator2(s, sig["chan"], f, zeta) - sig["chan"] if seen else np.zeros_like(s)
                terms[key] = Term(f"H2({f:.1f} Hz, zeta {zeta:g}) f - f", dep,
                                  f"a resonance at {f:.1f} Hz excited by the measured force (structure, mount "
                                  "or stand)", "1", g)
            # a steady periodic disturbance (mains hum, a rotor harmonic) at a residual peak: not excited
            for fn, name in ((np.sin, "sin"), (np.cos, "cos")) if f in peaks else ():
                key = f"{name}_{g}"
                cols[key] = fn(2 * np.pi * f * s)
                terms[key] = Term(f"{name}(2 pi {f:.1f} Hz t)", dep,
                                  f"a steady periodic disturbance at {f:.1f} Hz (hum, vibration)", "", g)
        ys.append(y / sigma)
        for k, c in cols.items():
            cols_all.setdefault(k, []).append(np.asarray(c, float) / sigma)
        terms_all.update(terms)
    y = np.concatenate(ys)
    cols = {k: np.concatenate(v) for k, v in cols_all.items() if len(v) == len(ys)}
    fitted = np.concatenate(jrows) if jrows and len(jrows) == len(ys) else None
    out = discover_terms(y, cols, terms_all, fitted=fitted)
    # y and the columns are both divided by sigma, so coefficients are in the measured unit per term
    # unit already; rms values are in noise units: back to the measured unit
    scale = view.noise_rms
    out.rmse_before *= scale
    out.rmse_after *= scale
    key_of = {info.name: k for k, info in terms_all.items()}

    def with_effect(d: Any) -> Any:
        key = key_of[d.term]
        if key.startswith("mode_"):
            eff = sensor_mode(kind, float(key.split("_")[1][3:]), zeta=float(key.rsplit("_z", 1)[1]))()
        elif key.startswith(("sin_", "cos_")):
            eff = None  # a steady disturbance is named, not refitted as a model term
        elif key in FORCE_TERMS and kind in WetForceTerm.kinds:
            eff = wet_force_term(key, d.coefficient, d.unit)
        else:
            eff = direct_term(kind, key, d.coefficient, d.unit)()
        return replace(d, rmse=d.rmse * scale, effect=eff)

    out.terms = [with_effect(d) for d in out.terms]
    out.alternatives = [with_effect(d) for d in out.alternatives]
    return out
