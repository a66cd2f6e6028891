"""The declared basis of the discovery library: every candidate term is generated from it, none is picked.

Physics earns a name through the catalogue (``compare.diagnose.catalogue``); discovery works from this
basis alone (docs/diagnose.md, "Discovery"). Each kind declares its variables (``kinds.impact``,
``kinds.thrust``: :func:`direct_library`; the takeoff sensitivity library in
``compare.discover.takeoff``):

* **monomials** of each model's states, inputs and their magnitudes up to :data:`DEGREE`: a factor
  of a signed variable ``v`` with exponent ``e`` is ``sign(v)|v|^e`` (odd: ``v``, ``v|v|``, ``v^3``)
  or ``|v|^e`` (even: ``|v|``, ``v^2``, ``|v|^3``); a non-negative variable (a depth, an immersed
  length, a thrust) has one factor per exponent; ``sign(v)`` (exponent 0, odd) for rates; products
  of distinct variables with a total exponent up to the degree;
* **first-order lags** of the inputs (thrust) or of the predicted channel (sensor low-pass), time
  constants on :data:`LAG_TAUS_S`;
* **sensor modes** on the frequency grid :data:`MODE_FREQS_HZ` (plus the residual's own spectral
  peaks), damping ratios :data:`MODE_ZETAS`;
* **slow drifts** ``t``, ``t^2`` from the trial's reference event, and (thrust) their products with
  the thrust.

A monomial is a tuple of :class:`Factor`; :func:`monomials` generates them and :func:`evaluate`
computes one on arrays.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from .base import LibraryTerm

__all__ = ["Factor", "DEGREE", "LAG_TAUS_S", "MODE_FREQS_HZ", "MODE_ZETAS", "DRIFTS", "SIGN_EPS",
           "monomials", "evaluate", "monomial_name", "lag_key", "lag_tau", "direct_library"]

#: highest total exponent of a monomial, per model kind
DEGREE = {"impact": 4, "thrust": 3, "takeoff": 2}
#: time constants [s] of the first-order lags (a factor 2 apart: 2 ms to 256 ms)
LAG_TAUS_S = tuple(float(x) for x in 0.002 * 2.0 ** np.arange(8))
#: natural frequencies [Hz] of the sensor-mode columns (17 points, 4-200 Hz, about 28 % apart)
MODE_FREQS_HZ = tuple(float(x) for x in np.geomspace(4.0, 200.0, 17))
#: damping ratios of the sensor-mode columns (one group per frequency)
MODE_ZETAS = (0.02, 0.07, 0.25)
#: slow drifts, powers of the time from the trial's reference event
DRIFTS = (1, 2)
#: ``sign(v)`` is smoothed as ``tanh(v / SIGN_EPS)`` (in the variable's unit: rad/s, m/s)
SIGN_EPS = 0.5


@dataclass(frozen=True)
class Factor:
    """``sign(v)|v|^e`` (``odd``) or ``|v|^e`` of the variable ``var``."""

    var: str
    e: int
    odd: bool
    signed: bool = True

    @property
    def name(self) -> str:
        """The factor in words: ``v``, ``v^2``, ``|v|``, ``sign(v)|v|^2`` ..."""
        v = self.var
        if not self.signed:
            return v if self.e == 1 else f"{v}^{self.e}"
        if self.e == 0:
            return f"sign({v})"
        if self.odd:
            return {1: v, 2: f"{v}|{v}|"}.get(self.e, f"{v}^{self.e}" if self.e % 2 else f"{v}^{self.e - 1}|{v}|")
        if self.e % 2 == 0:
            return f"{v}^{self.e}"
        return f"|{v}|" if self.e == 1 else f"|{v}|^{self.e}"


def _factors(var: str, signed: bool, e: int, sign_ok: bool) -> list[Factor]:
    if e == 0:
        return [Factor(var, 0, True)] if signed and sign_ok else []
    if not signed:
        return [Factor(var, e, False, False)]
    return [Factor(var, e, True), Factor(var, e, False)]


def monomials(variables: Sequence[tuple[str, bool]], degree: int, *, sign_of: Sequence[str] = ()
              ) -> list[tuple[Factor, ...]]:
    """Every monomial of ``variables`` (``(name, signed)``) with total exponent 1..``degree``.

    ``sign_of`` names the signed variables that also get ``sign(v)`` (rates: dry friction). Each
    variable appears at most once per monomial; ``sign(v)`` is never multiplied by another factor.
    """
    out: list[tuple[Factor, ...]] = []
    out += [(Factor(v, 0, True),) for v, signed in variables if signed and v in sign_of]
    for r in range(1, len(variables) + 1):
        for combo in itertools.combinations(variables, r):
            for exps in itertools.product(range(1, degree + 1), repeat=r):
                if sum(exps) > degree:
                    continue
                choices = [_factors(v, s, e, False) for (v, s), e in zip(combo, exps)]
                out += [tuple(fs) for fs in itertools.product(*choices)]
    return out


def monomial_name(mono: Sequence[Factor]) -> str:
    """The monomial's name: its factors' names joined by ``*``."""
    return "*".join(f.name for f in mono)


def evaluate(mono: Sequence[Factor], values: Mapping[str, np.ndarray]) -> np.ndarray:
    """The monomial on arrays of its variables."""
    out = None
    for f in mono:
        v = np.asarray(values[f.var], float)
        if f.e == 0:
            term = np.tanh(v / SIGN_EPS)
        else:
            term = np.abs(v) ** f.e * (np.sign(v) if f.odd else 1.0)
        out = term if out is None else out * term
    return np.asarray(out, float)


def lag_key(tau: float) -> str:
    """The library key of a lag of ``tau`` seconds (``lag20ms``)."""
    return f"lag{tau * 1e3:g}ms"


def lag_tau(key: str) -> float:
    """The lag [s] a library ``key`` (``lag20ms``) names."""
    return float(key[3:-2]) * 1e-3


def _lowpass(t: np.ndarray, y: np.ndarray, tau: float) -> np.ndarray:
    from ..models.effects.filters import lowpass1

    out = np.zeros_like(y)
    ok = np.isfinite(y)
    if ok.sum() >= 2:
        out[ok] = lowpass1(t[ok], y[ok], tau)
    return out


def direct_library(kind: str, variables: Sequence[tuple[str, bool]], *, chan: str, unit: str, offset: str,
                   force_words: str, lag_words: str, wet: str | None = None, drifts_times_chan: bool = False,
                   drift_from_zero: bool = False) -> tuple[dict[str, LibraryTerm], Callable[..., dict[str, np.ndarray]]]:
    """The direct-discovery library of a kind from the declared basis: ``(terms, columns)``.

    Parameters
    ----------
    kind : str
        Its degree is :data:`DEGREE` ``[kind]``.
    variables : sequence of (name, signed)
        The monomials' variables (signals of the kind's library).
    chan : str
        The signal whose first-order lags are columns (the predicted channel or the input).
    unit, offset : str
        The measured unit and the name of the constant term's dependence (``"bias"``, ``"tare"``).
    force_words, lag_words : str
        "<force_words> <monomial>", "a first-order lag of N ms on <lag_words>".
    wet : str, optional
        A variable whose positive values gate the monomials (impact: the depth; dry, no force).
    drifts_times_chan : bool
        Also the drifts times ``chan`` (a time-varying thrust).
    drift_from_zero : bool
        The drifts start at t = 0 (the command), zero before.

    Returns
    -------
    terms : dict of key -> LibraryTerm
        Keys are the terms' names: ``"const"``, the monomial (``"x*v|v|"``), ``"t"``, ``"t^2"``,
        ``"t*T"``, ``"lag32ms"``.
    columns : callable
        ``columns(t_s, signals, keys=None) -> {key: column}`` (``keys``: only these).
    """
    monos = {monomial_name(m): m for m in monomials(variables, DEGREE[kind])}
    terms: dict[str, LibraryTerm] = {"const": LibraryTerm(offset, "a constant offset of the sensor (bias, tare)", unit)}
    for name, mono in monos.items():
        terms[name] = LibraryTerm("*".join(f.var for f in mono), f"{force_words} {name}", "")
    drift_of: dict[str, tuple[int, bool]] = {}
    for d in DRIFTS:
        tn = "t" if d == 1 else f"t^{d}"
        terms[tn] = LibraryTerm("time", f"a drift of the sensor growing as {tn}", f"{unit}/s^{d}")
        drift_of[tn] = (d, False)
        if drifts_times_chan:
            terms[f"{tn}*{chan}"] = LibraryTerm(f"time*{chan}", f"a {chan} that changes with time as {tn}", f"1/s^{d}")
            drift_of[f"{tn}*{chan}"] = (d, True)
    lags = {lag_key(tau): tau for tau in LAG_TAUS_S}
    for key, tau in lags.items():
        terms[key] = LibraryTerm("lag", f"a first-order lag of {tau * 1e3:g} ms on {lag_words}", "1")

    def columns(t: np.ndarray, signals: Mapping[str, np.ndarray], keys: Sequence[str] | None = None
                ) -> dict[str, np.ndarray]:
        t = np.asarray(t, float)
        c = np.asarray(signals[chan], float)
        gate = np.asarray(signals[wet], float) > 0 if wet else np.ones_like(t, bool)
        out: dict[str, np.ndarray] = {}
        for key in (terms if keys is None else [k for k in keys if k in terms]):
            if key == "const":
                out[key] = np.ones_like(t)
            elif key in monos:
                out[key] = np.where(gate, evaluate(monos[key], signals), 0.0)
            elif key in lags:
                out[key] = _lowpass(t, c, lags[key]) - c
            else:
                d, times = drift_of[key]
                base = (np.clip(t, 0.0, None) if drift_from_zero else t) ** d
                out[key] = base * c if times else base
        return out

    return terms, columns
