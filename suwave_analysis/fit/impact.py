"""Water-impact identification (docs/model.md §3.3): C_B and C_V from drop accelerometers.

For every drop (a file, or each drop table of a multi-drop ``.mat``):

1-4. **Axis, free fall and bias, entry, entry speed**: the drop kind's preprocessing, shared with
   ``compare`` and ``diagnose`` (:mod:`suwave_analysis.kinds.impact`): the specific force along
   ``decel_axis``; the last segment before the impact where the magnitude stays below 2 m/s² (its mean,
   20 ms trimmed, is the bias, subtracted); the entry after it (sub-sample); the entry speed from the
   sidecar's ``impact_velocity_mps``, else a flight log's EKF velocity, else its barometric rate, else
   ``g·(t_entry − t_release)`` from a free fall of at least 0.2 s, else ``sqrt(2 g drop_height_m)``, else the
   drop is refused naming what is missing (air drag during the fall is neglected); ``v0_source`` says which. No free fall or no rise: the drop is refused.
5. **Kinematics**: ``a_dec = f − g`` (bias removed) is integrated from the entry speed to give ``v(t)``
   and the depth ``x(t)`` (trapezoidal rule); point C is where ``v`` crosses 0.
6. **(a) Paper procedure** per drop: ``C_B = m (a_C + g) / (ρ g V_S(x_C))`` at C, then
   ``C_V = [m (a_A + g) − C_B ρ g V_S(x_A)] / (A_f(x_A) v_A²)`` at the peak A (only when A comes
   clearly before C, ``v_A ≥ 0.25 v_0``; otherwise the peak *is* C and C_V is not identifiable there);
   the campaign values are the means over drops.
7. **(b) Global least squares**: the model (``models.impact.ImpactModel``, wedge or cone nose) is
   simulated for every drop from its entry speed and fitted to the measured specific force from entry
   to C, all drops at once, with C_B and C_V shared. Intervals: cluster-robust (by drop) covariance
   with a t-quantile on ``n_drops − 1`` degrees of freedom, or a drop-level bootstrap (``bootstrap=N``).

Geometry: ``nose = "wedge"`` (V_S = e tanφ x², A_f = 2 e tanφ x), ``"cone"`` of half-angle θ
(V_S = π tan²θ x³/3, A_f = π tan²θ x²) or ``"sphere"``: a hemisphere of radius R on a cylinder of radius R
(V_S = π x² (R − x/3), A_f = π (2 R x − x²) up to x = R, then 2/3 π R³ + π R² (x − R) and π R²), from
the sidecar (``nose``, ``cone_half_angle_deg``, ``e_m``, ``phi_deg``, ``mass_kg``, ``[vehicle] R_nose``), the
``defaults`` argument or the ``settings`` argument (``nose``, ``nose_radius_m``: they win over sidecars).

Recordings with several accelerometers (an enDAQ: ``accel``, a 100 g piezoresistive channel at 20 kHz, and
``accel_dc``, a 40 g DC channel at 2 kHz) are analysed on the ``accel`` table; when it shows no free fall
(a piezoresistive sensor's offset can be several m/s²) the free-fall window comes from another
accelerometer table of the recording that has one, and the bias of the analysed channel is its mean over
that window. ``max_time_s`` ends the window before something that is not hydrodynamics (the arrest of the
body at the end of a tank); ``despike`` removes isolated single-sample outliers first
(:func:`~suwave_analysis.signals.despike.despike`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import FitError, SuwaveError
from ..kinds.impact import SPEED_TOLERANCE, FREE_FALL_THRESHOLD, MIN_FREE_FALL_FOR_SPEED_S
from ..kinds.trials import as_trials, failure_dict, name_table
from ..models.impact import impact_params
from ..models.params import Parameter
from ..models.results import error_entry, param_block, parameter_entry, with_schema
from .bootstrap import BootstrapResult, trial_bootstrap
from .engine import FitResult, least_squares_fit
from .procedure import Procedure
from .impact_checks import first_event_end, fit_flags, fit_warnings
from .impact_drops import MASS_DEFAULT_SOURCE, Drop, drop_from_arrays, paper_coefficients, prepare_drops

__all__ = ["Drop", "ImpactFitReport", "fit_impact", "prepare_drops", "drop_from_arrays", "paper_coefficients",
           "first_event_end",
           "FREE_FALL_THRESHOLD", "MIN_FREE_FALL_FOR_SPEED_S"]

@dataclass
class ImpactFitReport:
    """Both identifications of C_B and C_V over a set of drops.

    Attributes
    ----------
    drops : list of Drop
    result : FitResult or None
        The global least-squares fit (None when no drop could be prepared).
    bootstrap : BootstrapResult or None
        Drop-level bootstrap of the global fit, when asked for.
    paper : dict
        ``{"C_B", "C_V"}``: means of the per-drop paper values (C_V over drops where A precedes C).
    failures : list of (str, SuwaveError)
    warnings : list of str
        What the user should know (a defaulted mass, entry-time corrections on their bound, ...).
    flags : list of str
        Why the result is not an estimate (C_B/C_V on a bound, a window without deceleration): see
        :mod:`.flags` (exit code 1 of ``suwave fit impact``).
    """

    drops: list[Drop]
    result: FitResult | None
    bootstrap: BootstrapResult | None
    paper: dict[str, float | None]
    failures: list[tuple[str, SuwaveError]]
    warnings: list[str] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)
    n_trials: int = 0
    flags: list[str] = field(default_factory=list)

    def masses(self) -> list[tuple[float, str]]:
        """The distinct (mass [kg], source) pairs used by the drops."""
        out: list[tuple[float, str]] = []
        for d in self.drops:
            key = (float(d.values["m"]), d.mass_source)
            if key not in out:
                out.append(key)
        return out

    def entry_offset_s(self, i: int) -> float:
        """The global fit's entry-time correction of drop ``i`` [s] (0 without offsets)."""
        return 0.0 if self.result is None else float(self.result.values.get(f"dt[{i}]", 0.0))

    def fitted_speed_mps(self, i: int) -> float:
        """Drop ``i``'s entry speed as the global fit has it (its estimate when neither refined nor carried).

        Parameters
        ----------
        i : int
            Index of the drop in :attr:`drops`.

        Returns
        -------
        float
            The entry speed [m/s]: the drop's ``v0_mps``, carried by ``g dt[i]`` and scaled by ``1 + dv[i]``
            at the fit's values where the fit has them.
        """
        return _speed(self.drops[i], {} if self.result is None else self.result.values, i)

    def fitted_deceleration(self, i: int, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
        """The global fit's model deceleration of drop ``i`` (at its fitted entry time): ``(t_s, a_dec_mps2)``
        on ``n`` points from the fitted entry to the end of the drop's window, time from the detected entry."""
        if self.result is None:
            raise FitError("no global fit: the model curve needs fitted C_B and C_V")
        d, shift = self.drops[i], self.entry_offset_s(i)
        t = np.linspace(0.0, max(float(d.t_s[-1]) - shift, 1e-3), n)
        sim = d.simulate(self.result.values["C_B"], self.result.values["C_V"], t, v0=self.fitted_speed_mps(i))
        return t + shift, np.asarray(sim.a_dec_mps2, float)

    def fitted_peaks(self, v0_mps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The fitted model's peak deceleration [m/s²] and maximum depth [m] at the entry speeds ``v0_mps``
        (the geometry and mass of the slowest drop)."""
        if self.result is None or not self.drops:
            raise FitError("no global fit: the model's peaks need fitted C_B and C_V")
        d = min(self.drops, key=lambda dd: dd.v0_mps)
        vals = dict(d.values, C_B=self.result.values["C_B"], C_V=self.result.values["C_V"])
        model = d.model()
        runs = [model.simulate(vals, v0=float(v0)) for v0 in np.asarray(v0_mps, float)]
        return np.array([r.peak_decel_mps2 for r in runs]), np.array([r.x_max_m for r in runs])

    def param(self, name: str) -> dict[str, Any] | None:
        """The JSON block of the global fit's ``C_B`` or ``C_V`` (None without a fit)."""
        return None if self.result is None else self.result.param(name)

    def entries(self) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """The ``parameters`` and ``errors`` items (:mod:`~suwave_analysis.models.results`): the global fit's
        C_B and C_V (scope ``campaign``), the paper procedure's means (scope ``campaign (paper procedure)``)
        and the global fit's RMS residual."""
        params: list[dict[str, Any]] = []
        errors: list[dict[str, Any]] = []
        model = impact_params()
        if self.result is not None:
            typed = self.result.params
            params += [parameter_entry(typed[n], scope="campaign", path=n) for n in ("C_B", "C_V")]
            errors.append(error_entry("rmse_mps2", self.result.rmse, "m/s^2", scope="campaign", path="fit.rmse_mps2"))
        for n in ("C_B", "C_V"):
            v = self.paper.get(n)
            if v is not None and math.isfinite(v):
                se = self.paper.get(n + "_stderr")
                p = Parameter(n, v, model[n].unit, source=f"docs/model.md §3.3 paper procedure, mean of "
                              f"{self.paper.get('n_' + n)} drops", stderr=math.nan if se is None else se)
                params.append(parameter_entry(p, scope="campaign (paper procedure)", path=f"paper_procedure.{n}"))
        return params, errors

    def to_dict(self) -> dict[str, Any]:
        """The ``suwave fit impact --json`` document."""
        out: dict[str, Any] = {"C_B": self.param("C_B"), "C_V": self.param("C_V"),
                               "paper_procedure": dict(self.paper) | {"units": {n: impact_params()[n].unit for n in ("C_B", "C_V")}},
                               "drops": [d.to_dict() | {"entry_offset_s": self.entry_offset_s(i),
                                                         "v0_fitted_mps": self.fitted_speed_mps(i)}
                                         for i, d in enumerate(self.drops)],
                               "failures": [failure_dict(f, e) for f, e in self.failures],
                               "warnings": list(self.warnings), "flags": list(self.flags),
                               "mass": [{"mass_kg": m, "source": src} for m, src in self.masses()]}
        if self.result is not None:
            out["fit"] = {"rmse_mps2": self.result.rmse, "n": self.result.n, "success": self.result.success,
                          "cov_method": self.result.cov_method, "message": self.result.message}
        if self.bootstrap is not None:
            out["bootstrap"] = self.bootstrap.to_dict()
            if self.result is not None:
                out["bootstrap"]["params"] = {k: param_block(p)
                                              for k, p in self.bootstrap.typed(self.result.params).items()}
        return with_schema(out, *self.entries())

    def to_pandas(self):
        """The per-drop table as a DataFrame."""
        import pandas as pd

        return pd.DataFrame([d.to_dict() for d in self.drops])

    def __str__(self) -> str:
        return self.text()

    def text(self, failures: bool = True) -> str:
        """The console table; ``failures=False`` leaves out the failed files (the CLI lists them on stderr)."""
        from .report import format_value

        def cell(x: float, width: int, digits: int) -> str:  # '-' where the paper procedure gives no value
            return f"{x:>{width}.{digits}f}" if math.isfinite(x) else f"{'-':>{width}}"

        rows = [(d.name, f"{d.v0_mps:>9.3f} {d.v_source:<11} {d.peak_decel_mps2:>12.2f} {d.t_peak_s:>10.4f} "
                         f"{d.x_max_m:>10.4f} {cell(d.C_B_paper, 7, 3)} {cell(d.C_V_paper, 8, 2)}") for d in self.drops]
        lines = name_table("drop", f"{'v0 [m/s]':>9} {'v0 from':<11} {'peak [m/s²]':>12} {'t_peak [s]':>10} "
                                   f"{'x_max [m]':>10} {'C_B':>7} {'C_V':>8}", rows)
        if any(not math.isfinite(d.C_V_paper) or not math.isfinite(d.C_B_paper) for d in self.drops):
            lines.append("C_B, C_V per drop: the paper's procedure (§3.3); '-': not defined for that drop (C_V needs "
                         "a peak clearly before point C, v0 ≳ 6 m/s); the global fit below uses every drop")
        for m, src in self.masses():
            lines.append(f"mass: {m:g} kg ({src})")
        if self.result is not None:
            r = self.result
            lines.append(f"global fit: C_B = {format_value(r.values['C_B'], r.stderr['C_B'])}, "
                         f"C_V = {format_value(r.values['C_V'], r.stderr['C_V'])} kg/m³ (rmse {r.rmse:.3g} m/s²)")
        pp = [f"{k} = {self.paper[k]:.4g}" + (f" ± {self.paper[k + '_stderr']:.2g}" if self.paper.get(k + "_stderr")
                                               else "") + f" ({self.paper.get('n_' + k)} drops)"
              for k in ("C_B", "C_V") if self.paper.get(k) is not None]
        lines.append(f"paper procedure: {', '.join(pp) if pp else 'no values (no point C / no peak before C)'}")
        for f, e in self.failures if failures else ():
            lines.append(f"FAILED {e}" if str(e).startswith(str(f)) else f"FAILED {f}: {e}")
        for msg in self.flags:
            lines.append(f"FLAGGED: {msg}")
        for msg in self.warnings:
            lines.append(f"WARNING: {msg}")
        return "\n".join(lines)


def _paper_summary(drops: list[Drop]) -> dict[str, float | None]:
    cb = [d.C_B_paper for d in drops if math.isfinite(d.C_B_paper)]
    cv = [d.C_V_paper for d in drops if math.isfinite(d.C_V_paper)]

    def se(x: list[float]) -> float | None:
        return float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(x) >= 2 else None

    return {"C_B": float(np.mean(cb)) if cb else None, "C_V": float(np.mean(cv)) if cv else None,
            "n_C_B": len(cb), "n_C_V": len(cv), "C_B_stderr": se(cb), "C_V_stderr": se(cv)}


#: bounds of C_B [1] and C_V [kg/m³] in the global fit (a value on one is flagged: fit/flags.py)
#: the global fit's bounds of C_B and C_V: the model's (docs/model.md §3.3), named in the at-bound flag
GLOBAL_BOUNDS: dict[str, tuple[float, float]] = {k: (p.lower, p.upper) for k, p in impact_params().items()
                                                 if k in ("C_B", "C_V")}
ENTRY_OFFSET_MAX_S = 0.010  #: bound of the per-drop entry-time correction of the global fit [s]


#: entry-speed sources whose value the global fit refines per drop (within the source's tolerance): the
#: differentiated barometer, good to ±0.1-0.3 m/s, less than what the wet record pins (∫ a_dec dt = v0); a
#: measured speed (sidecar, the EKF's state) is used as it is, as in the paper's procedure
REFINED_SPEED_SOURCES = ("baro",)
#: entry-speed sources carried by g to the detected entry (the log's state: EKF, barometer): the speed follows
#: an entry-time correction dt[i] as the free fall does, v0 + g dt[i]
CARRIED_SPEED_SOURCES = ("ekf", "baro")


def _speed(d: Drop, v: Mapping[str, float], i: int) -> float:
    """Entry speed of drop ``i`` at the fit's values ``v``: carried by g over ``dt[i]``, refined by ``dv[i]``."""
    carried = d.values.get("g", 9.81) * float(v.get(f"dt[{i}]", 0.0)) if d.v_source in CARRIED_SPEED_SOURCES else 0.0
    return (d.v0_mps + carried) * (1.0 + float(v.get(f"dv[{i}]", 0.0)))


def _global_fit(drops: list[Drop], start: Mapping[str, float], cov_method: str = "cluster",
                fit_C_B: bool = True, entry_offsets: bool = True) -> FitResult:
    """C_B, C_V shared by all drops; optionally one entry-time correction ``dt[i]`` per drop (the model
    starts at ``t_entry + dt[i]``), which absorbs the sub-sample error of the detected entry (a speed the log's
    state gave at the detected entry, :data:`CARRIED_SPEED_SOURCES`, is carried on by ``g dt[i]``: the free
    fall lasts until the corrected entry); and a relative entry-speed correction ``dv[i]`` (``v0 (1 + dv[i])``)
    for a drop whose speed came from the barometer (:data:`REFINED_SPEED_SOURCES`), within its tolerance."""
    model = impact_params()  # C_B and C_V: default, bounds and unit of docs/model.md §3.3
    specs = [replace(model["C_B"], value=float(start.get("C_B", model["C_B"].value)), vary=bool(fit_C_B)),
             model["C_V"].with_value(float(start.get("C_V", model["C_V"].value)))]
    if entry_offsets:
        for i, d in enumerate(drops):
            # at most 10 ms, and no more than a tenth of the window (but two sample periods at least)
            lim = min(ENTRY_OFFSET_MAX_S, max(2.0 / d.rate_hz, 0.1 * float(d.t_s[-1])))
            specs.append(Parameter(f"dt[{i}]", float(np.clip(start.get(f"dt[{i}]", 0.0), -0.9 * lim, 0.9 * lim)),
                                   "s", -lim, lim, doc=f"entry-time correction of drop {d.name}"))
    for i, d in enumerate(drops):
        if d.v_source in REFINED_SPEED_SOURCES:
            tol = SPEED_TOLERANCE[d.v_source]
            specs.append(Parameter(f"dv[{i}]", float(np.clip(start.get(f"dv[{i}]", 0.0), -0.9 * tol, 0.9 * tol)),
                                   "1", -tol, tol, doc=f"relative entry-speed correction of drop {d.name}"))
    names = [s_.name for s_ in specs]

    def one(d: Drop, v: dict[str, float], i: int) -> np.ndarray:
        shift = v.get(f"dt[{i}]", 0.0)
        tm = d.t_s - shift
        out = np.zeros(tm.size)
        wet = tm > 0
        if wet.sum() >= 1:
            sim = d.simulate(v["C_B"], v["C_V"], tm[wet] if wet.sum() > 1 else np.array([tm[wet][0]]),
                             v0=_speed(d, v, i))
            out[wet] = np.nan_to_num(np.asarray(sim.specific_force_mps2, float), nan=0.0)
        r = out - d.f_mps2
        if d.clipped is not None:
            r = np.where(d.clipped, 0.0, r)
        return r if d.excluded is None else np.where(d.excluded, 0.0, r)

    def residual(v: dict[str, float]) -> np.ndarray:
        return np.concatenate([one(d, v, i) for i, d in enumerate(drops)])

    sizes = [d.t_s.size for d in drops]
    sparsity = None
    per_drop = [n for n in names[2:]]  # dt[i], dv[i]: each touches its drop's rows only
    if per_drop:
        n_core = sum(1 for s_ in specs[:2] if s_.vary)
        sparsity = np.zeros((sum(sizes), n_core + len(per_drop)), dtype=np.int8)
        sparsity[:, :n_core] = 1
        starts = np.concatenate([[0], np.cumsum(sizes)])
        for j, n in enumerate(per_drop):
            i = int(n[3:-1])
            sparsity[starts[i]:starts[i + 1], n_core + j] = 1
    x_scale = ({"C_B": 0.1, "C_V": 5.0} | {f"dt[{i}]": 1e-3 for i in range(len(drops))}
               | {f"dv[{i}]": 0.01 for i in range(len(drops))})
    if cov_method == "cluster" and len(drops) < 3:
        cov_method = "hac"  # a cluster-robust covariance needs at least 3 drops
    labels = np.repeat(np.arange(len(drops)), sizes)
    return least_squares_fit(residual, specs, x_scale=x_scale, cov_method=cov_method, ftol=1e-8, xtol=1e-8,
                             gtol=1e-8, trial="impact global fit", jac_sparsity=sparsity, clusters=labels)


def fit_impact(trials: Iterable[Any] | Any, *, defaults: Mapping[str, Any] | None = None, bootstrap: int = 0,
               seed: int = 0, overrides: Mapping[str, Any] | None = None, cov_method: str = "cluster",
               max_depth_m: float | None = None, fit_C_B: bool = True, entry_offsets: bool = True,
               max_time_s: float | None = None, despike: bool = False,
               settings: Mapping[str, Any] | None = None, skip_s: float | None = None) -> ImpactFitReport:
    """Identify C_B and C_V from drops (paper procedure and global least squares).

    Parameters
    ----------
    trials : iterable of Trial, or paths
        Impact trials or files/campaign directories.
    defaults : mapping, optional
        Values used when a trial lacks them: ``mass_kg``, ``nose``, ``cone_half_angle_deg``, ``e_m``,
        ``phi_deg``, ``nose_radius_m``, ``impact_velocity_mps``, ``drop_height_m``.
    bootstrap : int
        Drop-level bootstrap replicates of the global fit (0: none; needs >= 2 drops).
    seed : int
        Bootstrap seed.
    overrides : mapping, optional
        Sidecar keys that win over the files' (when ``trials`` are paths).
    cov_method : {"cluster", "hac", "spectral", "jacobian"}
        Covariance of the global fit. ``"cluster"`` (default; HAC with fewer than 3 drops): cluster-robust
        by drop, so per-drop systematic errors (entry speed, bias) widen the interval; on 20 synthetic
        series of 9 drops its 95 % intervals cover C_B and C_V 95 % of the time (HAC: 65 % / 90 %).
    max_depth_m : float, optional
        End each drop's window at this depth [m] if reached before C (a short conical nose on a
        cylinder: the model's V_S and A_f hold only over the nose).
    fit_C_B : bool
        Fit C_B too (default) or hold it at its model value (0.6, or the start value) -- buoyancy is
        not identifiable from a shallow window.
    entry_offsets : bool
        Give each drop an entry-time correction in the global fit (default), within ±10 ms, at most a
        tenth of its window (at least two sample periods), so that the residual error of the detected
        entry does not bias C_V.
    max_time_s : float, optional
        End each drop's window this long after entry [s] if reached before C.
    despike : bool
        Replace isolated single-sample outliers of the dive-axis signal before the analysis.
    settings : mapping, optional
        Keys that win over every sidecar but are not sidecar-schema keys (``nose = "sphere"``,
        ``nose_radius_m``), e.g. from the command line.
    skip_s : float, optional
        Leave the first ``skip_s`` after each entry out of the global fit (the slamming peak).

    Returns
    -------
    ImpactFitReport
        The drops, the global fit, its bootstrap, the paper procedure's coefficients and the failures.
    """
    skipped: list[tuple[str, str]] = []
    items, failures = as_trials(trials, "impact", overrides, skipped)
    drops: list[Drop] = []
    for trial in items:
        try:
            ok, bad = prepare_drops(trial, defaults, max_depth_m, max_time_s, despike, settings, skip_s)
        except SuwaveError as exc:
            failures.append((str(trial.path), exc))
            continue
        drops.extend(ok)
        failures.extend(bad)
    paper = _paper_summary(drops)
    result = boot = None
    if drops:
        start = {"C_B": paper["C_B"] if paper["C_B"] and 0 < paper["C_B"] < 10 else 0.6,
                 "C_V": paper["C_V"] if paper["C_V"] and 0 < paper["C_V"] < 1e4 else 50.0}
        if not fit_C_B:
            start["C_B"] = drops[0].values["C_B"]
        result = _global_fit(drops, start, cov_method, fit_C_B, entry_offsets)
        if bootstrap and len(drops) >= 2:
            core = {k: result.values[k] for k in ("C_B", "C_V")}
            boot = trial_bootstrap(lambda sub: {k: _global_fit(sub, core, cov_method, fit_C_B, entry_offsets).values[k]
                                                for k in ("C_B", "C_V") if k != "C_B" or fit_C_B},
                                   drops, n_boot=int(bootstrap), seed=seed,
                                   point={k: v for k, v in core.items() if k != "C_B" or fit_C_B})
    warns = fit_warnings(result, paper)
    defaulted = sorted({d.name for d in drops if d.mass_source == MASS_DEFAULT_SOURCE})
    if defaulted and any(d.geometry != "wedge" for d in drops if d.name in defaulted):
        warns.append(f"mass {drops[0].values['m']:g} kg is the SUWAVE's (docs/model.md default) for a "
                     f"{'/'.join(sorted({d.geometry for d in drops}))} nose: give the body's mass_kg in a sidecar "
                     "or --mass (C_B and C_V scale with it)")
    return ImpactFitReport(drops, result, boot, paper, failures, warns, skipped, len(items),
                           fit_flags(result, drops, GLOBAL_BOUNDS))


#: the model gates (``validate``): the global C_B, C_V against the baseline, the global RMS residual
PROCEDURE = Procedure(fit_impact, False, "rmse_mps2", "max_rms_impact_mps2",
                      "global impact fit RMS residual {value:.3f} m/s^2 (limit {limit:g})", "m/s^2")
