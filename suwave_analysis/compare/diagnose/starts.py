"""Where a candidate's refit starts: the typical value, resonance multi-starts, continuation in the strength.

A refit from the effect's null can stop in a local minimum: a frequency fit sticks near its start
frequency, and a strong effect's refit bends the model's own parameters first. :func:`fit_candidate`
tries the starts that matter and continues the best to convergence (docs/diagnose.md, "Speed").
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from ...errors import FitError, SuwaveError
from .catalogue import Candidate
from .hypothesis import HypothesisFit, Thresholds, problem_params, fit_hypothesis

__all__ = ["MULTISTART_NFEV", "CONTINUATION", "COLD_SHORT", "fit_candidate"]

#: function evaluations of the short fit from each extra start of a resonance-like candidate
MULTISTART_NFEV = 12


def fit_candidate(prob: Any, cand: Candidate, start: Mapping[str, float], free: list[str], base: HypothesisFit,
                   th: Thresholds, peaks: Sequence[float], slow: bool, max_nfev: int) -> HypothesisFit:
    """Refit one candidate from its best start.

    Two-point start: the effect's typical value instead of its null when it already fits better. A
    fast candidate that did not move from its null (or has none, e.g. a frequency) is tried once
    more from its typical value. A resonance-like candidate (``Candidate.multistart``: the fit sticks
    near its start frequency) gets a short fit (:data:`MULTISTART_NFEV`) from each of its starts (null,
    typical, spread and spectral-peak ones) and the best is continued to convergence.
    """
    spec = problem_params(prob)
    typical = {k: spec[k][0] for k in cand.free if k in spec}
    if any(typical[k] != start.get(k) for k in typical):
        r_typ = np.asarray(prob.residual({**start, **typical}), float)
        if np.isfinite(r_typ).all() and float(np.dot(r_typ, r_typ)) < base.rss:
            start = {**start, **typical}

    def attempt(at: Mapping[str, float], nfev: int) -> HypothesisFit | None:
        try:
            return fit_hypothesis(prob, cand.name, start=at, free=free, max_nfev=nfev, tol=1e-6)
        except SuwaveError:
            return None

    extras = cand.multistart_values(peaks)
    if extras:
        pool = [start, {**start, **typical}] + [{**start, **e} for e in extras]
        pool = list({tuple(at.get(k) for k in free): at for at in pool}.values())  # no start twice
        short = [f for f in (attempt(at, MULTISTART_NFEV) for at in pool) if f is not None]
        if not short:
            raise FitError(f"{cand.name}: no start of the multi-start refit could be fitted")
        best = min(short, key=lambda f: f.rss)
        return attempt(best.values, max_nfev) or best
    fit = fit_hypothesis(prob, cand.name, start=start, free=free, max_nfev=max_nfev, tol=1e-6)
    no_null = any(cand.null.get(k) is None for k in cand.free)
    if not slow and (no_null or (base.rss - fit.rss) / max(fit.n, 1) < th.min_gain) \
            and any(abs(typical[k] - start.get(k, typical[k])) > 0 for k in typical):
        again = attempt({**start, **typical}, max_nfev)
        if again is not None and again.rss < fit.rss:
            fit = again
    promising = (base.rss - fit.rss) / max(fit.n, 1) >= th.min_gain
    if not slow and promising and fit.rms > th.explained_ratio and base.rms > th.baseline_excess:
        # continuation in the strength: a strong effect's refit from its null can stop in a local
        # minimum (the model's own parameters bend first); short fits from strengths spread over the
        # physical range, the best continued to convergence
        pool = [{**fit.values, **e} for e in _strength_starts(cand, spec, fit.values)]
        short = [f for f in (attempt(at, MULTISTART_NFEV) for at in pool) if f is not None and f.rss < fit.rss]
        if short:
            again = attempt(min(short, key=lambda f: f.rss).values, max_nfev)
            fit = again if again is not None and again.rss < fit.rss else min(short, key=lambda f: f.rss)
    if fit.rms > th.explained_ratio and base.rms > th.baseline_excess:
        fit = _cold_starts(prob, cand, spec, free, fit, attempt, max_nfev)
    return fit


#: cold starts short-fitted (the best by their residual)
COLD_SHORT = 2


def _cold_starts(prob: Any, cand: Candidate, spec: Mapping[str, tuple[float, float, float, bool]],
                 free: list[str], fit: HypothesisFit, attempt: Any, max_nfev: int) -> HypothesisFit:
    """Restart a refit that still leaves more than the "explained" error from the data's own estimates.

    The warm start (the baseline optimum) can sit in the wrong basin for a strong effect: the
    baseline bent the model's parameters and moved the nuisances (entry time, bias, speed) to
    compensate. Cold starts take every free parameter from its start estimate (the model's
    defaults, the nuisances from the data) with the strength at the warm refit's value and spread
    over its physical range (null to each bound: :data:`CONTINUATION` and the bound itself). Each is
    screened by one residual evaluation; the :data:`COLD_SHORT` best get a short fit, and the best of
    those is continued to convergence; it replaces the warm refit when it fits better.
    """
    cold = {k: spec[k][0] for k in free if k in spec and k not in cand.free}
    alt_of = getattr(prob, "alternative_starts", None)
    alt = {k: v for k, v in (alt_of() if callable(alt_of) else {}).items() if k in cold}
    origins = [cold] + ([{**cold, **alt}] if alt else [])
    strengths = [{k: fit.values[k] for k in cand.free if k in fit.values}]
    strengths += _strength_starts(cand, spec, {}, fractions=CONTINUATION + (1.0,))
    scored = []
    for at in ({**fit.values, **o, **e} for o in origins for e in strengths):
        r = np.asarray(prob.residual(at), float)
        if np.isfinite(r).all():
            scored.append((float(np.dot(r, r)), at))
    scored.sort(key=lambda s: s[0])
    short = [f for f in (attempt(at, MULTISTART_NFEV) for _, at in scored[:COLD_SHORT]) if f is not None]
    if not short:
        return fit
    best = min(short, key=lambda f: f.rss)
    again = attempt(best.values, max_nfev)
    best = again if again is not None and again.rss < best.rss else best
    return best if best.rss < fit.rss else fit


#: fractions of the way from an effect's null to each bound of its strength tried by the continuation
CONTINUATION = (0.05, 0.2, 0.6)


def _strength_starts(cand: Candidate, spec: Mapping[str, tuple[float, float, float, bool]],
                     at: Mapping[str, float], fractions: Sequence[float] = CONTINUATION) -> list[dict[str, float]]:
    """Strengths spread over the physical range (bounds) from the null (``fractions`` of the way to each
    bound), on the side the refit moved to (both when it did not move or ``at`` lacks it), one parameter
    at a time."""
    out = []
    for k in cand.free:
        null = cand.null.get(k)
        if k not in spec or null is None:
            continue
        _, lo, hi, _ = spec[k]
        side = at.get(k, null) - null  # continue on the side the refit moved to (both when it did not move)
        for bound in (lo, hi):
            if not math.isfinite(bound) or bound == null or side * (bound - null) < 0:
                continue
            out += [{k: null + f * (bound - null)} for f in fractions
                    if abs(null + f * (bound - null) - at.get(k, null)) > 1e-12]
    return out


