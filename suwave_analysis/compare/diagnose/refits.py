"""The candidates' refits of a diagnosis, in order of promise, on the fit pool (``compare.diagnose.pool``).

:func:`refit_candidates` is the loop of :func:`~suwave_analysis.compare.diagnose.core.run_diagnosis` that
decides which screened candidates are refitted (docs/diagnose.md, "Speed") and refits them. The
decisions are taken in order, as before: a candidate is skipped when the score test says it cannot pay,
when enough slow candidates were refitted already, or when an earlier refit explains the data to the
noise floor and its linearised evidence is small. The refits themselves are independent, so the ones
the screen alone lets through are started ahead on the pool; a refit that a later decision skips is
dropped (or its result ignored), and a refit that was not started ahead runs when it is reached. The
results are therefore the same as one refit after the other.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from ... import progress
from ...errors import SuwaveError
from .catalogue import Candidate
from .hypothesis import HypothesisFit, Thresholds
from .pool import FitPool
from .report import CandidateResult
from .starts import fit_candidate

__all__ = ["refit_candidates"]

Plan = tuple  # (candidate, problem, free, start, linearised delta BIC, linearised rms)


def refit_candidates(plans: Sequence[Plan], base: HypothesisFit, th: Thresholds, *, peaks: Sequence[float],
                     screen_on: bool, refit_top: int, is_slow: Callable[[Candidate], bool], max_nfev: int,
                     score: Callable[..., tuple], model: str, results: list[CandidateResult],
                     problems: dict[str, Any], workers: int | None = None) -> None:
    """Refit the planned candidates (sorted: fast first, each group by promise) that the rules let through.

    Parameters
    ----------
    plans : sequence of tuple
        ``(candidate, problem, free, start, linearised delta BIC, linearised rms)`` per candidate, in the
        order of the decisions.
    base : HypothesisFit
        The baseline fit.
    th : Thresholds
        The decision thresholds.
    peaks : sequence of float
        Spectral peaks of the baseline residual [Hz] (starts of frequency parameters).
    screen_on : bool
        The score test's screen is on (more than four candidates).
    refit_top : int
        How many slow candidates are refitted at most.
    is_slow : callable
        ``is_slow(candidate)``: its dynamics run on the plain-Python reference path.
    max_nfev : int
        Most residual evaluations of one refit.
    score : callable
        ``score(base, fit, cand, th)``: the significance rule (``core._score``).
    model : str
        The model kind (progress messages).
    results : list of CandidateResult
        Receives one result per candidate (screened-out ones without a fit).
    problems : dict
        Receives the problem of every refitted candidate, by name.
    workers : int, optional
        Worker processes (``compare.diagnose.pool``; 1: in this process); the results do not depend on it.
    """
    slow_of = [is_slow(p[0]) for p in plans]

    def task(i: int) -> Callable[[], HypothesisFit]:
        cand, prob, free, start, _, _ = plans[i]
        return lambda: fit_candidate(prob, cand, start, free, base, th, peaks, slow_of[i], max_nfev)

    ahead = _let_through(plans, slow_of, screen_on, refit_top)
    with FitPool([task(i) for i in ahead], workers) as pool:
        slot = {i: k for k, i in enumerate(ahead)}
        best_done: CandidateResult | None = None
        slow_done = 0
        for i, (cand, prob, free, start, lin_bic, lin_rmse) in enumerate(plans):
            progress.status(f"diagnose {model}: candidate {cand.name}")
            slow = slow_of[i]
            # refit in order of promise; once a refitted candidate explains the data to the noise floor,
            # a costly candidate (slow dynamics, or a multi-start resonance) whose linearised evidence is
            # under a tenth of it is not refitted
            explained = ((slow or bool(cand.multistart)) and best_done is not None and best_done.fit.rms <= 1.01
                         and best_done.fit.n_eff >= 0.8 * best_done.fit.n and lin_bic > best_done.delta_bic / 10.0)
            if screen_on and ((slow and slow_done >= refit_top) or not lin_bic < 0.0 or explained):
                if i in slot:
                    pool.cancel(slot[i])
                why = (f"screened out by the score test (linearised delta BIC {lin_bic:.1f}"
                       + (f"; {best_done.candidate.name} already explains the data)" if explained else ")"))
                results.append(CandidateResult(cand, None, lin_bic, float("nan"), float("nan"), 0.0, 0.0, False,
                                               [why], screen_delta_bic=lin_bic, screen_rmse=lin_rmse * base.scale))
                continue
            slow_done += int(slow)
            try:
                fit = pool.result(slot[i]) if i in slot else task(i)()
            except SuwaveError as exc:
                results.append(CandidateResult(cand, None, float("nan"), float("nan"), float("nan"), 0.0, 0.0,
                                               False, ["could not be fitted"], error=str(exc)))
                continue
            problems[cand.name] = prob
            d_bic, d_aicc, d_raw, z, gain, sig, why = score(base, fit, cand, th)
            done = CandidateResult(cand, fit, d_bic, d_aicc, d_raw, z, gain, sig, why,
                                   screen_delta_bic=lin_bic, screen_rmse=lin_rmse * base.scale)
            results.append(done)
            if sig and (best_done is None or d_bic < best_done.delta_bic):
                best_done = done


def _let_through(plans: Sequence[Plan], slow_of: Sequence[bool], screen_on: bool, refit_top: int) -> list[int]:
    """The candidates the screen alone lets through (the "explained" rule aside), in order: refitted ahead."""
    out, slow_seen = [], 0
    for i, p in enumerate(plans):
        if screen_on and ((slow_of[i] and slow_seen >= refit_top) or not p[4] < 0.0):
            continue
        slow_seen += int(slow_of[i])
        out.append(i)
    return out
