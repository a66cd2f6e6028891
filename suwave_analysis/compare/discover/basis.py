"""The declared basis of the discovery library: every candidate term is generated from it, none is picked.

Physics earns a name through the catalogue (``compare.catalogue``); discovery works from this basis
alone (docs/diagnose.md, "Discovery"):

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
from typing import Mapping, Sequence

import numpy as np

__all__ = ["Factor", "DEGREE", "LAG_TAUS_S", "MODE_FREQS_HZ", "MODE_ZETAS", "DRIFTS", "SIGN_EPS",
           "monomials", "evaluate", "monomial_name", "lag_key", "lag_tau"]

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
    return f"lag{tau * 1e3:g}ms"


def lag_tau(key: str) -> float:
    return float(key[3:-2]) * 1e-3
