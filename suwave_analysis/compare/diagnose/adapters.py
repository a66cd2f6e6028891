"""Wiring of the diagnosis engine to :class:`~suwave_analysis.compare.problem.ComparisonProblem`.

:func:`comparison_builder` returns ``build(effects) -> problem view`` for the engine
(:func:`~suwave_analysis.compare.diagnose.core.run_diagnosis`), a discovery function and a findings function.

Speed (three takeoff trials x every candidate must fit in 60 s):

* the trials' measurements (data, noise floors, nuisance start values, command-time estimates) are
  built once and *rebound* to each candidate model (a shallow copy with a fresh simulation cache);
* the Jacobian's sparsity is passed to the solver: a nuisance parameter ``"<trial>:<name>"`` moves
  only its trial's rows, so the finite differences of all trials' nuisance parameters are taken in
  one residual evaluation, and simulations are cached on the model values, so a nuisance step never
  re-simulates;
* the candidate refits start from the baseline fit.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ...errors import FitError
from ...ingest.campaign import Trial
from ...kinds.base import rebind
from ...kinds.registry import get_kind, make_model
from ..discover.terms import DiscoveryResult
from ..discover.direct import direct_discovery, residual_peaks
from ..discover.takeoff import takeoff_discovery
from ..locate import locate

__all__ = ["ProblemView", "comparison_builder"]


class ProblemView:
    """What the engine needs from a :class:`ComparisonProblem`: params, residual, segments, sigmas, sparsity."""

    def __init__(self, problem: Any) -> None:
        self.problem = problem
        self.params = problem.params
        self.segments = [slice(a, b) for (_, _, a, b) in problem.layout]
        sig = np.empty(problem.n_residuals)
        units = np.empty(problem.n_residuals, dtype=object)
        by_trial = {m.name: m for m in problem.measurements}
        for trial, ch, a, b in problem.layout:
            sig[a:b] = by_trial[trial].channels[ch].sigma
            units[a:b] = by_trial[trial].channels[ch].unit
        #: the noise floor per channel unit (a takeoff from pose topics has positions [m] and pitch angles
        #: [rad]: one rms over both would mix units), rms of the per-sample sigma
        self.noise_floors = {str(u): float(np.sqrt(np.mean(sig[units == u] ** 2))) for u in dict.fromkeys(units)}
        first = problem.measurements[0].channels if problem.measurements else {}
        self.unit = str(next(iter(first.values())).unit) if first else ""
        #: the noise floor of the reported unit (the first channel's): what ``rmse`` values are in
        self.noise_rms = self.noise_floors.get(self.unit, 1.0) if sig.size else 1.0
        #: per-row sigma of the reported unit's rows (NaN on the others): SI rmse values are over those rows
        self.residual_sigma = np.where(units == self.unit, sig, np.nan)
        self._rows: dict[str, list[tuple[int, int]]] = {}
        for trial, _, a, b in problem.layout:
            self._rows.setdefault(trial, []).append((a, b))

    def residual(self, values: Mapping[str, float]) -> np.ndarray:
        """The problem's weighted residual at ``values`` (model and nuisance values by name)."""
        return self.problem.residual(values)

    def alternative_starts(self) -> dict[str, float]:
        """Data-only second starts of nuisances (:meth:`ComparisonProblem.alternative_starts`)."""
        return self.problem.alternative_starts()

    def residual_peaks(self, values: Mapping[str, float]) -> list[float]:
        """Spectral peaks [Hz] the trials' residuals share (starts for frequency parameters)."""
        series = [(np.asarray(t, float), -np.asarray(r, float), None, sigma)
                  for chans in self.problem.channel_residuals(values).values()
                  for t, r, sigma, _ in chans.values()]
        return residual_peaks(series) if series else []

    def param_rows(self, name: str) -> list[tuple[int, int]] | None:
        """Residual rows a parameter can move (None: all), from the ``"<trial>:<name>"`` convention."""
        from ..problem import NUISANCE_SEP

        trial, sep, _ = name.rpartition(NUISANCE_SEP)
        if sep and trial in self._rows:
            return self._rows[trial]
        return None


def _interior_jacobian(fit: Any, view: ProblemView) -> np.ndarray | None:
    """The fit's Jacobian columns of the parameters strictly inside their bounds.

    A parameter on a bound cannot absorb more of a term in that direction (the residual is not
    orthogonal to its column there), so discovery does not project the library off it.
    """
    jac = getattr(fit, "jac", None)
    if jac is None or not np.size(jac):
        return None
    from .hypothesis import problem_params

    spec = problem_params(view)
    keep = []
    for j, name in enumerate(fit.free):
        _, lo, hi, _ = spec.get(name, (0.0, -np.inf, np.inf, True))
        v = fit.values.get(name, 0.0)
        tol = 1e-6 * (hi - lo) if np.isfinite(hi - lo) else 1e-9 * max(abs(v), 1.0)
        keep.append(lo + tol < v < hi - tol)
    return np.asarray(jac)[:, np.asarray(keep, bool)] if any(keep) else None


def _findings(view: ProblemView, values: Mapping[str, float]) -> list[dict[str, Any]]:
    problem = view.problem
    res = problem.channel_residuals(values)
    phases = problem.phases(values)
    out = []
    by_name = {m.name: m for m in problem.measurements}
    for trial, chans in res.items():
        found = locate(chans, phases.get(trial, []), by_name[trial].window_s, trial=trial)
        out.extend(f.to_dict() for f in found if f.phase != "window" or f.significant)
    return out


def comparison_builder(trials: Sequence[Trial], kind: str, *, effects: Sequence[Any] = (),
                       fit: Sequence[str] | None = None):
    """``(build, discover, findings, unit, trial names)`` for :func:`run_diagnosis` on real trials.

    Parameters
    ----------
    trials : sequence of Trial
    kind : {"takeoff", "impact", "thrust"}
    effects : sequence
        Effects (instances, classes or catalogue names) already in the model.
    fit : sequence of str, optional
        Model parameters freed in every hypothesis.
    """
    from ..problem import ComparisonProblem

    model = make_model(kind, effects)
    fit = list(fit or [])
    base = ComparisonProblem(trials, model, fit)
    base_view = ProblemView(base)
    unit = next(iter(base.measurements[0].channels.values())).unit if base.measurements else ""

    def build(extra: tuple) -> ProblemView:
        if not extra:
            return base_view
        m = model
        for e in extra:
            m = m + e
        names = list(fit)
        for e in extra:
            names += [k for k, p in e.params().items() if p.vary]
        meas = rebind(base.measurements, m)
        if meas is None:
            return ProblemView(ComparisonProblem(trials, m, names))
        return ProblemView(ComparisonProblem(trials, m, names, measurements=meas))

    def discover(base_fit: Any, view: ProblemView) -> DiscoveryResult | None:
        if get_kind(kind).measures_force:
            return direct_discovery(kind, view, base_fit.values, _interior_jacobian(base_fit, view))
        return takeoff_discovery(view, base_fit.values, view.problem.model, jac=_interior_jacobian(base_fit, view))

    def findings(base_fit: Any, view: ProblemView) -> list[dict[str, Any]]:
        try:
            return _findings(view, base_fit.values)
        except (FitError, KeyError, ValueError):
            return []

    return build, discover, findings, unit, [m.name for m in base.measurements]
