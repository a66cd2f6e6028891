"""Thrust-step identification (docs/model.md §1.3), per step, per log and pooled.

For every full-throttle (or partial) step found in a stand log:

1. **Command time** ``t_cmd``: the thrust kind's one precedence (:func:`~suwave_analysis.kinds.thrust.command_times`,
   shared with ``compare`` and ``diagnose``): the sidecar's ``t_command_s``, else every up-step of the
   ``command`` column, else of the ``esc`` column, at the midpoint of the samples around it; else the log is
   refused. Several steps per file are fitted one by one; each step's window ends where the command
   leaves its new level (next step, ramp) or 0.3 s before the next step, or at the end of the record.
2. **Tare**: the mean over ``[t_cmd − 0.3 s, t_cmd)`` (5 sample periods on a slow stand:
   :func:`~suwave_analysis.kinds.thrust.tare_window`) is subtracted. A stand mounted the other way
   round (thrust reads negative) is sign-corrected and says so.
3. **Paper procedure** (``paper``): zero-phase Butterworth (§1.2, default order 6, 8 Hz) and a least-squares
   fit of ``T_ss(1 − exp(−(t − t0)/τ))·[t > t0]`` on ``t ≥ t_cmd − 0.1 s``; ``t0`` free in −0.1…0.5 s
   or fixed. ``rms_N`` is its residual.
4. **Reported values and intervals** (``fit``): the same model plus a constant offset (the tare, so its
   uncertainty enters ``T_ss``) fitted to the *raw* tared samples on ``[t_cmd − 0.3 s, end]``, with a
   spectral sandwich covariance (``cov_method="spectral"`` of
   :func:`~suwave_analysis.fit.engine.least_squares_fit`: the residual periodogram weighted by the
   Jacobian's spectrum). The filtered signal's residuals are strongly correlated (a naive Jacobian
   interval on it is several times too narrow) and the filter's non-causal smear around the onset
   biases τ by ≈ +0.9 ms and t0 by ≈ −0.5 ms on the base log (docs/model.md §1.3: 0.1008 s, 0.0495 s); the
   raw fit has neither problem. Propeller vibration sits far above the step's bandwidth, so the
   spectral covariance does not let it widen the intervals (a plain Jacobian or short-window
   Newey–West covariance would), while low-frequency correlated noise does widen them.
   ``benchmarks/bench_fit_coverage.py`` checks the 95 % coverage on 200 synthetic logs.

**Pooled**: one joint raw fit of all steps with a common ``T_ss``, ``τ``, ``t0`` (each step keeps its own
offset, profiled out), spectral covariance; optionally a trial-level bootstrap (``bootstrap=N``) whose percentile interval
also carries the step-to-step scatter. Pooling only makes sense for repeated identical steps.

Failures (no step, record too short for the filter, too few samples) are :class:`FitError` s naming
the trial; in a batch they are collected in ``report.failures`` and the other logs are still fitted.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import FitError, ParameterError, SuwaveError, SuwaveWarning
from ..ingest.campaign import Trial
from ..models.params import Parameter
from ..models.results import error_entry, param_block, parameter_entry, with_schema
from ..models.thrust import thrust_params, thrust_step
from ..data import sampling_rate
from ..signals.events import detect_onset, robust_std
from ..signals.filters import ZeroPhaseButterworth
from ..signals.resample import resample, uniform_time_base
from .bootstrap import BootstrapResult, trial_bootstrap
from ..kinds.thrust import COMMAND_COLUMNS, TARE_S, command_times, tare_window, thrust_table
from ..kinds.trials import as_trials, failure_dict, name_table
from .engine import FitResult, least_squares_fit
from .procedure import Procedure

__all__ = ["ThrustStepFit", "ThrustFitReport", "fit_thrust", "fit_thrust_step", "PRE_TARE_S", "PRE_FIT_S",
           "RESULT_KEYS"]

PRE_TARE_S = TARE_S  #: tare window before the command [s] (docs/model.md §1.3; kinds.thrust)
PRE_FIT_S = 0.1  #: the paper's fit starts this long before the command [s]
_NAMES = ("T_ss", "tau", "t0")
#: JSON key of each fitted parameter in the ``suwave fit thrust --json`` document (the unit in the name)
RESULT_KEYS = {"T_ss": "T_ss_N", "tau": "tau_s", "t0": "t0_s"}
_JSON = RESULT_KEYS


@dataclass
class ThrustStepFit:
    """The fit of one step.

    Attributes
    ----------
    file, trial : str
        Source file and trial name.
    step : int
        Index of the step in its file (0-based).
    t_command_s : float
        Command time in the file's clock [s].
    command_source : str
        ``"sidecar"`` (``t_command_s``), ``"command"`` or ``"esc"`` (detected in that column), ``"given"``.
    fit : FitResult
        Raw tared fit with offset (reported values and intervals; spectral sandwich covariance).
    paper : FitResult
        The docs/model.md §1.3 fit of the filtered signal.
    rms_N : float
        RMS residual of the paper fit [N].
    tare_N : float
        Subtracted tare [N] (in the stand's sign).
    sign : float
        +1, or −1 when the stand reads thrust negative.
    t_s, raw_N, filtered_N : ndarray
        Time from the command [s], tared raw and filtered thrust [N] over the fit window (for figures).
    notes : list of str
    """

    file: str
    trial: str
    step: int
    t_command_s: float
    command_source: str
    fit: FitResult
    paper: FitResult
    rms_N: float
    tare_N: float
    sign: float
    t_s: np.ndarray = field(repr=False)
    raw_N: np.ndarray = field(repr=False)
    filtered_N: np.ndarray = field(repr=False)
    notes: list[str] = field(default_factory=list)
    t_command_resolution_s: float = 0.0

    def model_N(self, t_s: np.ndarray | None = None, which: str = "fit") -> np.ndarray:
        """The fitted step at ``t_s`` [s from the command] (default: the window's times)."""
        v = (self.fit if which == "fit" else self.paper).values
        t = self.t_s if t_s is None else np.asarray(t_s, float)
        return thrust_step(t, v["T_ss"], v["tau"], v["t0"])

    def value(self, name: str) -> float:
        """The reported (raw fit) value of ``T_ss``, ``tau`` or ``t0`` [SI]."""
        return float(self.fit.values[name])

    @property
    def scope(self) -> str:
        """``"<file name>#<step>"``: where this step's values belong in result documents."""
        return f"{Path(self.file).name}#{self.step}"

    def entries(self, path: str) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """This step's ``parameters`` and ``errors`` items (:mod:`~suwave_analysis.models.results`), its
        block being at ``path`` in the document."""
        params = self.fit.params
        ps = [parameter_entry(params[n], scope=self.scope, key=_JSON[n], path=f"{path}.{_JSON[n]}",
                              trial=self.trial, file=self.file) for n in _NAMES]
        es = [error_entry(name, v, "N", scope=self.scope, path=f"{path}.{name}", trial=self.trial, file=self.file)
              for name, v in (("rms_N", self.rms_N), ("rms_raw_N", self.fit.rmse))]
        return ps, es

    def to_dict(self) -> dict[str, Any]:
        """The step's fit as a JSON-ready dict (typed parameters under the users' keys)."""
        out: dict[str, Any] = {"file": self.file, "trial": self.trial, "step": self.step,
                               "t_command_s": self.t_command_s, "command_source": self.command_source}
        params = self.fit.params
        for name in _NAMES:
            out[_JSON[name]] = param_block(params[name])
        out["rms_N"] = self.rms_N
        out["rms_raw_N"] = self.fit.rmse
        out["tare_N"] = self.tare_N
        out["sign"] = self.sign
        out["paper_procedure"] = {_JSON[n]: self.paper.values[n] for n in _NAMES} | {"rms_N": self.rms_N}
        out["t_command_resolution_s"] = self.t_command_resolution_s
        out["n"] = self.fit.n
        out["success"] = bool(self.fit.success and self.paper.success)
        out["notes"] = list(self.notes)
        return out


@dataclass
class ThrustFitReport:
    """Per-step fits, the pooled fit and the failures of a batch.

    Attributes
    ----------
    logs : list of ThrustStepFit
        One entry per fitted step (a file with several steps gives several entries).
    pooled : FitResult or None
        Joint fit with common ``T_ss``, ``tau``, ``t0`` (None with fewer than 2 steps).
    pooled_bootstrap : BootstrapResult or None
        Trial-level bootstrap of the pooled fit (when asked for).
    failures : list of (str, SuwaveError)
        Trials that could not be fitted.
    filter : dict
        The filter used for the paper procedure.
    """

    logs: list[ThrustStepFit]
    pooled: FitResult | None
    pooled_bootstrap: BootstrapResult | None
    failures: list[tuple[str, SuwaveError]]
    filter: dict[str, Any]
    t0_free: bool = True
    skipped: list[tuple[str, str]] = field(default_factory=list)
    n_trials: int = 0

    @property
    def warnings(self) -> list[str]:
        """Kept for callers of earlier versions: the same list as :attr:`flags`."""
        return self.flags

    @property
    def flags(self) -> list[str]:
        """Fits whose parameters ended on a bound (their values and intervals are not estimates; see
        :mod:`.flags`: exit code 1 of ``suwave fit thrust``)."""
        out = []
        for s in self.logs:
            for label, f in (("", s.fit), ("paper fit: ", s.paper)):
                names = [n for n in f.at_bound if n in _NAMES]
                if names:
                    out.append(f"{Path(s.file).name} step {s.step}: {label}"
                               f"{', '.join(f'{n} = {f.values[n]:.4g}' for n in names)} ended on a bound: not an "
                               "estimate (fixed t0 or window wrong?)")
                    break
        if self.pooled is not None and [n for n in self.pooled.at_bound if n in _NAMES]:
            out.append(f"pooled: {', '.join(n for n in self.pooled.at_bound if n in _NAMES)} ended on a bound")
        return out

    def to_dict(self) -> dict[str, Any]:
        """The ``suwave fit thrust --json`` document."""
        pooled = None
        params: list[dict[str, Any]] = []
        errors: list[dict[str, Any]] = []
        for s in self.logs:
            ps, es = s.entries(f"logs.[{s.trial}]")
            params += ps
            errors += es
        if self.pooled is not None:
            typed = self.pooled.params
            pooled = {_JSON[n]: param_block(typed[n]) for n in _NAMES}
            pooled |= {"rms_N": self.pooled.rmse, "n_steps": len(self.logs), "n": self.pooled.n,
                       "success": self.pooled.success, "cov_method": self.pooled.cov_method}
            params += [parameter_entry(typed[n], scope="pooled", key=_JSON[n], path=f"pooled.{_JSON[n]}")
                       for n in _NAMES]
            errors.append(error_entry("rms_N", self.pooled.rmse, "N", scope="pooled", path="pooled.rms_N"))
            if self.pooled_bootstrap is not None:
                boot = self.pooled_bootstrap.typed(typed)
                pooled["bootstrap"] = {_JSON[k]: param_block(p) for k, p in boot.items() if k in _JSON}
                pooled["bootstrap"] |= {"n_boot": self.pooled_bootstrap.n_boot,
                                        "n_failed": self.pooled_bootstrap.n_failed}
                params += [parameter_entry(p, scope="pooled (bootstrap)", key=_JSON[k],
                                           path=f"pooled.bootstrap.{_JSON[k]}") for k, p in boot.items() if k in _JSON]
        return with_schema({
            "logs": [s.to_dict() for s in self.logs],
            "pooled": pooled,
            "failures": [failure_dict(f, e) for f, e in self.failures],
            "warnings": self.warnings,
            "flags": self.flags,
            "filter": self.filter,
            "t0_free": self.t0_free,
            "method": "values and ci95 from the raw tared signal (offset free, spectral sandwich covariance); "
                      "paper_procedure = docs/model.md §1.3 fit of the filtered signal",
        }, params, errors)

    def to_pandas(self):
        """One row per step: file, step, T_ss_N, tau_s, t0_s with stderr, rms_N."""
        import pandas as pd

        rows = []
        for s in self.logs:
            row = {"file": s.file, "step": s.step, "t_command_s": s.t_command_s}
            for n in _NAMES:
                row[_JSON[n]] = s.fit.values[n]
                row[_JSON[n] + "_stderr"] = s.fit.stderr[n]
            row["rms_N"] = s.rms_N
            rows.append(row)
        return pd.DataFrame(rows)

    def __str__(self) -> str:
        return self.text()

    def text(self, failures: bool = True) -> str:
        """The console table; ``failures=False`` leaves out the failed files (the CLI lists them on stderr)."""
        from .report import format_value

        def cells(step: Any, v: FitResult, rms: float) -> str:
            return (f"{step:>4} {format_value(v.values['T_ss'], v.stderr['T_ss']):>18} "
                    f"{format_value(v.values['tau'], v.stderr['tau']):>20} "
                    f"{format_value(v.values['t0'], v.stderr['t0']):>20} {rms:>8.4f}")

        rows = [(Path(s.file).name, cells(s.step, s.fit, s.rms_N)) for s in self.logs]
        if self.pooled is not None:
            rows.append(("pooled", cells(len(self.logs), self.pooled, self.pooled.rmse)))
        lines = name_table("file", f"{'step':>4} {'T_ss [N]':>18} {'tau [s]':>20} {'t0 [s]':>20} {'rms [N]':>8}",
                           rows)
        for f, e in self.failures if failures else ():
            lines.append(f"FAILED {e}" if str(e).startswith(str(f)) else f"FAILED {f}: {e}")
        for msg in self.flags:
            lines.append(f"FLAGGED: {msg}")
        return "\n".join(lines)


# ------------------------------------------------------------------------------------------------ helpers
def _specs(T0: float, tau0: float, t00: float, t0_free: bool, t0_fixed: float | None) -> list[Parameter]:
    """The model's T_ss, tau, t0 (docs/model.md §1.3) with start values; T_ss's upper bound is widened for a
    stand stronger than the model's range, t0 is fixed at ``t0_fixed`` when not free."""
    p = thrust_params()
    T_up = max(float(p["T_ss"].upper), 10.0 * abs(T0) + 1.0)
    t0_val = float(np.clip(t00, p["t0"].lower, p["t0"].upper)) if t0_free else float(
        t0_fixed if t0_fixed is not None else p["t0"].value)
    return [replace(p["T_ss"], value=float(np.clip(T0, 1e-6, T_up)), upper=T_up),
            p["tau"].with_value(float(np.clip(tau0, 2 * p["tau"].lower, 0.5 * p["tau"].upper))),
            replace(p["t0"], value=t0_val, vary=bool(t0_free))]


def t0_bounds() -> tuple[float, float]:
    """The documented range of the onset latency t0 [s] (docs/model.md §1.3: −0.1…0.5 s)."""
    p = thrust_params()["t0"]
    return float(p.lower), float(p.upper)


def check_t0(t0_free: bool, t0_s: float | None) -> None:
    """ParameterError when a fixed t0 lies outside :func:`t0_bounds`."""
    if t0_free or t0_s is None:
        return
    lo, hi = t0_bounds()
    if not lo <= float(t0_s) <= hi:
        raise ParameterError(f"fixed t0 = {t0_s:g} s is outside the documented range {lo:g} ... {hi:g} s",
                             parameter="t0", found=t0_s, expected=f"{lo:g} ... {hi:g} s")


def _window_end(tab: Any, keep: np.ndarray, t_cmd: float, next_cmd: float | None, t_last: float) -> float:
    """The step's window ends where the command leaves its new level (or the next step's tare starts)."""
    end = t_last if next_cmd is None else next_cmd - PRE_TARE_S
    for col in COMMAND_COLUMNS:
        if col not in tab.columns:
            continue
        c = np.asarray(tab.columns[col], float)[keep]
        t = np.asarray(tab.t_s, float)[keep]
        post = (t > t_cmd) & np.isfinite(c)
        if post.sum() < 3:
            break
        idx = np.flatnonzero(post)
        level = float(np.median(c[idx[: min(5, idx.size)]]))
        span = float(np.nanmax(c) - np.nanmin(c))
        tol = max(0.02 * span, 5 * robust_std(c[np.isfinite(c)]))
        away = idx[np.abs(c[idx] - level) > tol]
        if away.size:
            end = min(end, float(t[away[0] - 1]) if away[0] > 0 else end)
        break
    return end


def _paper_filter(filter_order: int, cutoff_hz: float, fs: float, ts: np.ndarray, who: str) -> ZeroPhaseButterworth:
    """The §1.2 filter for a step's samples ``ts``; FitError with advice when it cannot be built or applied."""
    try:
        filt = ZeroPhaseButterworth(int(filter_order), float(cutoff_hz), fs)
    except SuwaveError as exc:
        if not int(filter_order) >= 1:
            advice = "pass --filter-order 1 or more (the §1.2 filter is order 6)"
        elif not 0 < float(cutoff_hz):
            advice = "pass a positive --cutoff"
        else:
            advice = f"pass a cutoff below {0.5 * fs:.4g} Hz (--cutoff) for this {fs:.4g} Hz log"
        raise FitError(f"{who}: {exc}; {advice}", trial=who) from None
    min_len = max(filt.padlen + 1, int(math.ceil(3.0 / cutoff_hz * fs)))
    if ts.size < min_len:
        raise FitError(f"{who}: record of {ts.size} samples ({ts[-1] - ts[0]:.3g} s) from the tare to the end of "
                       f"the step is too short for the order-{filter_order}, {cutoff_hz:g} Hz filter; expected at "
                       f"least {min_len} samples (padding {filt.padlen}, 3/cutoff = {3.0 / cutoff_hz:.3g} s)",
                       trial=who)
    return filt


def fit_thrust_step(t_s: np.ndarray, thrust_N: np.ndarray, t_command_s: float, *,
                    filter_order: int = 6, cutoff_hz: float = 8.0, t0_free: bool = True, t0_s: float | None = None,
                    t_end_s: float | None = None, name: str = "", step: int = 0,
                    command_source: str = "given", file: str = "", cov_method: str = "spectral"
                    ) -> ThrustStepFit:
    """Fit one step of a thrust record (see the module docstring for the procedure).

    Parameters
    ----------
    t_s, thrust_N : ndarray  Time [s] and measured thrust [N] (before taring).
    t_command_s : float  Command time [s], same clock.
    filter_order, cutoff_hz : int, float
        The §1.2 filter of the paper procedure (design order; forward-backward doubles it).
    t0_free : bool
        Fit the onset latency (bounds −0.1…0.5 s) or hold it at ``t0_s`` (default 0.05 s, docs/model.md §1.1).
    t_end_s : float, optional  End of the fit window [s] (default: end of record).
    name : str  Trial name, for messages.
    cov_method : {"spectral", "hac", "jacobian"}
        Covariance of the reported (raw) fit; ``"spectral"`` (default) weighs the residual spectrum by the
        Jacobian's, so propeller vibration (far above the step's bandwidth) does not widen the intervals
        while correlated low-frequency noise does.
    t0_s : float, optional  Onset t0 [s] after the command held at this value (with ``t0_free=False``).
    step : int  The step's index in its log (the scope ``<file>#<step>``).
    command_source : str  Where the command time came from (``"sidecar"``, ``"command column"``, ``"given"``).
    file : str  The log's path, for the result.

    Returns
    -------
    ThrustStepFit  The step's fit (T_ss, tau, t0 with uncertainty) and its filtered record.
    """
    who = name or file or "thrust record"
    t = np.asarray(t_s, float)
    y = np.asarray(thrust_N, float)
    t_end = float(t[-1]) if t_end_s is None else float(t_end_s)
    notes: list[str] = []
    # the tare window is 0.3 s (docs/model.md §1.3), or 5 sample periods on a slow stand
    pre = tare_window(t)
    if pre > PRE_TARE_S:
        notes.append(f"slow log: tare over {pre:.3g} s (5 samples) instead of {PRE_TARE_S} s")
    tare_sel = (t >= t_command_s - pre) & (t < t_command_s)
    if tare_sel.sum() < 3:
        raise FitError(f"{who}: {int(tare_sel.sum())} samples in the tare window [{t_command_s - pre:.4g}, "
                       f"{t_command_s:.4g}) s; expected at least 3 (the record must start >= {pre:.3g} s before "
                       "the step)", trial=who)
    post = (t >= t_command_s) & (t <= t_end)
    if post.sum() < 6:
        raise FitError(f"{who}: {int(post.sum())} samples after the command at {t_command_s:.4g} s (before the "
                       "command changes again or the record ends); expected at least 6 to fit T_ss, tau and t0",
                       trial=who)
    tare = float(np.mean(y[tare_sel]))
    seg = (t >= t_command_s - pre) & (t <= t_end)
    ts, ys = t[seg], y[seg] - tare
    late = ys[ts >= t_command_s + 0.7 * (t_end - t_command_s)]
    sign = -1.0 if np.median(late if late.size else ys[ts >= t_command_s]) < 0 else 1.0
    ys = sign * ys
    if sign < 0:
        notes.append("thrust reads negative on this stand: sign corrected")

    # --- the paper procedure: filter (uniform grid), fit on t >= t_cmd - 0.1 s
    fs = sampling_rate(ts, required=True)
    filt = _paper_filter(filter_order, cutoff_hz, fs, ts, who)
    dts = np.diff(ts)
    if np.max(np.abs(dts - np.median(dts))) > 0.05 * np.median(dts):
        tu = uniform_time_base(ts[0], ts[-1], fs)
        yu = resample(ts, ys, tu, max_gap_s=np.inf)
        notes.append(f"non-uniform time stamps: resampled at {fs:.4g} Hz for filtering")
    else:
        tu, yu = ts, ys
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SuwaveWarning)
        yf = filt.apply(yu)
    rel_u = tu - t_command_s
    rel = ts - t_command_s

    # --- starting values from the data
    T0 = float(np.median(yf[rel_u >= 0.7 * rel_u[-1]])) if rel_u[-1] > 0 else float(np.max(yf))
    T0 = max(T0, 1e-3)
    try:
        on = detect_onset(rel_u, yf, t_from_s=0.0, baseline_s=pre, k_sigma=4.0)
    except SuwaveError:
        on = None
    t00 = on.t_s - 0.01 if on is not None else 0.02
    hit = np.flatnonzero((rel_u > t00) & (yf >= 0.632 * T0))
    tau0 = float(rel_u[hit[0]] - t00) if hit.size else 0.1
    tau0 = float(np.clip(tau0, 2e-3, 2.0))
    specs = _specs(T0, tau0, t00, t0_free, t0_s)
    if not t0_free:
        n_after = int(np.count_nonzero(rel > specs[2].value))
        if n_after < 6:
            raise FitError(f"{who}: the fixed t0 = {specs[2].value:g} s leaves {n_after} samples after the onset "
                           f"(the step's window ends {rel[-1]:.4g} s after the command); expected at least 6 to fit "
                           "T_ss and tau", trial=who)

    fsel = rel_u >= -PRE_FIT_S
    tf, yff = rel_u[fsel], yf[fsel]
    x_scale = {"T_ss": max(T0, 1e-3), "tau": max(tau0, 1e-3), "t0": 0.01}
    paper = least_squares_fit(lambda v: thrust_step(tf, v["T_ss"], v["tau"], v["t0"]) - yff, specs,
                              x_scale=x_scale, trial=who)
    # --- reported values: raw tared samples with an offset, spectral covariance, started from the paper fit
    raw_specs = [s.with_value(paper.values[s.name]) if s.vary else s for s in specs]
    raw_specs = [s.with_value(float(np.clip(s.value, s.lower + 1e-9 * (s.upper - s.lower),
                                            s.upper - 1e-9 * (s.upper - s.lower))))
                 if s.vary and math.isfinite(s.upper - s.lower) else s for s in raw_specs]
    raw_specs.append(Parameter("offset", 0.0, "N", doc="tare residual of the raw fit"))
    fit = least_squares_fit(lambda v: v["offset"] + thrust_step(rel, v["T_ss"], v["tau"], v["t0"]) - ys, raw_specs,
                            x_scale={**x_scale, "offset": 0.01}, cov_method=cov_method, trial=who)
    rms = float(np.sqrt(np.mean(paper.residual ** 2)))
    for f, label in ((paper, "paper fit"), (fit, "raw fit")):
        if not f.success:
            notes.append(f"{label}: {f.message}")
    filt_on_raw = np.interp(rel, rel_u, yf) if tu is not ts else yf
    return ThrustStepFit(file=file or name, trial=name, step=step, t_command_s=float(t_command_s),
                         command_source=command_source, fit=fit, paper=paper, rms_N=rms, tare_N=tare, sign=sign,
                         t_s=rel, raw_N=ys, filtered_N=filt_on_raw, notes=notes)


def _fit_trial(trial: Trial, **opts: Any) -> tuple[list[ThrustStepFit], list[tuple[str, SuwaveError]]]:
    """Every step of one trial; a step that cannot be fitted is a failure, the others are kept."""
    tab, t, y, keep = thrust_table(trial)
    if t.size < 8:
        raise FitError(f"{trial.path}: {t.size} thrust samples; expected a time series", trial=str(trial.path))
    cmd = command_times(trial, tab, keep)
    if not cmd.times_s:
        raise FitError(f"{trial.path}: no throttle step: no t_command_s in the sidecar and no "
                       f"{' or '.join(map(repr, COMMAND_COLUMNS))} column to find it in", trial=str(trial.path))
    cmds, source = list(cmd.times_s), cmd.source
    out, failed = [], []
    for i, tc in enumerate(cmds):
        nxt = cmds[i + 1] if i + 1 < len(cmds) else None
        end = _window_end(tab, keep, tc, nxt, float(t[-1]))
        label = trial.name if len(cmds) == 1 else f"{trial.name} step {i} (t = {tc:.4g} s)"
        res = cmd.resolution_s[i]
        try:
            st = fit_thrust_step(t, y, tc, t_end_s=end, name=label, step=i, command_source=source,
                                 file=str(trial.path), **opts)
        except SuwaveError as exc:
            failed.append((str(trial.path) if len(cmds) == 1 else f"{trial.path}#step{i}", exc))
            continue
        st.trial = trial.name
        if res > 0:
            st.t_command_resolution_s = res
            add_command_quantisation(st.fit, res)
            st.notes.append(f"command time from the {source!r} column: between two samples {res:.3g} s apart; "
                            f"t_command_s is their midpoint, known to ±{0.5 * res:.3g} s, and t0's stderr and ci95 "
                            "include this quantisation (uniform: variance res²/12)")
        out.append(st)
    return out, failed


def add_command_quantisation(fit: FitResult, resolution_s: float, n_steps: int = 1) -> None:
    """Fold the quantisation of the command time into t0's uncertainty (in place).

    The command is known to a uniform ±``resolution_s``/2 (averaged over ``n_steps`` independent steps):
    ``stderr² += resolution²/(12 n)``; the 95 % half-width becomes ``sqrt(h² + (0.475 resolution/√n)²)``
    (``h`` the fit's own half-width; exact for either part alone, conservative for their sum).
    """
    if "t0" not in fit.free or not resolution_s > 0:
        return
    v, se = float(fit.values["t0"]), float(fit.stderr["t0"])
    lo, hi = fit.ci95["t0"]
    h = 0.5 * (hi - lo)
    q = resolution_s / math.sqrt(n_steps)
    fit.stderr["t0"] = math.sqrt(se ** 2 + q ** 2 / 12.0)
    half = math.sqrt(h ** 2 + (0.475 * q) ** 2)
    fit.ci95["t0"] = (v - half, v + half)


def _pooled(steps: Sequence[ThrustStepFit], t0_free: bool, t0_s: float | None) -> FitResult:
    """Joint raw fit: common T_ss, tau, t0; each step's offset is profiled out (variable projection:
    the residual of each step has its mean removed), which gives the same estimates and marginal
    covariance as fitting the offsets explicitly, at a fraction of the cost."""
    specs = [s.with_value(float(np.median([st.fit.values[s.name] for st in steps]))) if s.vary else s
             for s in _specs(1.0, 0.1, 0.05, t0_free, t0_s)]

    def residual(v: dict[str, float]) -> np.ndarray:
        parts = []
        for st in steps:
            r = thrust_step(st.t_s, v["T_ss"], v["tau"], v["t0"]) - st.raw_N
            parts.append(r - r.mean())
        return np.concatenate(parts)

    return least_squares_fit(residual, specs, cov_method="spectral", trial="pooled",
                             x_scale={"T_ss": max(specs[0].value, 1e-3), "tau": max(specs[1].value, 1e-3), "t0": 0.01})


def fit_thrust(trials: Iterable[Any] | Any, *, filter_order: int = 6, cutoff_hz: float = 8.0, t0_free: bool = True,
               t0_s: float | None = None, pooled: bool = True, bootstrap: int = 0, seed: int = 0,
               overrides: dict[str, Any] | None = None) -> ThrustFitReport:
    """Fit the thrust step of every trial (docs/model.md §1.3), per step and pooled.

    Parameters
    ----------
    trials : iterable of Trial, or paths
        :class:`~suwave_analysis.ingest.campaign.Trial` records, or files/campaign directories (loaded with
        ``load_trials``; files that cannot be read are listed as failures).
    filter_order, cutoff_hz : int, float
        Design order and cutoff [Hz] of the zero-phase filter of the paper procedure.
    t0_free : bool
        Fit the onset latency t0 (−0.1…0.5 s) or hold it at ``t0_s`` (default 0.05 s).
    pooled : bool
        Also fit all steps jointly (common T_ss, tau, t0).
    bootstrap : int
        Trial-level bootstrap replicates of the pooled fit (0: none).
    seed : int
        Bootstrap seed.
    overrides : dict, optional
        Sidecar keys that win over the files' (when ``trials`` are paths).
    t0_s : float, optional  Onset t0 [s] held at this value (with ``t0_free=False``); default the detected onset.

    Returns
    -------
    ThrustFitReport
    """
    check_t0(t0_free, t0_s)
    skipped: list[tuple[str, str]] = []
    items, failures = as_trials(trials, "thrust", overrides, skipped)
    steps: list[ThrustStepFit] = []
    opts = {"filter_order": filter_order, "cutoff_hz": cutoff_hz, "t0_free": t0_free, "t0_s": t0_s}
    for trial in items:
        try:
            ok, bad = _fit_trial(trial, **opts)
            steps.extend(ok)
            failures.extend(bad)
        except SuwaveError as exc:
            failures.append((str(trial.path), exc if isinstance(exc, FitError) else
                             FitError(f"{trial.path}: {exc}", trial=str(trial.path))))
    pool = None
    boot = None
    if pooled and len(steps) >= 2:
        pool = _pooled(steps, t0_free, t0_s)
        res2 = [st.t_command_resolution_s ** 2 for st in steps]
        if any(res2):
            add_command_quantisation(pool, math.sqrt(float(np.mean(res2))), len(steps))
        if bootstrap:
            boot = trial_bootstrap(lambda sub: {k: _pooled(sub, t0_free, t0_s).values[k] for k in pool.free},
                                   steps, n_boot=int(bootstrap), seed=seed,
                                   point={k: pool.values[k] for k in pool.free})
    fdesc = {"design_order": int(filter_order), "effective_order": 2 * int(filter_order), "cutoff_hz": float(cutoff_hz),
             "minus_6db_hz": float(cutoff_hz), "padtype": "odd"}
    return ThrustFitReport(steps, pool, boot, failures, fdesc, t0_free, skipped, len(items))


#: the model gates (``validate``): every log's steps against the baseline, each log's RMS residual
PROCEDURE = Procedure(fit_thrust, True, "rms_N", "max_rms_thrust_N",
                      "thrust fit RMS residual {value:.4f} N (limit {limit:g} N)", "N")
