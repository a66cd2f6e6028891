"""The discovery stage of a diagnosis: discovered terms added back to the model as ladder rungs.

When no catalogue effect brings the error to the noise floor, :func:`discovered_rungs` looks at what
the ladder's best model still leaves (``compare.discover``), refits the most promising discovered
terms one at a time on top of that model (each term carries an effect: a library force, a direct
term or a sensor mode), appends the best as the rung ``... + discovered: <term>`` when it pays by
the ladder's rule, and repeats on the new residual until a term no longer pays.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...errors import SuwaveError
from ..discover.terms import Discovered, DiscoveryResult
from .hypothesis import HypothesisFit, Thresholds, problem_params, fit_hypothesis
from .ladder import Ladder, LadderStep
from .pool import pool_map

__all__ = ["discovered_rungs"]


def _ladder_point(build: Callable[[tuple], Any], base: HypothesisFit, base_problem: Any, ladder: Ladder,
                  effects_of: Mapping[str, tuple]) -> tuple[HypothesisFit, Any, tuple]:
    """The ladder's best model: ``(fit carrying its values, problem, effects)`` (the baseline when
    nothing paid)."""
    best = ladder.best
    if not best.effects:
        return base, base_problem, ()
    effects = tuple(e for n in best.effects for e in effects_of[n])
    values = {**base.values, **{k: v["value"] for k, v in best.params.items()}}
    return replace(base, label=best.model, values=values), build(effects), effects


def _strength_key(eff: Any) -> str:
    """The namespaced strength parameter of a discovered term's effect (``c``, or ``g`` of a mode)."""
    return f"{eff.name}.{getattr(eff, 'strength', 'c')}"


def _rung_starts(eff: Any, coefficient: float, bounds: tuple[float, float]) -> list[dict[str, float]]:
    """Start points (short names) of a discovered term's refit.

    An effect may declare ``rung_starts(coefficient)``; otherwise its coefficient ``c`` starts at the
    regression's value, a tenth of it either way and zero (the regression's value is a first-order
    estimate that a strongly nonlinear term can overshoot into another basin, or get the sign of).
    """
    declared = getattr(eff, "rung_starts", None)
    if callable(declared):
        return list(declared(coefficient))
    c0 = float(np.clip(coefficient, *bounds)) if math.isfinite(coefficient) else 0.0
    return [{"c": c} for c in dict.fromkeys((c0, 0.1 * c0, -0.1 * c0, 0.0))]


def _refit_plan(build: Callable[[tuple], Any], values: Mapping[str, float], effects: tuple, prev: LadderStep,
                term: Discovered) -> tuple[Any, str, list[str], list[dict[str, float]]] | None:
    """The problem of ``term`` on top of the rung ``prev``: ``(problem, strength key, free, starts)``, or None."""
    eff = term.effect
    cname = _strength_key(eff)
    try:
        prob = build(effects + (eff,))
        spec = problem_params(prob)
    except SuwaveError:
        return None
    if cname not in spec:
        return None
    own = [k for k, p in eff.params().items() if p.vary and k in spec]
    free = [k for k in prev.params if k in spec] + own
    starts = [{**values, **{f"{eff.name}.{k}": v for k, v in extra.items()}}
              for extra in _rung_starts(eff, term.coefficient, spec[cname][1:3])]
    return prob, cname, free, starts


def _refit_fit(prob: Any, label: str, starts: Sequence[Mapping[str, float]], free: list[str],
               max_nfev: int) -> HypothesisFit | None:
    """The best fit over the start points (None when none could be fitted): the costly part of a refit."""
    fit: HypothesisFit | None = None
    for start in starts:
        try:
            again = fit_hypothesis(prob, label, start=start, free=free, max_nfev=max_nfev, tol=1e-6)
        except SuwaveError:
            continue
        if fit is None or again.rss < fit.rss:
            fit = again
    return fit


def _refit_score(term: Discovered, fit: HypothesisFit | None, prev: LadderStep, cname: str,
                 th: Thresholds) -> tuple[Discovered, HypothesisFit | None]:
    """The term with its refit numbers (delta BIC against ``prev``, strength, significance)."""
    if fit is None:
        return term, None
    ne = max(fit.n_eff, 1.0)
    prev_rss = prev.rms_over_noise ** 2 * fit.n
    d = ne * math.log(fit.rss / prev_rss) + (fit.k - len(prev.params)) * math.log(ne)
    gain = (prev_rss - fit.rss) / max(fit.n, 1)
    c, se = fit.values[cname], fit.stderr.get(cname, float("nan"))
    z = abs(c) / se if se and math.isfinite(se) and se > 0 else 0.0
    sig = bool(d < th.ladder_delta_bic and gain >= th.min_gain and z >= th.min_z and fit.success)
    return replace(term, rmse_refit=fit.rmse, delta_bic=d, coefficient_refit=c, coefficient_stderr=se,
                   significant=sig), fit


