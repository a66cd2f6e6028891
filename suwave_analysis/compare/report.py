"""``compare()``: the comparison report of a model (plus effects) against trials.

For every trial and channel: RMSE, fit % (MATLAB ``compare`` NRMSE), the noise floor and their ratio;
event errors (takeoff latch time and angle, impact peak deceleration, its time, maximum depth, point C,
thrust T_ss and rise time); the nuisance estimates; findings per physical phase and per rolling window
(:mod:`.locate`); residual tests (:mod:`.residuals`: Ljung–Box, cross-correlation with the model's
inputs and states, spectral peaks). With effects, the report also carries the same metrics for the base
model (``before``) so the error before and after adding them can be read side by side.

>>> # rep = compare(load_trials(["campaign/"]), model="takeoff", effects=["wing_aero"])
>>> # rep.to_dict()["trials"][0]["channels"]["B1.x"]["rmse"]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import progress
from ..errors import FitError, ParameterError
from ..models.results import block_entry, error_entry, with_schema
from ..data import sampling_rate
from .locate import Finding, phase_findings, window_findings
from .metrics import fit_percent, rmse
from ..kinds.base import Phase, build_measurements, model_kind
from ..kinds.registry import make_model
from .problem import ComparisonProblem, load_trials_for
from .residuals import cross_correlation, ljung_box, spectral_peaks

__all__ = ["ChannelMetrics", "TrialComparison", "ComparisonReport", "compare", "analyse"]


@dataclass(frozen=True)
class ChannelMetrics:
    """Error of one channel over the comparison window."""

    channel: str
    unit: str
    n: int
    rmse: float
    fit_percent: float
    noise_floor: float

    @property
    def ratio(self) -> float:
        """RMSE over the noise floor (≈ 1 when the model explains everything but the noise)."""
        return self.rmse / self.noise_floor if self.noise_floor > 0 else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """The channel's metrics as a JSON-ready dict."""
        return {"unit": self.unit, "n": self.n, "rmse": self.rmse, "fit_percent": self.fit_percent,
                "noise_floor": self.noise_floor, "ratio": self.ratio}


@dataclass(frozen=True)
class TrialComparison:
    """Everything the report says about one trial."""

    name: str
    path: str
    window: tuple[float, float]
    channels: dict[str, ChannelMetrics]
    events: list[dict[str, Any]]
    nuisance: dict[str, dict[str, Any]]
    phases: list[Phase]
    findings: list[Finding]
    residual_tests: dict[str, dict[str, Any]]
    weighted_rmse: float
    t_ref_s: float = 0.0
    model: str = ""
    model_values: dict[str, dict[str, Any]] = field(default_factory=dict)
    clocks: dict[str, dict[str, Any]] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)  #: the measurement's own facts (impact: ``v0_source``)

    @property
    def significant(self) -> list[Finding]:
        """The findings whose error is significantly above the noise floor."""
        return [f for f in self.findings if f.significant]

    def to_dict(self) -> dict[str, Any]:
        """The trial's comparison as a JSON-ready dict."""
        return {"name": self.name, "path": self.path, "t_ref_s": self.t_ref_s, "model": self.model,
                "model_values": self.model_values,
                "window": {"t_start_s": self.window[0], "t_end_s": self.window[1]},
                "weighted_rmse": self.weighted_rmse,
                "channels": {k: v.to_dict() for k, v in self.channels.items()},
                "events": self.events, "nuisance": self.nuisance,
                "phases": [p.to_dict() for p in self.phases],
                "findings": [f.to_dict() for f in self.findings],
                "residual_tests": self.residual_tests, "clocks": self.clocks, **self.info}


