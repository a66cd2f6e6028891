"""The comparison problem: trials + a model (+ effects) as one weighted least-squares problem.

:class:`ComparisonProblem` is the API that :func:`~suwave_analysis.compare.compare` and the diagnosis
build on. Its :attr:`~ComparisonProblem.params` are the model's parameters (free only when named in
``fit``) followed by the NUISANCE parameters of every trial, named ``"<trial>:<name>"``:

* takeoff: ``t_cmd`` (command time, free when the sidecar lacks ``t_command_s``), ``dZ`` (water-level
  offset), ``X0``, ``Y0`` (capture-frame origin) and ``yaw`` (capture-frame yaw about the vertical);
* impact: ``bias`` (accelerometer bias), ``t_entry`` (entry time), ``v0`` (entry velocity, within
  its uncertainty);
* thrust: ``tare`` and ``t_cmd`` (free only when neither the sidecar nor a command column gives it).

:meth:`~ComparisonProblem.residual` stacks, per trial and channel, ``(predicted − measured) / σ``
over the samples that were measured (gaps are missing data, never zeros), σ being the channel's noise
floor estimated from the data; so channels in mm and in N are comparable and the sum of squares is
χ²-distributed at the truth.

>>> # problem = ComparisonProblem(load_trials(["campaign/thrust"]), "thrust", fit=["T_ss", "tau"])
>>> # result = problem.fit(); problem.predict(result.values)["trial01"]["thrust"]  # (t_s, predicted, measured)
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ..errors import FitError, ParameterError
from ..ingest.campaign import Trial
from ..models.params import Parameter, Parameters
from ..kinds.base import Measurement, Phase, build_measurements, model_kind
from ..kinds.registry import make_model

__all__ = ["ComparisonProblem", "load_trials_for", "NUISANCE_SEP"]

NUISANCE_SEP = ":"  #: separates the trial name from the nuisance name in parameter names


def load_trials_for(data: Any, kind: str, overrides: Mapping[str, Any] | None = None, *,
                    on_error: str = "raise", skipped: list[tuple[str, str]] | None = None) -> Any:
    """The trials of ``kind`` in ``data``, a file whose kind is given nowhere being read as ``kind``.

    The loading rules of ``suwave fit`` (:func:`suwave_analysis.kinds.trials.as_trials`), shared by
    ``compare`` and ``diagnose``: a file without ``kind`` in its sidecar or ``campaign.toml`` and outside a
    ``takeoff/``, ``impact/`` or ``thrust/`` directory is read as a ``kind`` trial (the command says which);
    files of another kind found in a directory are skipped; a file named explicitly that is of another
    kind, or that cannot be read, is a failure.

    Parameters
    ----------
    data : path, Trial, or iterable of them
        Files, campaign directories, or Trial records (used as they are).
    kind : {"takeoff", "impact", "thrust"}
        The model's kind.
    overrides : mapping, optional
        Sidecar keys for every file loaded here (``parse_overrides`` of ``--set KEY=VALUE``); they win
        over sidecars and ``campaign.toml``.
    on_error : {"raise", "collect"}
        ``"raise"``: the first failure raises its error. ``"collect"``: return ``(trials, failures)`` with
        ``failures`` a list of ``(file, SuwaveError)``.
    skipped : list, optional
        Receives ``(file, kind)`` of every trial of another kind skipped in a directory.

    Returns
    -------
    list of Trial, or (list of Trial, list of (str, SuwaveError))
    """
    from ..kinds.trials import as_trials

    if on_error not in ("raise", "collect"):
        raise ValueError(f"on_error must be 'raise' or 'collect', got {on_error!r}")
    if isinstance(data, tuple):
        data = list(data)
    trials, failures = as_trials(data, kind, overrides, skipped)
    if on_error == "collect":
        return trials, failures
    if failures:
        raise failures[0][1]
    return trials


class ComparisonProblem:
    """Model vs measurements of several trials as one least-squares problem.

    Parameters
    ----------
    trials : sequence of Trial
        Trials of the model's kind (``load_trials`` output).
    model : str or Model
        ``"takeoff"``, ``"impact"``, ``"thrust"`` or a model object, possibly with effects (``m + effect``).
    fit : sequence of str, optional
        Model parameters to fit, shared by all trials (e.g. ``["T_ss", "tau"]``, ``["wing_aero.A_W"]``).
        None fits only the nuisance parameters.
    options : mapping, optional
        Comparison-window settings: ``after_C_s`` (impact, default 0.03 s after point C),
        ``after_latch_s`` (takeoff, default 0.2 s after the latch), ``duration_s`` (thrust, default 2 s
        after the command); ``noise_band_hz`` (thrust: content above it is noise, default 100 Hz for logs
        sampled above 500 Hz; None: white noise only, so a propeller vibration counts as model error).
    measurements : sequence of Measurement, optional
        Pre-built measurements (for :meth:`with_model`); built from ``trials`` when omitted.

    Attributes
    ----------
    params : Parameters
        Model parameters (``vary`` = named in ``fit``) then nuisance ``"<trial>:<name>"``.
    measurements : list of Measurement
        One per trial (one per drop table of multi-drop impact files).
    layout : list of tuple
        ``(trial, channel, start, stop)``: where each channel sits in the residual vector.
    result_ : FitResult or None
        Set by :meth:`fit`.
    """

    def __init__(self, trials: Sequence[Trial], model: Any, fit: Sequence[str] | None = None, *,
                 options: Mapping[str, Any] | None = None,
                 measurements: Sequence[Measurement] | None = None) -> None:
        self.options = dict(options or {})
        self.model = make_model(model)
        self.kind = model_kind(self.model)
        self.trials = list(trials)
        self.measurements = list(measurements) if measurements is not None else build_measurements(self.trials,
                                                                                                  self.model,
                                                                                                  self.options)
        if not self.measurements:
            raise FitError(f"no {self.kind} trials to compare; expected at least one")
        self.model_params = self.model.params()
        fit = list(fit or [])
        unknown = [n for n in fit if n not in self.model_params]
        if unknown:
            raise ParameterError(f"cannot fit {', '.join(map(repr, unknown))}: not a parameter of {self.model!r}; "
                                 f"expected one of {', '.join(self.model_params)}", names=unknown)
        self.fit_names = fit
        params = Parameters()
        for name, p in self.model_params.items():
            params.add(replace(p, vary=name in fit))
        if fit:
            self._hold_degenerate(fit)
        self._hold_one()
        self._nuis: list[dict[str, str]] = []
        for m in self.measurements:
            names = {}
            for pname, p in m.nuisance.items():
                full = f"{m.name}{NUISANCE_SEP}{pname}"
                params.add(replace(p, name=full))
                names[pname] = full
            self._nuis.append(names)
        self.params = params
        self.defaults = self.model_params.valuesdict()
        self.layout: list[tuple[str, str, int, int]] = []
        pos = 0
        for m in self.measurements:
            for ch in m.channels.values():
                k = int(ch.mask.sum())
                self.layout.append((m.name, ch.name, pos, pos + k))
                pos += k
        self.n_residuals = pos
        if pos == 0:
            raise FitError("the trials have no measured samples in their comparison windows")
        self.result_: Any = None

    def _hold_degenerate(self, fit: Sequence[str], tol: float = 0.999) -> None:
        """Hold a free nuisance parameter whose effect on a trial's prediction is the same as a fitted one's.

        A command-time offset and a model's onset latency ``t0`` (or a dead-time effect) shift the
        prediction identically: fitting both leaves the Jacobian singular. The nuisance gives way (it is
        held at its estimate and its source says why). Over several trials the degeneracy is one
        direction only (the shared parameter against all the offsets together), so the nuisance is held
        in one trial, the one where it is known best (narrowest range), and stays free in the others:
        a coarsely sampled log's command time keeps its own uncertainty (none is held when one trial
        holds it already, e.g. from a sidecar).
        """
        defaults = self.model_params.valuesdict()
        degenerate: dict[tuple[str, str], list[tuple[float, Any, str]]] = {}
        # a trial where the nuisance is held already (a sidecar's command time) pins the direction: such a
        # nuisance is never held elsewhere, so its columns are not computed
        pinned = {n for m in self.measurements for n, p in m.nuisance.items() if not p.vary}
        for m in self.measurements:
            free = [n for n, p in m.nuisance.items() if p.vary and n not in pinned]
            if not free:
                continue
            nv0 = m.nuisance.valuesdict()
            mv0 = m.values_for({k: defaults[k] for k in fit})
            a = m.predict(mv0, nv0)  # every column steps from this prediction

            def column(mv: dict, nv: dict, name: str, p: Parameter, is_model: bool) -> np.ndarray:
                # a step relative to the parameter's scale (capped by its range), not to a wide bound range
                span = (p.upper - p.lower) if np.isfinite(p.upper - p.lower) else np.inf
                h = 1e-4 * min(span, max(abs(p.value), 1.0))
                v = (mv if is_model else nv)[name]
                v2 = v + h if v + h <= p.upper else v - h
                mv2, nv2 = dict(mv), dict(nv)
                (mv2 if is_model else nv2)[name] = v2
                b = m.predict(mv2, nv2)
                return np.concatenate([(np.asarray(b[c]) - np.asarray(a[c]))[ch.mask] for c, ch in m.channels.items()])

            cols_m = {k: column(mv0, nv0, k, self.model_params[k], True) for k in fit}
            for n in free:
                cn = column(mv0, nv0, n, m.nuisance[n], False)
                for k, ck in cols_m.items():
                    den = float(np.linalg.norm(cn) * np.linalg.norm(ck))
                    if den > 0 and abs(float(cn @ ck)) / den > tol:
                        p = m.nuisance[n]
                        degenerate.setdefault((n, k), []).append((float(p.upper - p.lower), m, n))
                        break
        for (n0, k), found in degenerate.items():
            _, m, n = min(found, key=lambda f: f[0])
            m.nuisance.replace(replace(m.nuisance[n], vary=False))
            m.nuisance_source[n] = f"{m.nuisance_source.get(n, '')}; held: same effect as fitted {k}"

    def _hold_one(self) -> None:
        """Hold, in one trial, a nuisance that is free in every trial and together trades with a shared gain.

        A drop's entry attitude (``tilt``: the dive axis reads ``cos(tilt)`` of the specific force) free in
        every drop would absorb any gain common to all of them (a mounting tilt, a sensor gain) and leave it
        unidentifiable. The kind lists such nuisances (``Measurement.hold_one``); when one is free in every
        trial it is held at its estimate in the trial with the smallest one (where a cosine is flattest:
        the estimate's error matters least), and its source says why.
        """
        names = {n for m in self.measurements for n in getattr(m, "hold_one", ())}
        for n in sorted(names):
            has = [m for m in self.measurements if n in m.nuisance]
            if len(has) < 2 or not all(m.nuisance[n].vary for m in has):
                continue
            m = min(has, key=lambda m: abs(m.nuisance[n].value))
            m.nuisance.replace(replace(m.nuisance[n], vary=False))
            m.nuisance_source[n] = f"{m.nuisance_source.get(n, '')}; held: free in every trial it would trade " \
                                   "with a gain they share"

    # ------------------------------------------------------------------ values
    def initial_values(self) -> dict[str, float]:
        """Start values of every parameter (model defaults, nuisance estimates)."""
        return self.params.valuesdict()

    def _values(self, values: Mapping[str, float] | None) -> dict[str, float]:
        if values is None:
            return dict(self.result_.values) if self.result_ is not None else self.initial_values()
        out = self.initial_values()
        unknown = [k for k in values if k not in out]
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; expected names of problem.params")
        out.update({k: float(v) for k, v in values.items()})
        return out

    def _shared(self, values: Mapping[str, float]) -> dict[str, float]:
        """Model values that override each trial's own: the fitted ones and any changed from the default."""
        return {k: values[k] for k in self.defaults
                if k in values and (k in self.fit_names or values[k] != self.defaults[k])}

    def split(self, values: Mapping[str, float] | None = None) -> list[tuple[Measurement, dict, dict]]:
        """Per measurement: ``(measurement, model values, nuisance values by plain name)``."""
        vals = self._values(values)
        shared = self._shared(vals)
        return [(m, m.values_for(shared), {p: vals[full] for p, full in names.items()})
                for m, names in zip(self.measurements, self._nuis)]

    # ------------------------------------------------------------------ residual
    def residual(self, values: Mapping[str, float]) -> np.ndarray:
        """Stacked noise-weighted residual ``(predicted − measured) / σ`` over measured samples.

        Parameters
        ----------
        values : mapping of str to float
            Values by parameter name (missing names keep their start value).

        Returns
        -------
        ndarray
            Length :attr:`n_residuals`, ordered as :attr:`layout`.
        """
        parts = []
        for m, mv, nv in self.split(values):
            pred = m.predict(mv, nv)
            for ch in m.channels.values():
                mask = ch.mask
                parts.append((pred[ch.name][mask] - ch.y[mask]) / ch.sigma)
        r = np.concatenate(parts) if parts else np.zeros(0)
        return r

    def fit(self, **opts: Any) -> Any:
        """Fit the free parameters with :func:`suwave_analysis.fit.least_squares_fit`.

        The residual is already divided by the noise floor, so the covariance uses ``absolute_sigma``
        (σ known) unless ``absolute_sigma=False`` is passed. Other options go to ``least_squares_fit``.
        """
        from ..fit import least_squares_fit

        opts.setdefault("absolute_sigma", True)
        opts.setdefault("ftol", 1e-8)
        opts.setdefault("xtol", 1e-8)
        opts.setdefault("gtol", 1e-8)
        opts.setdefault("x_scale", "jac")
        if "diff_step" not in opts and any(self._big_time(n) for n in self.params.free()):
            opts["diff_step"] = self.diff_steps()
        self.result_ = least_squares_fit(self.residual, self.params, **opts)
        return self.result_

    def _big_time(self, name: str) -> bool:
        p = self.params[name]
        return p.unit == "s" and abs(p.value) > 1e3

    def diff_steps(self, abs_time_s: float = 1e-5) -> np.ndarray:
        """Relative finite-difference steps of the free parameters, in the order of ``params.free()``.

        scipy's default step is ``sqrt(eps) max(1, |x|)``; for a time in an epoch clock (1.7e9 s) that
        is tens of seconds, so parameters in seconds whose magnitude exceeds 1000 get an absolute step
        of ``abs_time_s``. (Measurements rebase epoch clocks, so this is a safeguard for custom ones.)
        The others keep scipy's default (passed explicitly as ``sqrt(eps) max(1, |x|) / |x|``).
        """
        rel = float(np.sqrt(np.finfo(float).eps))
        out = []
        for name in self.params.free():
            x = abs(self.params[name].value)
            if self._big_time(name):
                out.append(abs_time_s / x)
            else:
                out.append(rel * max(1.0, x) / x if x > 0 else rel)
        return np.asarray(out)

    # ------------------------------------------------------------------ outputs
    def predict(self, values: Mapping[str, float] | None = None) -> dict[str, dict[str, tuple]]:
        """``{trial: {channel: (t_s, predicted, measured)}}`` in the file's clock, SI (gaps NaN in measured)."""
        out: dict[str, dict[str, tuple]] = {}
        for m, mv, nv in self.split(values):
            pred = m.predict(mv, nv)
            out[m.name] = {c: (m.t_s, np.asarray(pred[c]), ch.y) for c, ch in m.channels.items()}
        return out

    def signals(self, values: Mapping[str, float] | None = None) -> dict[str, pd.DataFrame]:
        """``{trial: DataFrame}`` of the model's states, inputs and derived signals at the measurement times.

        The index is ``t_s`` (file clock); the columns are the measurement model's signals
        (``x, y, qW, qB, ..., T`` for takeoff; ``x, v, a_dec, ...`` for impact; ``T, dT_dt`` for thrust).
        """
        out = {}
        for m, mv, nv in self.split(values):
            sig = m.signals(mv, nv)
            out[m.name] = pd.DataFrame(sig, index=pd.Index(m.t_s, name="t_s"))
        return out

    def channel_residuals(self, values: Mapping[str, float] | None = None
                          ) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray, float, str]]]:
        """``{trial: {channel: (t_s, predicted − measured (NaN in gaps), σ, unit)}}``, unweighted, SI."""
        out: dict[str, dict[str, tuple]] = {}
        for m, mv, nv in self.split(values):
            pred = m.predict(mv, nv)
            out[m.name] = {c: (m.t_s, np.asarray(pred[c]) - ch.y, ch.sigma, ch.unit) for c, ch in m.channels.items()}
        return out

    def phases(self, values: Mapping[str, float] | None = None) -> dict[str, list[Phase]]:
        """``{trial: [Phase, ...]}`` in the file's clock."""
        return {m.name: m.phases(mv, nv) for m, mv, nv in self.split(values)}

    def events(self, values: Mapping[str, float] | None = None) -> dict[str, list[dict[str, Any]]]:
        """``{trial: [event error record, ...]}``."""
        return {m.name: m.events(mv, nv) for m, mv, nv in self.split(values)}

    def nuisance(self, values: Mapping[str, float] | None = None) -> dict[str, dict[str, dict[str, Any]]]:
        """``{trial: {name: record}}`` of every nuisance parameter.

        A record holds ``value``, ``unit``, ``source`` (where the START value came from: ``"sidecar"``,
        ``"free-fall mean"``, ...), ``free``, ``stderr`` (after :meth:`fit`), ``start``, ``bounds``
        ``[lower, upper]``, ``at_bound`` (``"lower"``/``"upper"`` when a fitted value sits on a bound,
        i.e. the data pull it beyond its range, else None) and ``label``, which says what ``value`` is:
        the source for a not yet fitted value, ``"<source> (held)"`` for a held one, ``"fitted from
        <start> (<source>)"`` (plus the bound it sits on) for a fitted one.
        """
        vals = self._values(values)
        res = self.result_
        fitted = res is not None and values is None
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for m, names in zip(self.measurements, self._nuis):
            rec = {}
            for pname, full in names.items():
                p = self.params[full]
                se = res.stderr.get(full) if fitted else None
                src = m.nuisance_source.get(pname, "")
                v = float(vals[full])
                at = None
                label = src
                if p.vary and fitted:
                    span = p.upper - p.lower
                    tol = 1e-3 * span if np.isfinite(span) and span > 0 else 0.0
                    if np.isfinite(p.lower) and v <= p.lower + tol:
                        at = "lower"
                    elif np.isfinite(p.upper) and v >= p.upper - tol:
                        at = "upper"
                    label = f"fitted from {p.value:.6g} ({src})"
                    if at:
                        label += f", at its {at} bound {p.lower if at == 'lower' else p.upper:.6g} {p.unit}"
                elif not p.vary:
                    label = src if "held" in src else f"{src} (held)"
                rec[pname] = {"value": v, "unit": p.unit, "source": src, "free": bool(p.vary), "stderr": se,
                              "start": float(p.value), "bounds": [float(p.lower), float(p.upper)],
                              "at_bound": at, "label": label}
            out[m.name] = rec
        return out

    def alternative_starts(self) -> dict[str, float]:
        """The measurements' data-only second starts of free nuisances, ``{"<trial>:<name>": value}``."""
        return {names[k]: float(v) for m, names in zip(self.measurements, self._nuis)
                for k, v in getattr(m, "alternative_starts", {}).items() if k in names and self.params[names[k]].vary}

    def n_fitted(self, trial: str) -> int:
        """Free parameters that shape one trial's residual (its nuisance plus the shared fitted ones)."""
        i = [m.name for m in self.measurements].index(trial)
        own = sum(1 for full in self._nuis[i].values() if self.params[full].vary)
        return own + len(self.fit_names)

    def with_model(self, model: Any, fit: Sequence[str] | None = None) -> "ComparisonProblem":
        """The same trials against another model (e.g. with an effect added); measurements are rebuilt."""
        return ComparisonProblem(self.trials, model, fit, options=self.options)

    def __repr__(self) -> str:
        return (f"ComparisonProblem({self.model!r}, {len(self.measurements)} trial(s), "
                f"{self.n_residuals} residuals, free: {', '.join(self.params.free())})")
