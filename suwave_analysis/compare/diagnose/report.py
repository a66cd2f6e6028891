"""The results of a diagnosis: each candidate refitted (:class:`CandidateResult`) and the whole report
(:class:`DiagnosisReport`, whose ``to_dict()`` is the ``suwave diagnose --json`` contract of docs/diagnose.md,
with the typed ``records`` of :mod:`~suwave_analysis.models.results`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ...models.params import Parameters
from ...models.results import error_entry, param_block, parameter_entry, with_schema
from ..discover.terms import DiscoveryResult
from .catalogue import Candidate
from .hypothesis import HypothesisFit
from .ladder import Ladder
from .verdict import Status

__all__ = ["CandidateResult", "DiagnosisReport"]


@dataclass
class CandidateResult:
    """One candidate effect refitted: its error, information criteria, parameters and significance."""

    candidate: Candidate
    fit: HypothesisFit | None
    delta_bic: float
    delta_aicc: float
    delta_bic_raw: float
    z: float
    gain: float
    significant: bool
    reasons: list[str]
    error: str | None = None
    screen_delta_bic: float = float("nan")
    screen_rmse: float = float("nan")
    refined: bool = False          #: refitted with every physically free parameter of its effects
    free: tuple[str, ...] = ()     #: the effect parameters of ``fit`` (default: the candidate's screening ones)

    @property
    def refitted(self) -> bool:
        """Whether the candidate was refitted (it has a fit)."""
        return self.fit is not None

    def typed_params(self) -> Parameters:
        """The refitted effect parameters (of :attr:`free`, default the candidate's), typed."""
        if self.fit is None:
            return Parameters()
        typed = self.fit.params
        return Parameters(typed[k] for k in (self.free or self.candidate.free) if k in typed)

    def to_dict(self) -> dict[str, Any]:
        """This candidate in the ``suwave diagnose --json`` document (docs/diagnose.md)."""
        c = self.candidate
        params = {k: {**param_block(p), "null": c.null.get(k)} for k, p in self.typed_params().items()}
        return {"effect": c.name, "description": c.description, "kind": c.category,
                "rmse": self.fit.rmse if self.fit else None,
                "rms_over_noise": self.fit.rms if self.fit else None,
                "delta_bic": self.delta_bic, "delta_aicc": self.delta_aicc, "delta_bic_raw": self.delta_bic_raw,
                "n_eff": self.fit.n_eff if self.fit else None, "z": self.z, "gain": self.gain,
                "params": params, "significant": self.significant, "reasons": self.reasons,
                "error": self.error, "seconds": self.fit.seconds if self.fit else None,
                "refitted": self.refitted, "refined": self.refined, "screen_delta_bic": self.screen_delta_bic,
                "screen_rmse": self.screen_rmse}


@dataclass
class DiagnosisReport:
    """Everything ``suwave diagnose`` reports; ``to_dict()`` is the ``--json`` contract of issue 6."""

    model: str
    trials: list[str]
    noise_rms: float
    baseline: HypothesisFit
    candidates: list[CandidateResult]
    verdict_effect: str | None
    explanation: str
    confidence: float
    ladder: Ladder
    discovery: DiscoveryResult | None = None
    findings: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0
    unit: str = ""
    failures: list[dict[str, str]] = field(default_factory=list)
    tied_with: list[str] = field(default_factory=list)
    discovery_error: str | None = None
    status: Status | None = None
    noise_floors: dict[str, float] = field(default_factory=dict)  #: the noise floor per unit
    #: ``build(effects) -> problem view`` of the engine (not serialised): :meth:`predict` redraws a rung
    build: Any = field(default=None, repr=False, compare=False)

    @property
    def missing_effect(self) -> str | None:
        """The verdict: the catalogue effect the model misses, or None."""
        return self.verdict_effect

    def predict(self, rung: int) -> dict[str, dict[str, tuple]] | None:
        """``{trial: {channel: (t_s, predicted, measured)}}`` of rung ``rung``; None if it cannot be rebuilt."""
        step = self.ladder.steps[rung]
        if self.build is None or step.effect_objs is None or not step.values:
            return None
        problem = getattr(self.build(step.effect_objs), "problem", None)
        return None if problem is None or not hasattr(problem, "predict") else problem.predict(step.values)

    def channel_noise_floors(self) -> dict[str, dict[str, float]]:
        """``{trial: {channel: sigma}}``: each measured channel's noise floor (SI), empty without the engine."""
        problem = getattr(self.build(()), "problem", None) if self.build is not None else None
        return {m.name: {c: float(ch.sigma) for c, ch in m.channels.items()}
                for m in getattr(problem, "measurements", [])}

    def entries(self) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """The ``parameters`` and ``errors`` records (:mod:`~suwave_analysis.models.results`): the baseline
        refit's free parameters (scope ``baseline``) and each refitted candidate's (scope: the effect), with
        their RMSE in :attr:`unit`."""
        b = self.baseline
        params = [parameter_entry(p, scope="baseline", path=f"baseline.params.{k}") for k, p in b.params.items()]
        errors = [error_entry("rmse", b.rmse, self.unit, scope="baseline", path="baseline.rmse")]
        for c in self.candidates:
            if c.fit is None:
                continue
            at = f"candidates.[{c.candidate.name}]"
            params += [parameter_entry(p, scope=c.candidate.name, path=f"{at}.params.{k}")
                       for k, p in c.typed_params().items()]
            errors.append(error_entry("rmse", c.fit.rmse, self.unit, scope=c.candidate.name, path=f"{at}.rmse"))
        return params, errors

    def to_dict(self) -> dict[str, Any]:
        """The ``suwave diagnose --json`` document (docs/diagnose.md), with the typed ``records``."""
        b = self.baseline
        typed = b.params
        return with_schema({
            "model": self.model,
            "trials": list(self.trials),
            "unit": self.unit,
            "noise_rms": self.noise_rms,
            "noise_floors": dict(self.noise_floors),
            "status": self.status.status if self.status else None,
            "remaining_over_noise": self.status.remaining_over_noise if self.status else None,
            "baseline": {"rmse": b.rmse, "rms_over_noise": b.rms, "bic": b.bic(), "aicc": b.aicc(),
                         "n": b.n, "n_eff": b.n_eff,
                         "params": {k: param_block(typed[k]) for k in b.free}},
            "candidates": [c.to_dict() for c in self.candidates],
            "discovered": self.discovery.to_list() if self.discovery else [],
            "discovery_error": self.discovery_error,
            "verdict": {"missing_effect": self.verdict_effect, "explanation": self.explanation,
                        "confidence": self.confidence, "tied_with": list(self.tied_with),
                        **(self.status.to_dict() if self.status else {})},
            "ladder": self.ladder.to_list(),
            "findings": list(self.findings),
            "failures": list(self.failures),
            "seconds": self.seconds,
        }, *self.entries())