@dataclass
class ComparisonReport:
    """The result of :func:`compare` (``to_dict()`` is the ``suwave compare --json`` document).

    Attributes
    ----------
    model : str
        The model, as ``repr`` shows it (``"TakeoffModel() + wing_aero"``).
    kind : str
    effects : list of str
    fit : list of str
        Fitted model parameters (shared by all trials).
    parameters : dict
        Fitted model parameters: ``{name: {"value", "stderr", "ci95", "unit"}}``.
    fit_summary : dict
        ``rss, n, k, weighted_rmse, aic, bic, success, message`` of the noise-weighted fit.
    trials : list of TrialComparison
    before : ComparisonReport or None
        The base model's report when effects were added.
    problem : ComparisonProblem
        The fitted problem (not serialised), for figures and further analysis.
    failures : list of dict
        ``{"file", "error"}`` of every trial that could not be compared (unreadable file, bad sidecar,
        no entry speed, ...); the other trials are in :attr:`trials`.
    """

    model: str
    kind: str
    effects: list[str]
    fit: list[str]
    parameters: dict[str, dict[str, Any]]
    fit_summary: dict[str, Any]
    trials: list[TrialComparison]
    before: "ComparisonReport | None" = None
    problem: Any = field(default=None, repr=False)
    failures: list[dict[str, str]] = field(default_factory=list)

    def trial(self, name: str) -> TrialComparison:
        """The trial named ``name``."""
        for t in self.trials:
            if t.name == name:
                return t
        raise KeyError(f"no trial {name!r}; expected one of {', '.join(t.name for t in self.trials)}")

    def series(self, trial: str) -> dict[str, pd.DataFrame]:
        """``{channel: DataFrame}`` over the trial's samples (index ``t_s``, file clock): ``measured``,
        ``predicted``, ``residual`` (predicted − measured, NaN in gaps), ``in_window`` and, with effects,
        ``predicted_before`` (the base model's prediction)."""
        if self.problem is None:
            raise FitError("this report has no problem attached; series need the fitted problem")
        pred = self.problem.predict()[trial]
        m = next(mm for mm in self.problem.measurements if mm.name == trial)
        before = None
        if self.before is not None and self.before.problem is not None:
            before = self.before.problem.predict().get(trial)
        out = {}
        for c, (t, p, y) in pred.items():
            df = pd.DataFrame({"measured": y, "predicted": p, "residual": p - y, "in_window": m.in_window},
                              index=pd.Index(t, name="t_s"))
            if before is not None and c in before:  # its window may differ: align on the shared samples
                tb, pb, _ = before[c]
                df["predicted_before"] = pd.Series(np.asarray(pb), index=np.asarray(tb)).reindex(t).to_numpy()
            out[c] = df
        return out

    def findings(self, significant_only: bool = True) -> list[Finding]:
        """Every trial's findings (only the significant ones unless ``significant_only`` is false)."""
        return [f for t in self.trials for f in t.findings if f.significant or not significant_only]

    def to_pandas(self) -> pd.DataFrame:
        """One row per trial and channel: rmse, fit %, noise floor, ratio (and the ``before`` values)."""
        rows = []
        prev = {(t.name, c): m for t in (self.before.trials if self.before else []) for c, m in t.channels.items()}
        for t in self.trials:
            for c, m in t.channels.items():
                row = {"trial": t.name, "channel": c, "unit": m.unit, "n": m.n, "rmse": m.rmse,
                       "fit_percent": m.fit_percent, "noise_floor": m.noise_floor, "ratio": m.ratio}
                if (t.name, c) in prev:
                    row.update(rmse_before=prev[(t.name, c)].rmse, fit_percent_before=prev[(t.name, c)].fit_percent)
                rows.append(row)
        return pd.DataFrame(rows).set_index(["trial", "channel"]) if rows else pd.DataFrame()

    @property
    def flags(self) -> list[str]:
        """Fitted model parameters that ended on a bound: not estimates (see :mod:`..fit.flags`; exit 1)."""
        from ..fit.flags import bound_flags

        res = getattr(self.problem, "result_", None)
        params = getattr(self.problem, "params", {})
        bounds = {n: (params[n].lower, params[n].upper) for n in self.fit if n in params}
        return bound_flags(res, self.fit, who="compare fit", bounds=bounds)

    def summary(self) -> dict[str, Any]:
        """Counts of trials, channels and significant findings, the worst finding and the weighted RMSE."""
        sig = self.findings()
        worst = max(sig, key=lambda f: f.ratio, default=None)
        return {"n_trials": len(self.trials), "n_channels": sum(len(t.channels) for t in self.trials),
                "n_significant_findings": len(sig), "worst_finding": worst.to_dict() if worst else None,
                "weighted_rmse": self.fit_summary.get("weighted_rmse")}

    def entries(self) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """The ``parameters`` and ``errors`` records (:mod:`~suwave_analysis.models.results`): the shared
        fitted parameters (scope ``shared``), each trial's nuisance parameters and own model values (scope:
        the trial), and each trial's per-channel RMSE and fit % and weighted RMSE."""
        params = [block_entry(n, b, scope="shared", path=f"parameters.{n}", source="compare fit")
                  for n, b in self.parameters.items()]
        errors = []
        for t in self.trials:
            at = f"trials.[{t.name}]"
            params += [block_entry(n, b, scope=t.name, path=f"{at}.nuisance.{n}", trial=t.name, file=t.path)
                       for n, b in t.nuisance.items()]
            params += [block_entry(n, b, scope=t.name, path=f"{at}.model_values.{n}", trial=t.name, file=t.path,
                                   source="trial (sidecar or vehicle)") for n, b in t.model_values.items()]
            params += [block_entry("clock_offset", b, scope=t.name, path=f"{at}.clocks.[{n}]", trial=t.name,
                                   file=t.path) for n, b in t.clocks.items()]
            params += [block_entry("clock_offset_refined", b["refined"], scope=t.name,
                                   path=f"{at}.clocks.[{n}].refined", trial=t.name, file=t.path)
                       for n, b in t.clocks.items() if b.get("refined")]
            for c, m in t.channels.items():
                errors += [error_entry("rmse", m.rmse, m.unit, scope=t.name, path=f"{at}.channels.{c}.rmse",
                                       trial=t.name, file=t.path, channel=c),
                           error_entry("fit_percent", m.fit_percent, "%", scope=t.name,
                                       path=f"{at}.channels.{c}.fit_percent", trial=t.name, file=t.path, channel=c)]
            errors.append(error_entry("weighted_rmse", t.weighted_rmse, "1", scope=t.name,
                                      path=f"{at}.weighted_rmse", trial=t.name, file=t.path))
        return params, errors

    def to_dict(self, include_before: bool = True) -> dict[str, Any]:
        """The ``suwave compare --json`` document (with the typed ``records``)."""
        out: dict[str, Any] = {"model": self.model, "kind": self.kind, "effects": list(self.effects),
                               "fit": list(self.fit), "parameters": self.parameters,
                               "fit_summary": self.fit_summary, "summary": self.summary(),
                               "trials": [t.to_dict() for t in self.trials],
                               "failures": [dict(f) for f in self.failures], "flags": self.flags}
        if include_before:
            out["before"] = None if self.before is None else self.before._short()
        return with_schema(out, *self.entries())

    def _short(self) -> dict[str, Any]:
        return {"model": self.model, "fit_summary": self.fit_summary, "parameters": self.parameters,
                "summary": self.summary(),
                "trials": [{"name": t.name, "weighted_rmse": t.weighted_rmse,
                            "channels": {k: v.to_dict() for k, v in t.channels.items()},
                            "events": t.events} for t in self.trials]}


