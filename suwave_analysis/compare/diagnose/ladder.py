"""The ladder: base, base + best effect, base + two best, ... until adding more no longer pays.

Greedy forward selection over the significant candidates of a diagnosis: at each rung every remaining
candidate is added to the current model and refitted (warm start from the current rung); the one that
lowers the (effective-sample-size) BIC most is kept if it pays at least ``delta_bic``, reduces the
residual mean square by at least ``min_gain`` noise variances per sample and its strength is at least
``min_z`` standard errors from zero (the candidates' significance rule; the added effect is refitted
with all its physically free parameters); then every earlier effect is
tried out again and dropped when the model without it costs less than ``|delta_bic|`` (stepwise
selection: a first choice among nearly collinear effects is corrected once the second effect is in).
It stops at ``depth`` effects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from ...errors import SuwaveError
from .pool import pool_map

__all__ = ["LadderStep", "Ladder", "build_ladder"]


@dataclass
class LadderStep:
    """One rung: the effects in the model, its error and criteria, and the fitted parameters."""

    effects: tuple[str, ...]
    rmse: float
    rms_over_noise: float
    bic: float
    aicc: float
    delta_bic: float
    n_eff: float
    params: dict[str, dict[str, float]]
    #: every parameter value of the rung's fit and the effect objects it adds (None: not rebuildable, e.g. a
    #: discovered term); not serialised, kept for figures of the fitted rungs (:meth:`DiagnosisReport.predict`)
    values: dict[str, float] = field(default_factory=dict, repr=False, compare=False)
    effect_objs: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def model(self) -> str:
        """The rung's model in words: ``base + effect + ...``."""
        return "base" + "".join(f" + {e}" for e in self.effects)

    def to_dict(self) -> dict[str, Any]:
        """The rung as a JSON-ready dict (model, effects, errors, criteria, parameters)."""
        return {"model": self.model, "effects": list(self.effects), "rmse": self.rmse,
                "rms_over_noise": self.rms_over_noise, "bic": self.bic, "aicc": self.aicc,
                "delta_bic": self.delta_bic, "n_eff": self.n_eff, "params": self.params}


@dataclass
class Ladder:
    """The rungs, best model last; ``stopped`` says why it stopped."""

    steps: list[LadderStep] = field(default_factory=list)
    stopped: str = ""

    def to_list(self) -> list[dict[str, Any]]:
        """Every rung as a JSON-ready dict, base first."""
        return [s.to_dict() for s in self.steps]

    @property
    def best(self) -> LadderStep:
        """The last rung: the best model the ladder reached."""
        return self.steps[-1]


def _steps(rungs: list[tuple[tuple[str, ...], Any, list[str], tuple]]) -> list[LadderStep]:
    """Rungs -> steps, every BIC with the n_eff of the last (most complete) rung, so they compare."""
    ne = max(rungs[-1][1].n_eff, 1.0)
    out: list[LadderStep] = []
    for effects, fit, names, objs in rungs:
        bic = ne * math.log(fit.rss / fit.n) + fit.k * math.log(ne)
        k = fit.k
        aicc = ne * math.log(fit.rss / fit.n) + 2 * k + (2 * k * (k + 1) / (ne - k - 1) if ne - k - 1 > 0 else math.inf)
        params = {n: {"value": fit.values[n], "stderr": fit.stderr.get(n, float("nan"))} for n in names
                  if n in fit.values}
        out.append(LadderStep(effects, fit.rmse, fit.rms, bic, aicc, bic - out[-1].bic if out else 0.0,
                              fit.n_eff, params, dict(fit.values), objs))
    return out


def _rung_fits(build: Callable[[tuple], Any], pool: Sequence[Any], chosen: Sequence[Any], current: Any,
               fit_fn: Callable[..., Any], free_of: Callable[[Any, Any], Sequence[str]] | None,
               workers: int | None) -> list[tuple[Any, Any]]:
    """``(candidate, fit)`` of each candidate of ``pool`` added to the rung ``chosen``, in order; the fits run
    on the fit pool (``compare.diagnose.pool``); a candidate that cannot be built or fitted is left out."""
    tasks, cands = [], []
    for cand in pool:
        effects = tuple(e for c in list(chosen) + [cand] for e in c.candidate.effects())
        try:
            prob = build(effects)
            extra = free_of(cand.candidate, prob) if free_of is not None else cand.candidate.free
        except SuwaveError:
            continue
        free = list(dict.fromkeys(current.free + list(extra)))
        start = {**current.values, **cand.candidate.start, **{k: cand.fit.values[k] for k in
                                                                cand.candidate.free if k in cand.fit.values}}
        label = "+".join(c.candidate.name for c in list(chosen) + [cand])
        tasks.append(lambda prob=prob, label=label, start=start, free=free: fit_fn(prob, label, start, free))
        cands.append(cand)
    out = []
    for cand, (ok, value) in zip(cands, pool_map(tasks, workers)):
        if ok:
            out.append((cand, value))
        elif not isinstance(value, SuwaveError):
            raise value
    return out


