"""An honest verdict: how much of the error the best explanation leaves, and where the rest is.

:func:`honest_status` reads a finished diagnosis (the baseline, the significant candidates, the
ladder and the discovered rungs) and says which of four states it is in:

* ``clean``: nothing paid and the baseline error is at most ``Thresholds.unexplained_ratio`` (1.5)
  times the noise floor: no missing effect is claimed;
* ``explained``: a catalogue effect or a discovered term paid and the error after the ladder's best
  model is at most ``Thresholds.partly_ratio`` (1.3) times the noise floor;
* ``partly_explained``: something paid but more than 1.3x the noise floor remains;
* ``unexplained``: nothing paid and the baseline is above 1.5x the noise floor (an "unexplained
  residual" verdict: never silent).

For the last two it also says *where* the remaining error is (trial, phase or window, time range,
channel, ratio to the channel's noise floor, from :func:`~suwave_analysis.compare.locate.locate` on
the residual of the ladder's best model) and what to try next (the next significant candidate or
discovered term not on the ladder).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

from ...errors import SuwaveError

__all__ = ["Status", "STATUSES", "honest_status"]

#: the values of ``status`` in the report
STATUSES = ("explained", "partly_explained", "unexplained", "clean")


@dataclass
class Status:
    """The verdict's status and what remains."""

    status: str
    remaining_over_noise: float
    best_model: str
    where: list[dict[str, Any]] = field(default_factory=list)
    next: str | None = None
    summary: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The status as a JSON-ready dict."""
        return {"status": self.status, "remaining_over_noise": self.remaining_over_noise,
                "best_model": self.best_model, "where": list(self.where), "next": self.next,
                "summary": self.summary}


def _where(findings: Sequence[dict[str, Any]], top: int) -> list[dict[str, Any]]:
    """The ``top`` worst significant findings (phases and windows), worst ratio first."""
    sig = [f for f in findings if f.get("significant") and math.isfinite(f.get("ratio", math.nan))]
    sig.sort(key=lambda f: -f["ratio"])
    return sig[:top]


def _place(f: dict[str, Any]) -> str:
    ph = "window" if f["phase"] == "window" else f"phase '{f['phase']}'"
    return (f"trial {f['trial']}, {ph} {f['t_start_s']:.3f}-{f['t_end_s']:.3f} s, channel {f['channel']} "
            f"({f['ratio']:.2f}x its noise floor)")


def _next_step(ladder: Any, significant: Sequence[Any], discovery: Any, tried: Sequence[Any]) -> str | None:
    on = set(ladder.best.effects)
    for c in significant:
        if c.candidate.name not in on:
            return f"catalogue effect {c.candidate.name} (significant alone, delta BIC {c.delta_bic:.1f})"
    if discovery is not None:
        for t in discovery.terms:
            if f"discovered: {t.term}" not in on:
                return f"discovered term {t.term} ({t.words})"
    for c in tried:
        if c.candidate.name not in on and math.isfinite(c.delta_bic) and c.delta_bic < 0:
            return f"catalogue effect {c.candidate.name} (not significant: delta BIC {c.delta_bic:.1f})"
    return None


def _best_point(base: Any, base_problem: Any, ladder: Any, results: Sequence[Any], discovery: Any,
                build: Callable[[tuple], Any]) -> tuple[Any, Any]:
    """(fit carrying the ladder's best values, its problem); the baseline when nothing paid."""
    best = ladder.best
    if not best.effects:
        return base, base_problem
    effects_of = {c.candidate.name: tuple(c.candidate.effects()) for c in results}
    if discovery is not None:
        effects_of.update({f"discovered: {t.term}": (t.effect,) for t in discovery.terms if t.effect is not None})
    effects = tuple(e for n in best.effects for e in effects_of[n])
    values = {**base.values, **{k: v["value"] for k, v in best.params.items()}}
    return replace(base, label=best.model, values=values), build(effects)


def honest_status(*, base: Any, base_problem: Any, ladder: Any, significant: Sequence[Any],
                  results: Sequence[Any], discovery: Any, build: Callable[[tuple], Any],
                  findings: Callable[[Any, Any], list[dict[str, Any]]] | None, th: Any,
                  top: int = 3) -> Status:
    """The status of a diagnosis (see the module docstring).

    Parameters
    ----------
    base : HypothesisFit
        The baseline fit.
    base_problem : problem
        ``build(())``.
    ladder : Ladder
        The final ladder (catalogue rungs and discovered rungs).
    significant : sequence of CandidateResult
        The significant candidates, best first.
    results : sequence of CandidateResult
        Every candidate (their effects rebuild the ladder's models).
    discovery : DiscoveryResult or None
    build : callable
        ``build(effects) -> problem``.
    findings : callable or None
        ``findings(fit, problem) -> list of dict`` (``compare.locate``) for the residual's location.
    th : Thresholds
        ``partly_ratio`` and ``unexplained_ratio``.
    top : int
        At most this many places are reported.

    Returns
    -------
    Status
    """
    best = ladder.best
    paid = bool(best.effects)
    remaining = float(best.rms_over_noise if paid else base.rms)
    if significant and significant[0].fit is not None and not paid:
        paid, remaining = True, float(significant[0].fit.rms)
    if paid:
        status = "explained" if remaining <= th.partly_ratio else "partly_explained"
    else:
        status = "unexplained" if remaining > th.unexplained_ratio else "clean"
    out = Status(status, remaining, best.model if paid else "base")
    if status in ("explained", "clean"):
        out.summary = (f"{status}: the error after {out.best_model} is {remaining:.2f}x the noise floor")
        return out
    where: list[dict[str, Any]] = []
    if findings is not None:
        try:
            point, problem = _best_point(base, base_problem, ladder, results, discovery, build)
            where = _where(findings(point, problem), top)
        except (SuwaveError, KeyError, ValueError, ArithmeticError):
            where = []
    out.where = where
    out.next = _next_step(ladder, significant, discovery, [c for c in results if c.fit is not None])
    place = "; ".join(_place(f) for f in where) if where else "spread over the trials (no single phase or window stands out)"
    if status == "partly_explained":
        out.summary = (f"partly explained: after {out.best_model} the error is still {remaining:.2f}x the noise floor "
                       f"(above {th.partly_ratio:g}x); it remains in {place}")
    else:
        out.summary = (f"unexplained residual: {remaining:.2f}x the noise floor that no catalogue effect and no "
                       f"discovered term explains; it is largest in {place}")
    out.summary += f". Next to try: {out.next}." if out.next else "."
    return out