def _refits(build: Callable[[tuple], Any], jobs: Sequence[tuple[Mapping[str, float], tuple, LadderStep, Discovered]],
            th: Thresholds, max_nfev: int, workers: int | None) -> list[tuple[Discovered, HypothesisFit | None]]:
    """Each discovered term of ``jobs`` ``(values, effects, prev, term)`` refitted on top of the rung ``prev``
    (its ``effects``, started at ``values``), in order; the fits run on the fit pool (``compare.diagnose.pool``)."""
    plans = [_refit_plan(build, values, effects, prev, term) for values, effects, prev, term in jobs]
    tasks = [(lambda p=p, label=f"{prev.model} + discovered: {term.term}": _refit_fit(p[0], label, p[3], p[2], max_nfev))
             for p, (_, _, prev, term) in zip(plans, jobs) if p is not None]
    fits = iter(pool_map(tasks, workers))
    out = []
    for p, (_, _, prev, term) in zip(plans, jobs):
        if p is None:
            out.append((term, None))
            continue
        ok, fit = next(fits)
        if not ok:
            raise fit
        out.append(_refit_score(term, fit, prev, p[1], th))
    return out


def _alone(term: Discovered, refit: tuple[Discovered, HypothesisFit | None], ladder: Ladder
           ) -> tuple[Discovered, HypothesisFit | None]:
    """The term refitted on the baseline alone (``refit``: :func:`_refits` on the ladder's first rung), its BIC
    compared with the ladder's best model (same n_eff): ``delta_bic_alone < 0`` means the term alone
    explains the data better than the ladder."""
    alone, fit = refit
    if fit is None:
        return term, None
    ne = max(fit.n_eff, 1.0)
    best = ladder.best
    rss_best = best.rms_over_noise ** 2 * fit.n
    d = ne * math.log(fit.rss / rss_best) + (fit.k - len(best.params)) * math.log(ne)
    return replace(term, rmse_alone=alone.rmse_refit, delta_bic_alone=d), fit


def _rung(prev: LadderStep, term: Discovered, fit: HypothesisFit) -> LadderStep:
    ne = max(fit.n_eff, 1.0)
    params = {k: {"value": fit.values[k], "stderr": fit.stderr.get(k, float("nan"))} for k in fit.free}
    return LadderStep(prev.effects + (f"discovered: {term.term}",), fit.rmse, fit.rms, fit.bic(ne), fit.aicc(ne),
                      term.delta_bic, fit.n_eff, params)


def _strength(term: Discovered) -> str:
    name = getattr(term.effect, "strength", "c")
    unit = f" {term.unit}" if term.unit not in ("", "1") else ""
    return f"{name} = {term.coefficient_refit:.4g} +- {term.coefficient_stderr:.2g}{unit}"


def _superseding(t: Discovered, fit: HypothesisFit, base_step: LadderStep) -> Discovered:
    """The term ``t`` refitted alone on the baseline, with its delta BIC against the baseline rung."""
    ne = max(fit.n_eff, 1.0)
    d = ne * math.log(fit.rss / (base_step.rms_over_noise ** 2 * fit.n)) + fit.k * math.log(ne) \
        - len(base_step.params) * math.log(ne)
    k = _strength_key(t.effect)
    return replace(t, rmse_refit=t.rmse_alone, delta_bic=d, significant=True,
                   coefficient_refit=fit.values[k], coefficient_stderr=fit.stderr.get(k, float("nan")))


