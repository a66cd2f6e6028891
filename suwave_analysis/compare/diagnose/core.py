"""Which physical effect is the model missing? Refit every candidate and rank them (issue 6).

For every candidate effect of the model kind (``compare.diagnose.catalogue``), the comparison problem is
rebuilt with that effect composed in, its few parameters are freed together with the nuisance
parameters (warm-started from the baseline fit), and the candidates are ranked by an information
criterion. The verdict is guarded against false positives, the central difficulty: a record of 10^4
samples at 512 Hz or 1 kHz is *oversampled*, its residual samples are correlated, and a raw BIC with
``n = 10^4`` rewards any extra parameter that bends the prediction towards the residual's slow
wander. So:

* The sample size in BIC/AICc and in the parameter standard errors is the **effective sample size**
  ``n_eff = sum over series of n_i / (1 + 2 sum_k rho_k)`` from the residual autocorrelation of the
  candidate's fit (initial-positive-sequence truncation, Geyer 1992). A residual that is still
  structured (the candidate does not explain it) has a small ``n_eff`` and earns little.
* A candidate is **significant** only when all hold: ``delta_bic < -10`` (with ``n_eff``); the
  baseline error is beyond the noise floor (``rmse_0 > 1.1 noise``); the residual mean square falls by
  at least 5 % of the noise variance per sample (a reduction clearly beyond what noise allows); and its
  strength parameter is at least 3 (n_eff-corrected) standard errors away from the value at which the
  effect vanishes.
* Confidence: the BIC weights ``exp(-delta_bic/2)`` of the significant candidates and the baseline
  give the posterior probability of the winner (Schwarz approximation); with a second candidate
  within 6 BIC units the verdict says it cannot tell them apart.

The engine (:func:`run_diagnosis`) is generic: it takes ``build(effects) -> problem`` where a problem
has ``params`` (name -> Parameter with ``value``/``lower``/``upper``/``vary``) and ``residual(values)``
(noise-weighted: 1.0 is the noise floor), and optionally ``segments`` (slices of the residual that
are one continuous series each), ``noise_rms`` and ``residual_scale`` (SI units per weighted unit).
:func:`diagnose` wires it to :class:`~suwave_analysis.compare.problem.ComparisonProblem` and the models.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ... import progress
from ...errors import ModelError, SuwaveError
from ...ingest.campaign import Trial
from ...kinds.registry import get_kind
from .catalogue import Candidate, candidates_for
from .discovered import discovered_rungs
from ..discover.terms import DiscoveryResult
from .hypothesis import (HypothesisFit, Thresholds, problem_params, effective_sample_size,  # noqa: F401
                         fit_hypothesis)
from .ladder import Ladder, build_ladder
from .report import CandidateResult, DiagnosisReport
from .refits import refit_candidates
from .starts import MULTISTART_NFEV, fit_candidate  # noqa: F401  (MULTISTART_NFEV: part of the API)
from .threads import one_blas_thread
from .verdict import honest_status

__all__ = ["Thresholds", "HypothesisFit", "CandidateResult", "DiagnosisReport", "effective_sample_size",
           "fit_hypothesis", "run_diagnosis", "diagnose"]





# ------------------------------------------------------------------------------------ the engine
def full_free(cand: Candidate, problem: Any) -> list[str]:
    """Every physically free parameter of a candidate's effects in a problem (``vary=True``).

    The screening refit frees only the candidate's strength (one or two parameters, cheap); the
    selected candidate is refined with all of them (e.g. ``wing_aero``: ``A_W`` and also ``L_AC``,
    ``C_m0``). Effect parameters are namespaced ``"<effect>.<name>"``.
    """
    spec = problem_params(problem)
    prefixes = {k.split(".", 1)[0] for k in cand.free if "." in k}
    extra = [k for k, v in spec.items() if v[3] and "." in k and k.split(".", 1)[0] in prefixes]
    return list(dict.fromkeys([k for k in cand.free if k in spec] + extra))


def strength_z(fit: HypothesisFit, cand: Candidate) -> float:
    """Distance of a candidate's strength from its no-effect value, in (n_eff-corrected) stderr.

    ``inf`` when the candidate declares no null (nothing to test, e.g. a frequency).
    """
    z = 0.0 if any(cand.null.get(k) is not None for k in cand.free) else math.inf
    for k in cand.free:
        if k not in fit.values:
            continue
        se = fit.stderr.get(k, float("nan"))
        null = cand.null.get(k, 0.0)
        if null is None:
            continue
        dist = abs(fit.values[k] - null)
        if se and math.isfinite(se) and se > 0:
            z = max(z, dist / se)
    return z


def _score(base: HypothesisFit, fit: HypothesisFit, cand: Candidate, th: Thresholds) -> tuple[
        float, float, float, float, float, bool, list[str]]:
    # both criteria with the candidate's n_eff (its residual is the one that should be white)
    ne = max(fit.n_eff, 1.0)
    dk = fit.k - base.k
    d_bic = ne * math.log(fit.rss / base.rss) + dk * math.log(ne)
    d_aicc = fit.aicc(ne) - base.aicc(ne)
    d_raw = fit.n * math.log(fit.rss / base.rss) + dk * math.log(fit.n)
    gain = (base.rss - fit.rss) / max(fit.n, 1)  # weighted: in noise variances per sample
    z = strength_z(fit, cand)
    reasons = []
    if not d_bic < th.delta_bic:
        reasons.append(f"delta_bic {d_bic:.1f} not below {th.delta_bic:g}")
    if not base.rms > th.baseline_excess:
        reasons.append(f"baseline already at the noise floor (rms/noise {base.rms:.2f})")
    if not gain >= th.min_gain:
        reasons.append(f"error reduction {gain:.3f} noise variances per sample, below {th.min_gain:g}")
    if not z >= th.min_z:
        reasons.append(f"strength only {z:.1f} standard errors from the no-effect value")
    if not fit.success:
        reasons.append(f"fit did not converge: {fit.message}")
    return d_bic, d_aicc, d_raw, z, gain, not reasons, reasons


def refine(base: HypothesisFit, res: CandidateResult, problem: Any, th: Thresholds,
           max_nfev: int = 200) -> CandidateResult:
    """Refit a selected candidate with every physically free parameter (:func:`full_free`).

    Warm start from its screening fit. The refined fit replaces the screening one (parameters,
    stderr, rmse, delta BIC) when it is at least as good and the candidate stays significant;
    otherwise the screening result stands.
    """
    cand = res.candidate
    names = full_free(cand, problem)
    if res.fit is None or set(names) <= set(res.fit.free):
        return res
    free = list(dict.fromkeys(res.fit.free + names))
    try:
        fit = fit_hypothesis(problem, cand.name, start=res.fit.values, free=free, max_nfev=max_nfev, tol=1e-6)
    except SuwaveError:
        return res
    if not fit.rss <= res.fit.rss * (1.0 + 1e-9):
        return res
    d_bic, d_aicc, d_raw, z, gain, sig, why = _score(base, fit, cand, th)
    if res.significant and not sig:
        return res
    return CandidateResult(cand, fit, d_bic, d_aicc, d_raw, z, gain, sig, why,
                           screen_delta_bic=res.screen_delta_bic, screen_rmse=res.screen_rmse,
                           refined=True, free=tuple(names))


def score_test(base: HypothesisFit, problem: Any, cand: Candidate, start: Mapping[str, float]) -> tuple[float, float]:
    """Linearised (score / Lagrange-multiplier) test of a candidate at the baseline optimum.

    The residual at the start point and its derivatives along the candidate's free parameters (one
    forward difference each) are combined with the baseline Jacobian; the least-squares step of the
    linearised problem gives the residual the refit would reach to first order. Costs one or two
    residual evaluations instead of a full fit.

    Returns
    -------
    delta_bic : float
        Linearised delta BIC (n_eff of the linearised residual).
    rms : float
        Linearised weighted residual rms (1.0 = the noise floor).
    """
    spec = problem_params(problem)
    v0 = {k: spec[k][0] for k in spec}
    v0.update({k: float(v) for k, v in start.items() if k in v0})

    def res(v: Mapping[str, float]) -> np.ndarray:
        r = np.asarray(problem.residual(v), float)
        return np.where(np.isfinite(r), r, 0.0)

    moved = any(k in cand.start or cand.null.get(k) is None for k in cand.free)
    r0 = res(v0) if moved else np.where(np.isfinite(base.residual), base.residual, 0.0)
    cols = []
    for k in cand.free:
        if k not in spec:
            continue
        _, lo, hi, _ = spec[k]
        h = 0.05 * max(abs(spec[k][0]), abs(v0[k]), 1e-3)
        if v0[k] + h > hi:
            h = -h
        v = dict(v0)
        v[k] = v0[k] + h
        cols.append((res(v) - r0) / h)
    if not cols:
        return 0.0, base.rms
    J = np.column_stack(([base.jac] if base.jac is not None and base.jac.size else []) + [np.column_stack(cols)])
    step, *_ = np.linalg.lstsq(J, -r0, rcond=None)
    r_lin = r0 + J @ step
    rss = max(float(np.dot(r_lin, r_lin)), 1e-300)
    ne = max(effective_sample_size(r_lin, getattr(problem, "segments", None)), 1.0)
    k = len(cols)
    return ne * math.log(rss / base.rss) + k * math.log(ne), math.sqrt(rss / max(base.n, 1))


def _plan_candidates(build: Callable[[tuple], Any], candidates: Sequence[Candidate], base: HypothesisFit,
                     screen_on: bool, peaks: list[float], results: list[CandidateResult]
                     ) -> list[tuple[Candidate, Any, list[str], dict[str, float], float, float]]:
    """Each candidate's problem, free parameters, start and linearised evidence ``(delta BIC, rmse)``.

    A candidate that cannot be built or screened is appended to ``results`` with its error.
    """
    plans: list[tuple[Candidate, Any, list[str], dict[str, float], float, float]] = []
    for cand in candidates:
        try:
            prob = build(tuple(cand.effects()))
            free = list(dict.fromkeys(base.free + [k for k in cand.free if k in problem_params(prob)]))
            # start at the baseline optimum with the effect switched off (its null), unless the
            # effect declares a start (a null where the gradient vanishes, e.g. a cosine tilt)
            null_start = {k: v for k, v in cand.null.items() if v is not None}
            start = {**base.values, **null_start, **cand.start}
            lin_bic, lin_rmse = score_test(base, prob, cand, start) if screen_on else (-math.inf, math.nan)
            for extra in (cand.multistart_values(peaks) if screen_on else []):
                # a resonance screened at one frequency only says nothing about the others
                lb, lr = score_test(base, prob, cand, {**start, **extra})
                if lb < lin_bic:
                    lin_bic, lin_rmse = lb, lr
        except SuwaveError as exc:
            results.append(CandidateResult(cand, None, float("nan"), float("nan"), float("nan"), 0.0, 0.0,
                                           False, ["could not be built or screened"], error=str(exc)))
            continue
        plans.append((cand, prob, free, start, lin_bic, lin_rmse))
    return plans


def _verdict(base: HypothesisFit, sig: list[CandidateResult], results: list[CandidateResult], th: Thresholds,
             unit: str, noise: float) -> tuple[str | None, str, float, list[str]]:
    """The verdict (the best significant candidate, or None), its words, confidence and the tied candidates.

    The confidence is the BIC weight of the best among the baseline and the significant candidates.
    """
    if sig:
        best = sig[0]
        dbics = np.array([0.0] + [c.delta_bic for c in sig])
        w = np.exp(-0.5 * (dbics - dbics.min()))
        conf = float(w[1] / w.sum())
        verdict: str | None = best.candidate.name
        words = (f"{best.candidate.name}: {best.candidate.description.rstrip('.')}. Adding it lowers the error from "
                 f"{base.rmse:.4g} to {best.fit.rmse:.4g} {unit} (noise floor {noise:.4g}), "
                 f"delta BIC {best.delta_bic:.1f} (n_eff {best.fit.n_eff:.0f}).")
        # observationally (near-)equivalent candidates: e.g. a load-cell lag and a second rotor pole
        # give the same step response; BIC differences of a few percent are numerical, not evidence
        margin = max(th.tie_bic, th.tie_fraction * abs(best.delta_bic))
        tied = [c.candidate.name for c in sig[1:] if c.delta_bic - best.delta_bic < margin]
        if tied:
            words += (f" {', '.join(tied)} explain{'s' if len(tied) == 1 else ''} the data almost as well "
                      f"(delta BIC within {margin:.0f}): these data cannot separate them.")
            conf = min(conf, 1.0 / (1 + len(tied)))
        if best.fit.rms > th.explained_ratio:
            words += (f" The error after it is still {best.fit.rms:.2f}x the noise floor: "
                      f"something else is missing too (see the ladder and the discovered terms).")
    else:
        tied = []
        verdict = None
        if base.rms <= th.baseline_excess:
            words = (f"no missing effect: the baseline error {base.rmse:.4g} {unit} is at the noise floor "
                     f"({base.rms:.2f}x) and no candidate improves it significantly.")
        else:
            words = (f"no catalogue effect explains the residual ({base.rms:.2f}x the noise floor); "
                     "see the discovered terms.")
        best_bic = min((c.delta_bic for c in results if math.isfinite(c.delta_bic)), default=0.0)
        conf = float(1.0 / (1.0 + math.exp(-0.5 * max(best_bic, -50.0) if best_bic < 0 else 0.0) + 1e-12)) \
            if best_bic < 0 else 1.0
        if base.rms <= th.baseline_excess:
            conf = max(conf, 0.9)

    return verdict, words, conf, tied


def _discover(build: Callable[[tuple], Any], base: HypothesisFit, base_problem: Any, ladder: Ladder,
              results: list[CandidateResult], sig: list[CandidateResult],
              discover: Callable[[HypothesisFit, Any], DiscoveryResult | None] | None, th: Thresholds,
              max_nfev: int, unit: str, noise: float, verdict: str | None, words: str, conf: float,
              tied: list[str], workers: int | None = None
              ) -> tuple[DiscoveryResult | None, str | None, str | None, str, float, list[str]]:
    """Discovery when no candidate explains the data: ``(discovery, error, verdict, words, confidence, tied)``.

    A discovered term that alone beats every catalogue explanation replaces the verdict.
    """
    discovery_error: str | None = None
    if verdict is None or (sig and sig[0].fit is not None and sig[0].fit.rms > th.explained_ratio):
        disc = None
        if discover is not None and base.rms > th.baseline_excess:
            try:
                disc, more, sup = discovered_rungs(build, base, base_problem, ladder, results, discover, th,
                                                   max_nfev=max_nfev, unit=unit, workers=workers)
            except (SuwaveError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
                # non-fatal, but visible: the explanation and the JSON's "discovery_error" say why
                discovery_error = f"{type(exc).__name__}: {exc}" if not isinstance(exc, SuwaveError) else str(exc)
                words += f" (discovery failed: {discovery_error})"
            else:
                if sup is not None:
                    # a discovered term alone beats every catalogue explanation: no catalogue effect is missing
                    words = (f"no catalogue effect explains the residual as well as a discovered term: {sup.words} "
                             f"(term {sup.term}, depends on {sup.depends_on}). The best catalogue effect, {verdict}, "
                             f"lowers the error from {base.rmse:.4g} to {sig[0].fit.rmse:.4g} {unit} (noise floor "
                             f"{noise:.4g}).")
                    conf = float(1.0 / (1.0 + math.exp(min(0.5 * sup.delta_bic_alone, 50.0))))
                    verdict, tied = None, []
                elif disc.terms and verdict is None:
                    top = disc.terms[0]
                    words += (f" The residual is best explained by {top.words} (term {top.term}, depends on "
                              f"{top.depends_on}).")
                words += more
    else:
        disc = None
    return disc, discovery_error, verdict, words, conf, tied


@one_blas_thread
def run_diagnosis(build: Callable[[tuple], Any], candidates: Sequence[Candidate], *, model: str,
                  trials: Sequence[str] = (), thresholds: Thresholds | None = None,
                  discover: Callable[[HypothesisFit, Any], DiscoveryResult | None] | None = None,
                  findings: Callable[[HypothesisFit, Any], list[dict[str, Any]]] | None = None,
                  ladder_depth: int = 3, unit: str = "", max_nfev: int = 200, screen: bool | None = None,
                  refit_top: int = 3, analytic: bool = False, workers: int | None = None) -> DiagnosisReport:
    """Diagnose which candidate effect a model is missing.

    Parameters
    ----------
    build : callable
        ``build(effects: tuple) -> problem``; ``build(())`` is the baseline.
    candidates : sequence of Candidate  The hypotheses to test (``catalogue.candidates_for(kind)``).
    model : str  Model kind, for the report.
    discover : callable, optional
        ``discover(fit, problem) -> DiscoveryResult`` at ``fit.values``; run when no significant
        candidate brings the error down to ``explained_ratio`` times the noise floor, on the residual
        of the ladder's best model (the baseline when no effect paid).
    findings : callable, optional
        ``findings(fit, problem) -> list of dict`` of per-phase errors (compare.locate), reported for
        the baseline.
    ladder_depth : int  Maximum number of effects on the ladder.
    screen : bool, optional
        Screen every candidate with the score test (:func:`score_test`, one or two simulations each)
        and refit only the ``refit_top`` most promising ones (default: screen when there are more
        than four candidates).
    refit_top : int
        How many screened candidates with slow (plain-Python, reference-path) dynamics are refitted,
        best linearised delta BIC first; fast candidates (sensor effects, compiled effects, thrust) are
        all refitted when their linearised delta BIC is negative.
    analytic : bool  The base model is closed-form (the kind's ``analytic``): no candidate is slow.
    trials : sequence of str  The trials' names (for the report).
    thresholds : Thresholds, optional  The decision thresholds (default :class:`Thresholds`).
    unit : str  The unit of the residual (the measured channel's).
    max_nfev : int  Most residual evaluations of one candidate's refit.
    workers : int, optional
        Worker processes for the independent refits (``compare.diagnose.pool``; default
        ``$SUWAVE_WORKERS``, else 2); 1 runs everything in this process. The result is the same.

    Returns
    -------
    DiagnosisReport
    """
    th = thresholds or Thresholds()
    t_start = time.perf_counter()
    base_problem = build(())
    progress.status(f"diagnose {model}: fitting the baseline ({len(trials)} trials)")
    base = fit_hypothesis(base_problem, "base", max_nfev=max_nfev)
    results: list[CandidateResult] = []
    problems: dict[str, Any] = {}
    screen_on = len(candidates) > 4 if screen is None else bool(screen)
    # frequency parameters also start at the baseline residual's spectral peaks
    peaks_of = getattr(base_problem, "residual_peaks", None)
    try:
        peaks = list(peaks_of(base.values)) if callable(peaks_of) and any(c.frequency for c in candidates) else []
    except (SuwaveError, ValueError, ArithmeticError):
        peaks = []
    plans = _plan_candidates(build, candidates, base, screen_on, peaks, results)

    def is_slow(cand: Candidate) -> bool:
        return not analytic and any(e.has_dynamics() and getattr(e, "kernel", None) is None
                                    for e in cand.effects() if hasattr(e, "has_dynamics"))

    # fast candidates first (all refitted when promising), then the slow ones, each group by promise
    plans.sort(key=lambda p: (is_slow(p[0]), p[4]))
    refit_candidates(plans, base, th, peaks=peaks, screen_on=screen_on, refit_top=refit_top, is_slow=is_slow,
                     max_nfev=max_nfev, score=_score, model=model, results=results, problems=problems,
                     workers=workers)
    results.sort(key=lambda c: (not c.significant, c.delta_bic if math.isfinite(c.delta_bic) else math.inf))
    if results and results[0].significant and results[0].candidate.name in problems:
        # the selected candidate, refined with all its physically free parameters
        results[0] = refine(base, results[0], problems[results[0].candidate.name], th, max_nfev)
        results.sort(key=lambda c: (not c.significant, c.delta_bic if math.isfinite(c.delta_bic) else math.inf))
    sig = [c for c in results if c.significant]

    # verdict and its confidence (BIC weights among the baseline and the significant candidates)
    noise = float(getattr(base_problem, "noise_rms", None) or base.scale)
    verdict, words, conf, tied = _verdict(base, sig, results, th, unit, noise)

    tried = [c for c in results if c.fit is not None and math.isfinite(c.delta_bic)]
    progress.status(f"diagnose {model}: the ladder")
    ladder = build_ladder(build, base, sig, tried, problems, fit_fn=lambda p, lab, start, free: fit_hypothesis(
        p, lab, start=start, free=free, max_nfev=max_nfev, tol=1e-6), delta_bic=th.ladder_delta_bic,
        min_gain=th.min_gain, depth=ladder_depth, free_of=full_free, strength_z=strength_z, min_z=th.min_z,
        workers=workers)
    disc, discovery_error, verdict, words, conf, tied = _discover(
        build, base, base_problem, ladder, results, sig, discover, th, max_nfev, unit, noise, verdict, words, conf, tied,
        workers)
    found = findings(base, base_problem) if findings is not None else []
    status = honest_status(base=base, base_problem=base_problem, ladder=ladder, significant=sig, results=results,
                           discovery=disc, build=build, findings=findings, th=th)
    if status.status in ("partly_explained", "unexplained"):
        words += f" {status.summary[0].upper()}{status.summary[1:]}"
    return DiagnosisReport(model=model, trials=list(trials), noise_rms=noise, baseline=base, candidates=results,
                           verdict_effect=verdict, explanation=words, confidence=conf, ladder=ladder,
                           discovery=disc, findings=found, seconds=time.perf_counter() - t_start, unit=unit,
                           tied_with=tied, discovery_error=discovery_error, build=build, status=status,
                           noise_floors=dict(getattr(base_problem, "noise_floors", {}) or {}))


@one_blas_thread
def diagnose(trials: Sequence[Trial], model: str = "takeoff", *, effects: Sequence[Any] = (),
             fit: Sequence[str] | None = None, candidates: Sequence[str] | None = None,
             thresholds: Thresholds | None = None, ladder_depth: int = 3,
             workers: int | None = None) -> DiagnosisReport:
    """Diagnose which physical effect ``model`` is missing on ``trials`` (library entry point).

    Parameters
    ----------
    trials : sequence of Trial
        From :func:`suwave_analysis.ingest.campaign.load_trials`.
    model : {"takeoff", "impact", "thrust"}
    effects : sequence
        Effects already in the model (they are part of the baseline and removed from the candidates).
    fit : sequence of str, optional
        Model parameters to free in every hypothesis (beside the nuisance parameters); default
        the kind's ``fitted`` names (:class:`~suwave_analysis.kinds.registry.TrialKind`: those a user fits anyway).
    candidates : sequence of str, optional
        Restrict the candidates to these catalogue names.
    thresholds : Thresholds, optional  The decision thresholds (default :class:`Thresholds`: docs/diagnose.md).
    ladder_depth : int  Most effects added, one by one, on the model ladder.
    workers : int, optional
        Worker processes for the independent refits (default ``$SUWAVE_WORKERS``, else 2; 1: none). The
        result does not depend on it.

    Returns
    -------
    DiagnosisReport
    """
    from ...kinds.clocks import align_trials
    from .adapters import comparison_builder

    trials = align_trials(list(trials))  # companions onto each trial's clock (kept when already aligned)
    if fit is None:
        fit = list(get_kind(model).fitted)
    build, discover_fn, findings_fn, unit, names = comparison_builder(trials, model, effects=effects, fit=fit)
    cands = candidates_for(model, only=candidates, exclude=[getattr(e, "name", str(e)) for e in effects])
    if not cands:
        raise ModelError(f"diagnose: no candidate effects for model {model!r}")
    return run_diagnosis(build, cands, model=model, trials=names, thresholds=thresholds,
                         discover=discover_fn, findings=findings_fn, ladder_depth=ladder_depth, unit=unit,
                         analytic=get_kind(model).analytic, workers=workers)