def _fit_summary(res: Any) -> dict[str, Any]:
    if res is None:
        return {}
    return {"rss": float(res.rss), "n": int(res.n), "k": int(res.k), "weighted_rmse": float(res.rmse),
            "aic": float(res.aic), "bic": float(res.bic), "success": bool(res.success), "message": str(res.message),
            "nfev": int(getattr(res, "nfev", 0))}


def _residual_tests(t: np.ndarray, wres: np.ndarray, sigs: Mapping[str, np.ndarray], fitted: int,
                    max_lag: int) -> dict[str, Any]:
    lb = ljung_box(wres, fitted=fitted)
    fs = sampling_rate(t)
    lag = int(min(max_lag, max(1, np.isfinite(wres).sum() // 4)))
    xc = []
    for name, x in sigs.items():
        x = np.asarray(x, dtype=float)
        if x.dtype.kind != "f" or not np.isfinite(x).any() or np.nanstd(x) == 0:
            continue
        xc.append(cross_correlation(wres, x, lag, name))
    xc.sort(key=lambda c: -c.max_abs_r if np.isfinite(c.max_abs_r) else 0.0)
    keep = [c for c in xc if c.significant] or xc[:1]
    peaks, spec = spectral_peaks(wres, fs, 1.0) if np.isfinite(fs) else ([], {})
    return {"ljung_box": lb.to_dict(),
            "cross_correlation": [c.to_dict() for c in keep[:8]],
            "n_signals_correlated": sum(1 for c in xc if c.significant),
            "spectral_peaks": [p.to_dict() for p in peaks], "spectrum": spec}


def analyse(problem: ComparisonProblem, values: Mapping[str, float] | None = None, *, alpha: float = 0.01,
            min_ratio: float = 1.5, max_lag: int = 20, tests: bool = True) -> list[TrialComparison]:
    """Metrics, events, findings and residual tests of every trial at ``values`` (default: the fit's).

    Findings of one trial form one family: ``alpha`` is divided by the number of channels × phases for
    phase findings and by the number of channels for window findings (which also divide by the number
    of windows). ``tests=False`` skips the residual tests (the ``before`` report does not show them).
    """
    run_tests = tests
    out = []
    nuis = problem.nuisance(values)
    for m, mv, nv in problem.split(values):
        pred = m.predict(mv, nv)
        sel = m.in_window
        t = m.t_s[sel]
        sigs = {k: np.asarray(v)[sel] for k, v in m.signals(mv, nv).items()}
        phases = m.phases(mv, nv)
        chans, findings, tests, wall = {}, [], {}, []
        # Bonferroni over the channels (and phases): a trial is one family of tests
        n_ch = max(1, len(m.channels))
        a_phase, a_win = alpha / (n_ch * max(1, len(phases))), alpha / n_ch
        for c, ch in m.channels.items():
            y, p = ch.y[sel], np.asarray(pred[c])[sel]
            r = p - y  # NaN where not measured
            n = int(np.isfinite(r).sum())
            chans[c] = ChannelMetrics(c, ch.unit, n, rmse(y, p), fit_percent(y, p), ch.sigma)
            if n == 0:
                continue
            findings += phase_findings(t, r, ch.sigma, phases, c, alpha=a_phase, min_ratio=min_ratio, trial=m.name,
                                       unit=ch.unit, sigma_dof=ch.sigma_dof)
            findings += window_findings(t, r, ch.sigma, m.window_s, c, alpha=a_win, min_ratio=min_ratio,
                                        trial=m.name, unit=ch.unit, sigma_dof=ch.sigma_dof)
            w = r / ch.sigma
            wall.append(w[np.isfinite(w)])
            if run_tests:
                tests[c] = _residual_tests(t, w, sigs, problem.n_fitted(m.name), max_lag)
        wr = np.concatenate(wall) if wall else np.zeros(0)
        out.append(TrialComparison(m.name, str(m.trial.path), (float(m.window[0]), float(m.window[1])), chans,
                                   m.events(mv, nv), nuis[m.name], phases, findings, tests,
                                   float(np.sqrt(np.mean(wr ** 2))) if wr.size else float("nan"),
                                   float(getattr(m, "t_ref_s", 0.0)), repr(m.model), _trial_values(m),
                                   clock_blocks(m, nuis[m.name]), dict(getattr(m, "info", {}) or {})))
    return out


def clock_blocks(m: Any, nuisance: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """A trial's clock offsets onto its companions, as report blocks (``t_trial = t_companion + value``).

    Parameters
    ----------
    m : trial member of a comparison problem
        Its ``trial`` (whose ``clocks`` and ``sources`` are read) and ``t_ref_s`` (file time of the model's
        zero [s]).
    nuisance : mapping
        The trial's nuisance blocks (``{name: {"value", "stderr", "free", ...}}``); ``t_cmd`` is the command
        time relative to ``t_ref_s`` [s].

    Returns
    -------
    dict
        ``{companion: {"value", "unit", "stderr", "ci95", "source", "reference", "correlation", "vary",
        "refined"}}`` [s]; ``stderr`` and ``ci95`` None for a declared ``clock_offset_s``. ``refined``: when the
        command time came from that companion's throttle step and was fitted, the offset the fitted command
        time gives (its stderr the fit's), else None.
    """
    out = {}
    trial = m.trial
    tc = nuisance.get("t_cmd", {})
    for c in getattr(trial, "clocks", ()):
        se = float(c.stderr_s) if np.isfinite(c.stderr_s) else None
        ci = [c.offset_s - 1.96 * se, c.offset_s + 1.96 * se] if se is not None else None
        refined = None
        if (str(trial.sources.get("t_command_s", "")).startswith(f"companion {c.source},") and tc.get("free")
                and tc.get("stderr") is not None):
            t_fit = float(tc["value"]) + float(getattr(m, "t_ref_s", 0.0))  # the fitted command, file clock
            value = c.offset_s + t_fit - float(trial.get("t_command_s"))
            refined = {"value": value, "unit": "s", "stderr": float(tc["stderr"]),
                       "source": "the fitted command time against the companion's throttle step"}
        out[str(c.source)] = {"value": float(c.offset_s), "unit": "s", "stderr": se, "ci95": ci,
                              "source": str(c.method), "reference": str(c.reference),
                              "correlation": float(c.correlation) if np.isfinite(c.correlation) else None,
                              "vary": se is not None, "refined": refined}
    return out


def _trial_values(m: Any) -> dict[str, dict[str, Any]]:
    """The trial's own model values that differ from the model's defaults (sidecar keys such as ``mass_kg``,
    ``cone_half_angle_deg``, and ``[vehicle]``; shared fitted values are in the report's ``parameters``):
    ``{name: {"value", "unit", "default"}}``, SI."""
    defaults = m.model_params.valuesdict()
    return {k: {"value": float(v), "unit": m.model_params[k].unit, "default": float(defaults[k])}
            for k, v in m.base_values.items() if k in defaults and float(v) != float(defaults[k])}


def _model_label(problem: ComparisonProblem) -> str:
    """The model the trials were compared with: each measurement's (a sidecar ``nose`` changes the impact
    geometry per trial), distinct ones joined by ``" | "``."""
    seen: list[str] = []
    for m in problem.measurements:
        r = repr(getattr(m, "model", problem.model))
        if r not in seen:
            seen.append(r)
    return " | ".join(seen) or repr(problem.model)


def _parameters(problem: ComparisonProblem, res: Any) -> dict[str, dict[str, Any]]:
    out = {}
    for name in problem.fit_names:
        p = problem.params[name]
        lo, hi = res.ci95.get(name, (None, None)) if res is not None else (None, None)
        out[name] = {"value": res.values[name] if res is not None else p.value,
                     "stderr": res.stderr.get(name) if res is not None else None,
                     "ci95": [lo, hi], "unit": p.unit, "default": problem.defaults[name],
                     "at_bound": bool(res is not None and name in getattr(res, "at_bound", []))}
    return out


def _report(problem: ComparisonProblem, res: Any, effects: list[str], **kw: Any) -> ComparisonReport:
    return ComparisonReport(_model_label(problem), problem.kind, effects, list(problem.fit_names),
                            _parameters(problem, res), _fit_summary(res), analyse(problem, **kw), None, problem)


def compare(trials: Any, model: Any = "takeoff", effects: Sequence[Any] = (), fit: Sequence[str] | None = None, *,
            options: Mapping[str, Any] | None = None, alpha: float = 0.01, min_ratio: float = 1.5,
            max_lag: int = 20, fit_effects: bool = True, fit_options: Mapping[str, Any] | None = None,
            overrides: Mapping[str, Any] | None = None) -> ComparisonReport:
    """Compare a model (plus effects) with trials.

    Parameters
    ----------
    trials : sequence of Trial, or of paths
        Trials (``load_trials`` output), or files / campaign directories to load (with
        :func:`~.problem.load_trials_for`: a file whose kind is given nowhere is read as the model's kind,
        files of another kind in a directory are skipped).
    model : str or Model
        ``"takeoff"``, ``"impact"``, ``"thrust"`` or a model object.
    effects : sequence
        Effects to add: catalogue names (``"wing_aero"``), ``"my_effect.py:Class"`` specs, Effect
        classes or objects. The report then also holds the base model's metrics (``before``).
    fit : sequence of str, optional
        Model parameters to fit, shared by the trials. Nuisance parameters are always fitted.
    options : mapping, optional
        Window settings (see :class:`~.problem.ComparisonProblem`).
    alpha, min_ratio : float
        Significance of findings (:mod:`.locate`).
    max_lag : int
        Cross-correlation lags [samples].
    fit_effects : bool
        When ``fit`` is empty, fit the added effects' free parameters (default), so "after" is the effect at
        its best. When ``fit`` names parameters, exactly those are freed (and the nuisance parameters).
    fit_options : mapping, optional
        Passed to :func:`~suwave_analysis.fit.least_squares_fit`.
    overrides : mapping, optional
        Sidecar keys for the files loaded from paths (``suwave compare --set``); they win over sidecars.

    Returns
    -------
    ComparisonReport
        Trials that cannot be compared (unreadable, bad sidecar, no entry speed, ...) are listed in its
        ``failures`` while the others are compared; when none can be, :class:`FitError` names them all
        (its ``failures``, ``skipped`` and ``n_trials`` fields hold them for programs).
    """
    from ..kinds.trials import failure_dict, nothing_fitted_reason

    base = make_model(model)
    kind = model_kind(base)
    skipped: list[tuple[str, str]] = []
    progress.status(f"compare {kind}: reading the trials")
    trials, failed = load_trials_for(trials, kind, overrides, on_error="collect", skipped=skipped)
    n_loaded = len(trials)
    measurements = build_measurements(trials, base, options, failures=failed)
    trials = [t for t in trials if any(m.trial is t for m in measurements)]
    if not trials:
        why = ("; ".join(str(e) for _, e in failed) if failed
               else nothing_fitted_reason(kind, n_loaded, failed, skipped))
        raise FitError(f"no {kind} trials to compare: {why}", failures=failed, skipped=skipped, n_trials=n_loaded)
    failures = [failure_dict(f, e) for f, e in failed]
    fit = list(fit or [])
    kw = dict(alpha=alpha, min_ratio=min_ratio, max_lag=max_lag)
    fopts = dict(fit_options or {})
    base_names = set(base.params())
    full = make_model(base, effects)
    unknown = [n for n in fit if n not in full.params()]
    if unknown:
        raise ParameterError(f"cannot fit {', '.join(map(repr, unknown))}: not a parameter of {full!r}; expected "
                             f"one of {', '.join(full.params())}", names=unknown)
    base_fit = [n for n in fit if n in base_names]
    progress.status(f"compare {kind}: fitting {', '.join(base_fit) or 'the nuisance parameters'} "
                    f"({len(trials)} trials)")
    prob0 = ComparisonProblem(trials, base, base_fit, options=options, measurements=measurements)
    res0 = prob0.fit(**fopts)
    rep0 = _report(prob0, res0, [], tests=not effects, **kw)
    rep0.failures = failures
    if not effects:
        return rep0
    eff_names = [n for n in full.params() if n not in base_names]
    # only what was asked: with ``fit`` given, exactly those; without, the effects' own free parameters
    extra = [n for n in eff_names if full.params()[n].vary] if fit_effects and not fit else []
    fit_all = fit + [n for n in extra if n not in fit]
    progress.status(f"compare {kind}: fitting {', '.join(fit_all) or 'the nuisance parameters'} with "
                    f"{' + '.join(getattr(e, 'name', str(e)) for e in getattr(full, 'effects', ())) or 'the effects'}")
    prob1 = ComparisonProblem(trials, full, fit_all, options=options)
    res1 = prob1.fit(**fopts)
    rep1 = _report(prob1, res1, [e.name for e in full.effects] if hasattr(full, "effects") else list(map(str, effects)),
                   **kw)
    rep1.before = rep0
    rep1.failures = failures
    return rep1