def discovered_rungs(build: Callable[[tuple], Any], base: HypothesisFit, base_problem: Any, ladder: Ladder,
                     results: Sequence[Any], discover: Callable[[HypothesisFit, Any], DiscoveryResult], th: Thresholds,
                     *, max_nfev: int = 200, unit: str = "", depth: int = 2,
                     tries: int = 2, workers: int | None = None) -> tuple[DiscoveryResult, str, Discovered | None]:
    """Discover what the model misses and add the discovered terms back while they pay.

    The first discovery reads the baseline residual (what the data say is missing, before any
    catalogue effect bends the model), later ones the residual of the ladder's best model. Each
    round refits the ``tries`` best discovered terms on top of the ladder's best model and appends
    the best refit as a rung when it pays. When catalogue effects are on the ladder, the first
    round's terms are first refitted on the baseline alone: a term that alone explains the data
    better than the catalogue ladder (BIC lower by more than ``-ladder_delta_bic``) *supersedes* it:
    the ladder becomes ``base, base + discovered: <term>`` and goes on from there.

    Parameters
    ----------
    build : callable
        ``build(effects) -> problem``.
    base : HypothesisFit
        The baseline fit.
    base_problem : problem
        ``build(())``.
    ladder : Ladder
        The catalogue ladder; paying rungs are appended to it (or replace it, see above).
    results : sequence of CandidateResult
        The candidates (their effects, by name, rebuild the ladder's models).
    discover : callable
        ``discover(fit, problem) -> DiscoveryResult`` at ``fit.values``.
    th : Thresholds
        The ladder's rule: ``delta_bic < ladder_delta_bic``, a drop of the residual mean square of at
        least ``min_gain`` noise variances per sample and ``|strength| / stderr >= min_z``.
    depth : int
        At most this many discovery rounds.
    tries : int
        Discovered terms refitted per round (best linear evidence first), with the library terms
        collinear with the first (``DiscoveryResult.alternatives``); the best refit is the rung.
    max_nfev : int  Most residual evaluations of one refit.
    unit : str  The unit of the residual (the measured channel's).
    workers : int, optional  Worker processes for a round's independent refits (``compare.diagnose.pool``).

    Returns
    -------
    discovery : DiscoveryResult
        The first discovery's terms (and terms found by later rounds), with the refit numbers
        (``rmse_refit``, ``delta_bic``, ``coefficient_refit``, ``coefficient_stderr``, ``significant``,
        ``rmse_alone``, ``delta_bic_alone``) of those that were refitted.
    words : str
        The sentences for the explanation.
    superseding : Discovered or None
        The term that replaced the catalogue ladder, if one did.
    """
    effects_of: dict[str, tuple] = {c.candidate.name: tuple(c.candidate.effects()) for c in results}
    report: DiscoveryResult | None = None
    superseding: Discovered | None = None
    words = ""

    def record(term: Discovered) -> None:
        i = next((i for i, t in enumerate(report.terms) if t.term == term.term), None)
        if i is None:
            report.terms.append(term)  # an alternative the refit looked at
        else:
            report.terms[i] = term

    for round_ in range(depth):
        point, problem, effects = _ladder_point(build, base, base_problem, ladder, effects_of)
        try:
            disc = discover(base, base_problem) if round_ == 0 else discover(point, problem)
        except (SuwaveError, ValueError, ArithmeticError, np.linalg.LinAlgError):
            if report is None:
                raise
            break  # a later round that fails leaves the rungs found so far
        if report is None:
            report = disc
        else:
            known = {t.term for t in report.terms}
            report.terms += [t for t in disc.terms if t.term not in known]
        prev = ladder.best
        # the best terms, and the library terms collinear with the first (only a refit tells them apart)
        candidates = [t for t in disc.terms if t.effect is not None][:tries] + \
            [t for t in disc.alternatives if t.effect is not None]
        if round_ == 0 and prev.effects:
            refits = _refits(build, [(base.values, (), ladder.steps[0], t) for t in candidates], th, max_nfev, workers)
            alone = [_alone(t, r, ladder) for t, r in zip(candidates, refits)]
            candidates = [t for t, _ in alone]
            list(map(record, candidates))
            better = [(t, f) for t, f in alone if f is not None and t.delta_bic_alone < th.ladder_delta_bic]
            if better:
                t, fit = min(better, key=lambda tf: tf[0].delta_bic_alone)
                base_step = ladder.steps[0]
                superseding = _superseding(t, fit, base_step)
                report.terms = [superseding] + [x for x in report.terms if x.term != t.term]
                words += (f" On its own the discovered term {t.term} ({t.words}) explains the data better than "
                          f"{prev.model}: the error falls from {base.rmse:.4g} to {t.rmse_alone:.4g} {unit} "
                          f"({_strength(superseding)}; delta BIC {t.delta_bic_alone:.1f} against {prev.model}).")
                ladder.steps[1:] = [_rung(base_step, superseding, fit)]
                effects_of[f"discovered: {t.term}"] = (t.effect,)
                if fit.rms <= th.explained_ratio:
                    break
                continue
        tried = _refits(build, [(point.values, effects, prev, t) for t in candidates], th, max_nfev, workers)
        for t, _ in tried:
            record(t)
        fitted = [(t, f) for t, f in tried if f is not None]
        if not fitted:
            break
        term, fit = min(fitted, key=lambda tf: tf[0].delta_bic)
        if not term.significant:
            words += (f" Refitted with the discovered term ({term.term}) the error is {fit.rmse:.4g} {unit}"
                      f" (delta BIC {term.delta_bic:.1f}): it does not pay.")
            break
        ladder.steps.append(_rung(prev, term, fit))
        effects_of[f"discovered: {term.term}"] = (term.effect,)
        words += (f" Adding the discovered term {term.term} and refitting lowers the error from {prev.rmse:.4g} "
                  f"to {fit.rmse:.4g} {unit} (delta BIC {term.delta_bic:.1f}, {_strength(term)}).")
        if fit.rms <= th.explained_ratio:
            break
    assert report is not None
    # best first: the terms that paid, by their refit's delta BIC, then the others in discovery order
    report.terms.sort(key=lambda t: (not t.significant, t.delta_bic if t.significant else 0.0))
    return report, words, superseding