def build_ladder(build: Callable[[tuple], Any], base: Any, significant: Sequence[Any], tried: Sequence[Any],
                 problems: dict[str, Any],
                 *, fit_fn: Callable[..., Any], delta_bic: float = -10.0, min_gain: float = 0.05,
                 depth: int = 3, width: int = 4, free_of: Callable[[Any, Any], Sequence[str]] | None = None,
                 strength_z: Callable[[Any, Any], float] | None = None, min_z: float = 3.0,
                 workers: int | None = None) -> Ladder:
    """Greedy forward selection over significant candidates (see the module docstring).

    Parameters
    ----------
    build : callable
        ``build(effects) -> problem``.
    base : HypothesisFit
        The baseline fit.
    significant : sequence of CandidateResult
        Best first; ``significant[0].fit`` is reused as the first rung.
    tried : sequence of CandidateResult
        Every fitted candidate, best first: the pool of later rungs (an effect masked by a larger one
        is not significant on its own, yet may pay once the larger one is in).
    fit_fn : callable
        ``fit_fn(problem, label, start, free) -> HypothesisFit``.
    width : int
        At most this many candidates are tried at each rung.
    free_of : callable, optional
        ``free_of(candidate, problem) -> names``: every physically free parameter of the candidate's
        effects (a rung refines the added effect with all of them); default ``candidate.free``.
    strength_z : callable, optional
        ``strength_z(fit, candidate) -> z``: the added effect's strength in standard errors from its
        no-effect value; a rung pays only when ``z >= min_z`` (the candidates' significance rule).
    problems : dict of str to problem
        The candidates' comparison problems, by effect name (reused for the refits).
    delta_bic : float
        A rung is kept when it lowers the BIC by at least ``|delta_bic|``.
    min_gain : float
        ... and the residual mean square by at least this many noise variances per sample.
    depth : int
        Most rungs above the base.
    min_z : float
        ... and its strength is at least this many standard errors from zero.
    workers : int, optional
        Worker processes for a rung's independent fits (``compare.diagnose.pool``; 1: in this process).

    Returns
    -------
    Ladder
        The rungs, base first; the last is the best model reached.
    """
    ladder = Ladder()
    rungs: list[tuple[tuple[str, ...], Any, list[str], tuple]] = [((), base, list(base.free), ())]
    if not significant:
        ladder.steps = _steps(rungs)
        ladder.stopped = "no significant candidate"
        return ladder
    first = significant[0]
    chosen = [first]
    current = first.fit
    rungs.append(((first.candidate.name,), current, list(current.free), tuple(first.candidate.effects())))
    pool = [c for c in tried if c is not first][:width]
    while len(chosen) < depth and pool:
        if current.rms ** 2 - 1.0 < min_gain and current.n_eff >= 0.5 * current.n:
            # a white residual whose excess over the noise floor is smaller than any step may gain
            ladder.stopped = "the error is at the noise floor"
            break
        best = None
        for cand, fit in _rung_fits(build, pool, chosen, current, fit_fn, free_of, workers):
            ne = fit.n_eff
            d = ne * math.log(fit.rss / current.rss) + (fit.k - current.k) * math.log(ne)
            gain = (current.rss - fit.rss) / max(fit.n, 1)
            z = strength_z(fit, cand.candidate) if strength_z is not None else math.inf
            if d < delta_bic and gain >= min_gain and z >= min_z and (best is None or d < best[0]):
                best = (d, cand, fit)
        if best is None:
            ladder.stopped = "adding another effect no longer pays"
            break
        _, cand, fit = best
        chosen.append(cand)
        pool.remove(cand)
        current = fit
        # stepwise: an earlier effect that the new one makes redundant is dropped again
        for old in list(chosen[:-1]):
            rest = [c for c in chosen if c is not old]
            try:
                prob = build(tuple(e for c in rest for e in c.candidate.effects()))
                # the reduced problem has no parameters of ``old``: the fit drops them from ``free``
                free = [k for k in current.free if not any(k.startswith(p.split(".", 1)[0] + ".")
                                                           for p in old.candidate.free if "." in p)
                        and k not in old.candidate.free]
                reduced = fit_fn(prob, "+".join(c.candidate.name for c in rest), current.values, free)
            except SuwaveError:
                continue
            ne = current.n_eff
            cost = ne * math.log(reduced.rss / current.rss) - (current.k - reduced.k) * math.log(ne)
            if cost < -delta_bic:
                chosen.remove(old)
                current = reduced
        names = list(current.free)
        rungs.append((tuple(c.candidate.name for c in chosen), current, names,
                      tuple(e for c in chosen for e in c.candidate.effects())))
    ladder.steps = _steps(rungs)
    if not ladder.stopped:
        ladder.stopped = "depth reached" if len(chosen) >= depth else "no candidate left"
    return ladder
