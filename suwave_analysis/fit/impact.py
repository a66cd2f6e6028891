"""Water-impact identification (docs/model.md §3.3): C_B and C_V from drop accelerometers.

For every drop (a file, or each drop table of a multi-drop ``.mat``):

1. **Axis**: the specific force along ``decel_axis`` (sidecar, default ``+x``): the axis that reads
   positive while the wing decelerates.
2. **Free fall and bias**: the last segment before the impact where the specific-force magnitude
   stays below 2 m/s² (:func:`~suwave_analysis.signals.events.detect_free_fall`); the mean of the
   dive-axis reading over it (20 ms trimmed at each end) is the accelerometer bias, subtracted.
3. **Entry**: :func:`~suwave_analysis.signals.events.detect_water_entry` after that segment
   (sub-sample, back-extrapolated rise). No free fall or no rise: the drop is refused.
4. **Entry speed**: the sidecar's ``impact_velocity_mps``; else ``g·(t_entry − t_release)`` from a
   free fall of at least 0.2 s; else ``sqrt(2 g drop_height_m)``; else the drop is refused, naming
   what is missing. (Air drag during the fall is neglected in both estimates.)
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
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import FitError, SuwaveError
from ..models.impact import GEOMETRIES, ImpactModel, sphere_volume_area
from ..signals.despike import despike as _despike
from ..signals.events import detect_free_fall, detect_peak, detect_water_entry, detect_zero_crossing, robust_std
from ..units import G, RHO_WATER
from .bootstrap import BootstrapResult, trial_bootstrap
from .engine import FitResult, ParamSpec, least_squares_fit
from .impact_checks import first_event_end, fit_flags, fit_warnings
from .trials import as_trials, failure_dict, name_table

__all__ = ["Drop", "ImpactFitReport", "fit_impact", "prepare_drops", "drop_from_arrays", "paper_coefficients",
           "first_event_end",
           "FREE_FALL_THRESHOLD", "MIN_FREE_FALL_FOR_SPEED_S"]

FREE_FALL_THRESHOLD = 2.0  #: |specific force| below this is free fall [m/s^2]
MIN_FREE_FALL_FOR_SPEED_S = 0.2  #: shortest free fall from which the entry speed is estimated [s]
_TRIM_S = 0.02
_AXES = {"x": "a_x", "y": "a_y", "z": "a_z"}


def _volume_area(geometry: str, values: Mapping[str, float]):
    if geometry == "sphere":
        R = float(values["R_nose"])
        return (lambda x: sphere_volume_area(x, R)[0]), (lambda x: sphere_volume_area(x, R)[1])
    if geometry == "cone":
        k = math.pi * math.tan(values["cone_half_angle"]) ** 2
        return (lambda x: k * np.asarray(x) ** 3 / 3.0), (lambda x: k * np.asarray(x) ** 2)
    K = values["e"] * math.tan(values["phi"])
    return (lambda x: K * np.asarray(x) ** 2), (lambda x: 2.0 * K * np.asarray(x))


def paper_coefficients(geometry: str, values: Mapping[str, float], a_C: float, x_C: float, a_A: float, x_A: float,
                       v_A: float) -> tuple[float, float]:
    """C_B at point C and C_V at the peak A (docs/model.md §3.3; NaN C_V when ``v_A`` is 0)."""
    V_S, A_f = _volume_area(geometry, values)
    m, rho, g = values["m"], values.get("rho", RHO_WATER), values.get("g", G)
    C_B = m * (a_C + g) / (rho * g * float(V_S(x_C)))
    denom = float(A_f(x_A)) * v_A ** 2
    C_V = (m * (a_A + g) - C_B * rho * g * float(V_S(x_A))) / denom if denom > 0 else math.nan
    return float(C_B), float(C_V)


@dataclass
class Drop:
    """One drop, prepared for the fits.

    Attributes
    ----------
    file, name : str
        Source file and drop name (``stem`` or ``stem/variable`` for a multi-drop file).
    geometry : str
        ``"wedge"``, ``"cone"`` or ``"sphere"``.
    values : dict
        Fixed model values (m, e, phi, cone_half_angle, R_nose, rho, g).
    t_entry_s : float
        Entry time in the file's clock [s].
    v0_mps : float
        Entry speed [m/s]; ``v_source`` says where it came from.
    bias_mps2 : float
        Removed accelerometer bias along the dive axis [m/s²].
    t_s : ndarray
        Time from entry [s] of the samples from entry to C.
    f_mps2, a_dec_mps2, v_mps, x_m : ndarray
        Bias-corrected specific force, deceleration, velocity and depth on ``t_s``.
    t_C_s, x_max_m, a_C_mps2 : float
        Point C (v = 0): time from entry, depth, deceleration.
    t_peak_s, peak_decel_mps2, x_peak_m, v_peak_mps : float
        Point A.
    plateau_mps2 : float or None
        Point B (docs/model.md §3.2), when A comes before C.
    C_B_paper, C_V_paper : float
        Paper procedure on this drop (C_V NaN when A is C).
    """

    file: str
    name: str
    geometry: str
    values: dict[str, float]
    t_entry_s: float
    v0_mps: float
    v_source: str
    bias_mps2: float
    t_s: np.ndarray = field(repr=False)
    f_mps2: np.ndarray = field(repr=False)
    a_dec_mps2: np.ndarray = field(repr=False)
    v_mps: np.ndarray = field(repr=False)
    x_m: np.ndarray = field(repr=False)
    t_C_s: float = math.nan
    x_max_m: float = math.nan
    a_C_mps2: float = math.nan
    t_peak_s: float = math.nan
    peak_decel_mps2: float = math.nan
    x_peak_m: float = math.nan
    v_peak_mps: float = math.nan
    plateau_mps2: float | None = None
    C_B_paper: float = math.nan
    C_V_paper: float = math.nan
    rate_hz: float = math.nan
    notes: list[str] = field(default_factory=list)
    clipped: np.ndarray | None = field(default=None, repr=False)
    excluded: np.ndarray | None = field(default=None, repr=False)
    mass_source: str = "model default"

    @property
    def n_clipped(self) -> int:
        """Samples of the window at the sensor's range limit (left out of the global fit)."""
        return 0 if self.clipped is None else int(np.count_nonzero(self.clipped))

    def model(self) -> ImpactModel:
        return ImpactModel(geometry=self.geometry)

    def simulate(self, C_B: float, C_V: float, t_s: np.ndarray | None = None):
        """The model's response to this drop's entry speed with the given coefficients."""
        t = self.t_s if t_s is None else np.asarray(t_s, float)
        vals = dict(self.values, C_B=C_B, C_V=C_V)
        return self.model().simulate(vals, v0=self.v0_mps, t_end=float(max(t[-1], 1e-4)), t_eval=t)

    def to_dict(self) -> dict[str, Any]:
        return {"file": self.file, "name": self.name, "impact_velocity_mps": self.v0_mps,
                "velocity_source": self.v_source, "peak_decel_mps2": self.peak_decel_mps2,
                "t_peak_s": self.t_peak_s, "plateau_mps2": self.plateau_mps2, "max_depth_m": self.x_max_m,
                "t_C_s": self.t_C_s, "a_C_mps2": self.a_C_mps2, "t_entry_s": self.t_entry_s,
                "bias_mps2": self.bias_mps2, "geometry": self.geometry, "mass_kg": self.values["m"],
                "mass_source": self.mass_source,
                "C_B_paper": self.C_B_paper, "C_V_paper": self.C_V_paper, "rate_hz": self.rate_hz,
                "clipped_samples": self.n_clipped, "notes": list(self.notes)}


def _cumtrapz(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def drop_from_arrays(t_s: np.ndarray, f_axis_mps2: np.ndarray, *, name: str, file: str = "",
                     magnitude_mps2: np.ndarray | None = None, config: Mapping[str, Any] | None = None,
                     defaults: Mapping[str, Any] | None = None, max_depth_m: float | None = None,
                     max_time_s: float | None = None, despike: bool = False, skip_s: float | None = None,
                     references: Iterable[tuple[str, np.ndarray, np.ndarray]] = ()) -> Drop:
    """Prepare one drop from its dive-axis specific force (steps 2-6 of the module docstring).

    Parameters
    ----------
    t_s : ndarray
        Time [s].
    f_axis_mps2 : ndarray
        Specific force along the dive axis [m/s²] (positive while decelerating).
    name, file : str
        For messages and tables.
    magnitude_mps2 : ndarray, optional
        Specific-force magnitude (all axes) for the free-fall test (default ``|f_axis|``).
    config : mapping, optional
        Trial keys: ``impact_velocity_mps``, ``drop_height_m``, ``mass_kg``, ``e_m``, ``phi_deg``, ``nose``,
        ``cone_half_angle_deg``, ``nose_radius_m`` (sphere), ``accel_range_g`` (samples at the range are
        clipped; without it a flat top of the record is taken as clipping).
    defaults : mapping, optional
        Same keys, used when ``config`` lacks them (command-line defaults).
    max_depth_m : float, optional
        End the analysis window where the depth reaches this [m] (e.g. the length of a conical nose,
        beyond which V_S and A_f no longer describe the body) if that comes before point C.
    max_time_s : float, optional
        End the analysis window this long after entry [s] if that comes before point C (e.g. before the
        body is arrested at the end of the tank).
    despike : bool
        Replace isolated single-sample outliers of ``f_axis_mps2`` first (the count is noted).
    skip_s : float, optional
        Leave the first ``skip_s`` after entry [s] out of the global fit (a mask: the kinematics are still
        integrated through them), e.g. the slamming peak of a blunt nose, which Eq. 12 has no term for.
    references : iterable of (name, t_s, magnitude_mps2)
        Other accelerometers of the same recording (same clock), tried in order for the free-fall window
        when ``f_axis_mps2`` shows none (e.g. a DC channel next to a piezoresistive one).
    """
    cfg = dict(defaults or {})
    cfg.update({k: v for k, v in (config or {}).items() if v is not None})
    t = np.asarray(t_s, float)
    f = np.asarray(f_axis_mps2, float)
    ok = np.isfinite(t) & np.isfinite(f)
    t, f = t[ok], f[ok]
    mag = np.abs(f) if magnitude_mps2 is None else np.asarray(magnitude_mps2, float)[ok]
    if t.size < 20:
        raise FitError(f"{name}: {t.size} accelerometer samples; expected a drop recording", trial=name)
    rate = 1.0 / float(np.median(np.diff(t)))
    notes: list[str] = []
    if despike:
        f_clean, spikes = _despike(f)
        if spikes.any():
            if magnitude_mps2 is not None:
                mag = np.where(spikes, np.abs(f_clean) * mag / np.maximum(np.abs(f), 1e-12), mag)
            else:
                mag = np.abs(f_clean)
            f = f_clean
        notes.append(f"despike: {int(spikes.sum())} isolated sample(s) replaced by the running median")

    geometry = str(cfg.get("nose", "wedge"))
    if geometry not in GEOMETRIES:
        raise FitError(f"{name}: nose = {geometry!r}; expected one of {', '.join(map(repr, GEOMETRIES))}",
                       trial=name)
    vals = ImpactModel(geometry=geometry).params().valuesdict()
    if "mass_kg" in cfg:
        vals["m"] = float(cfg["mass_kg"])
    if "e_m" in cfg:
        vals["e"] = float(cfg["e_m"])
    if "phi_deg" in cfg:
        vals["phi"] = math.radians(float(cfg["phi_deg"]))
    if "cone_half_angle_deg" in cfg:
        vals["cone_half_angle"] = math.radians(float(cfg["cone_half_angle_deg"]))
    for k, v in dict(cfg.get("vehicle", {}) or {}).items():
        if k in vals and k not in ("C_B", "C_V"):
            vals[k] = float(v)
    if cfg.get("nose_radius_m") is not None:
        vals["R_nose"] = float(cfg["nose_radius_m"])
    if not vals["R_nose"] > 0:
        raise FitError(f"{name}: nose radius {vals['R_nose']} m; expected > 0", trial=name)
    g = vals["g"]

    # the impact is the largest reading; the free fall is the last quiet segment before it
    i_peak = int(np.argmax(f))
    falls = [e for e in detect_free_fall(t, mag, threshold=FREE_FALL_THRESHOLD, min_duration_s=0.03)
             if e.t_s < t[i_peak]]
    ref_used = None
    if not falls:
        for ref_name, t_ref, mag_ref in references:
            t_ref, mag_ref = np.asarray(t_ref, float), np.asarray(mag_ref, float)
            good = np.isfinite(t_ref) & np.isfinite(mag_ref)
            if good.sum() < 20:
                continue
            falls = [e for e in detect_free_fall(t_ref[good], mag_ref[good], threshold=FREE_FALL_THRESHOLD,
                                                 min_duration_s=0.03)
                     if e.t_s < t[i_peak] and np.count_nonzero((t >= e.t_s) & (t <= e.t_end_s)) >= 5]
            if falls:
                ref_used = ref_name
                break
    if not falls:
        tried = "".join(f", nor in {r[0]!r}" for r in references)
        raise FitError(f"{name}: no detectable water entry: no free-fall segment (|f| < {FREE_FALL_THRESHOLD} m/s² "
                       f"for >= 0.03 s) before the largest reading at t = {t[i_peak]:.4g} s{tried}", trial=name)
    ff = falls[-1]
    quiet = (t >= ff.t_s + _TRIM_S) & (t <= ff.t_end_s - _TRIM_S)
    if quiet.sum() < 5:
        quiet = (t >= ff.t_s) & (t <= ff.t_end_s)
    bias = float(np.mean(f[quiet]))
    if ref_used is not None:
        notes.append(f"free fall {ff.t_s:.4f}-{ff.t_end_s:.4f} s found on {ref_used!r} (none on this channel); "
                     f"bias {bias:.4g} m/s² is this channel's mean over it")
    noise = max(robust_std(f[quiet]), float(np.std(f[quiet])), 1e-6)
    fc = f - bias
    entry = detect_water_entry(t, fc, t_from_s=ff.t_s + 0.5 * (ff.t_end_s - ff.t_s), noise=noise,
                               threshold=max(8.0 * noise, 0.5))
    if entry is None or entry.t_s > t[i_peak]:
        raise FitError(f"{name}: no detectable water entry after the free fall ending at t = {ff.t_end_s:.4g} s "
                       "(the specific force never rises out of the free-fall noise)", trial=name)
    t_e = entry.t_s

    ff_dur = t_e - ff.t_s
    if cfg.get("impact_velocity_mps") is not None:
        v0, src = float(cfg["impact_velocity_mps"]), "sidecar"
    elif ff_dur >= MIN_FREE_FALL_FOR_SPEED_S:
        v0, src = g * ff_dur, "free_fall"
        notes.append(f"entry speed from {ff_dur:.3f} s of free fall")
    elif cfg.get("drop_height_m") is not None:
        v0, src = math.sqrt(2.0 * g * float(cfg["drop_height_m"])), "drop_height"
    else:
        raise FitError(f"{name}: impact velocity missing: no impact_velocity_mps in the sidecar, the free fall "
                       f"before entry lasts {ff_dur:.3f} s (< {MIN_FREE_FALL_FOR_SPEED_S} s needed) and no "
                       "drop_height_m is given", trial=name)
    if not v0 > 0:
        raise FitError(f"{name}: impact velocity {v0} m/s; expected > 0", trial=name)

    # integrate from the entry (first point exactly at t_e)
    j = int(np.searchsorted(t, t_e, side="right"))
    tt = np.concatenate([[t_e], t[j:]])
    f0 = float(np.interp(t_e, t, fc))
    ff_ = np.concatenate([[f0], fc[j:]])
    a_dec = ff_ - g
    v = v0 - _cumtrapz(tt, a_dec)
    C = detect_zero_crossing(tt, v, direction="down")
    x = _cumtrapz(tt, v)
    deep = None
    limit_note = ""
    # the window never goes past the end of the FIRST water-entry event (a second impact, the arrest)
    event = first_event_end(tt, ff_, g=g, noise=noise)
    if max_depth_m is not None:
        hits = np.flatnonzero(x >= max_depth_m)
        if hits.size and (C is None or hits[0] < C.index):
            deep = int(hits[0])
            limit_note = f"the depth limit {max_depth_m:g} m"
    if max_time_s is not None:
        hits = np.flatnonzero(tt - t_e >= max_time_s)
        if hits.size and (C is None or hits[0] < C.index) and (deep is None or hits[0] < deep):
            deep = int(hits[0])
            limit_note = f"the time limit {max_time_s:g} s"
    if event is not None and (C is None or event[0] < C.index) and (deep is None or event[0] < deep):
        k_ev, why = event
        if max_depth_m is None and max_time_s is None:
            raise FitError(f"{name}: no point C inside the first water-entry event: it ends {tt[k_ev] - t_e:.4g} s "
                           f"after entry ({why}) with the integrated velocity still {v[k_ev]:.3g} m/s (v0 = "
                           f"{v0:.3g} m/s); expected v = 0 before it. To analyse the entry alone, pass --max-depth "
                           "(e.g. the nose length) or --max-time", trial=name)
        deep = max(int(k_ev), 1)
        limit_note = f"the end of the first water-entry event ({why})"
    if C is None and deep is None:
        raise FitError(f"{name}: the integrated velocity never reaches 0 (no point C) after entry at "
                       f"t = {t_e:.4g} s with v0 = {v0:.3g} m/s; expected the dive to stop in the record", trial=name)
    if deep is not None:
        # window ends at the depth limit: no point C in it
        iC = deep + 1
        t_C = math.nan
        a_C = x_C = math.nan
        ts, fs_, ad, vs, xs = tt[:iC] - t_e, ff_[:iC], a_dec[:iC], v[:iC], x[:iC]
        notes.append(f"window ends at {limit_note} (t = {ts[-1]:.4g} s after entry, depth {xs[-1]:.4g} m), before C")
    else:
        iC = C.index
        t_C = C.t_s
        a_C = float(np.interp(t_C, tt, a_dec))
        x_C = float(np.interp(t_C, tt, x))
        ts, fs_, ad, vs, xs = tt[:iC] - t_e, ff_[:iC], a_dec[:iC], v[:iC], x[:iC]
        ts = np.append(ts, t_C - t_e)
        fs_ = np.append(fs_, a_C + g)
        ad = np.append(ad, a_C)
        vs = np.append(vs, 0.0)
        xs = np.append(xs, x_C)
    if ts.size < 8:
        raise FitError(f"{name}: only {ts.size} samples from entry to point C; expected at least 8", trial=name)
    pk = detect_peak(ts, ad)
    t_A, a_A = pk.t_s, pk.level
    x_A = float(np.interp(t_A, ts, xs))
    v_A = float(np.interp(t_A, ts, vs))
    t_Cr = t_C - t_e if math.isfinite(t_C) else math.nan
    plateau = None
    if v_A >= 0.25 * v0 and math.isfinite(t_Cr):
        lo, hi = t_A + 0.25 * (t_Cr - t_A), t_A + 0.75 * (t_Cr - t_A)
        sel = (ts >= lo) & (ts <= hi)
        plateau = float(np.median(ad[sel])) if sel.any() else None
    if math.isfinite(t_Cr):
        C_B, C_V = paper_coefficients(geometry, vals, a_C, x_C, a_A, x_A, v_A if v_A >= 0.25 * v0 else 0.0)
    else:
        # no point C in the window: C_V at the peak with the model's C_B (buoyancy is small there)
        C_B = C_V = math.nan
        V_S, A_f = _volume_area(geometry, vals)
        denom = float(A_f(x_A)) * v_A ** 2
        if denom > 0 and v_A >= 0.25 * v0:
            C_V = float((vals["m"] * (a_A + g) - vals["C_B"] * vals["rho"] * g * float(V_S(x_A))) / denom)
            notes.append(f"C_V at the peak with C_B = {vals['C_B']:g} (no point C in the window)")
    # samples at the sensor's range limit: the kinematics through them are wrong, the fit leaves them out
    clip_level = None
    if cfg.get("accel_range_g") is not None:
        clip_level = 0.999 * float(cfg["accel_range_g"]) * 9.80665
    else:
        top = float(np.max(np.abs(f)))
        at_top = np.abs(np.abs(f) - top) <= 1e-9 * max(top, 1.0)
        if np.count_nonzero(at_top[1:] & at_top[:-1]) >= 2:  # a flat top: clipped
            clip_level = top * (1 - 1e-9)
    clipped = None
    if clip_level is not None:
        raw_win = np.interp(ts + t_e, t, np.abs(f))
        clipped = raw_win >= clip_level
        if clipped.any():
            # the integrated kinematics are wrong from the first clipped sample on: the window ends there
            k = int(np.argmax(clipped))
            if k < 8:
                raise FitError(f"{name}: the accelerometer clips {k} samples after entry (at {clip_level:.4g} m/s²); "
                               "expected at least 8 clean samples", trial=name)
            notes.append(f"{int(clipped.sum())} samples clipped at the sensor range ({clip_level:.4g} m/s²): the "
                         f"window ends at the first one ({ts[k]:.4g} s after entry); no paper-procedure values")
            ts, fs_, ad, vs, xs = ts[:k], fs_[:k], ad[:k], vs[:k], xs[:k]
            clipped = clipped[:k]
            C_B = C_V = math.nan
            t_Cr = a_C = math.nan
            x_C = float(xs[-1])
            plateau = None
    excluded = None
    if skip_s:
        excluded = ts < float(skip_s)
        if np.count_nonzero(~excluded) < 8:
            raise FitError(f"{name}: only {int(np.count_nonzero(~excluded))} samples after the skipped first "
                           f"{skip_s:g} s of the window; expected at least 8", trial=name)
        notes.append(f"the first {skip_s:g} s after entry ({int(excluded.sum())} samples) are left out of the "
                     "global fit")
    return Drop(file=file or name, name=name, geometry=geometry, values=vals, t_entry_s=float(t_e), v0_mps=float(v0),
                v_source=src, bias_mps2=bias, t_s=ts, f_mps2=fs_, a_dec_mps2=ad, v_mps=vs, x_m=xs, t_C_s=float(t_Cr),
                x_max_m=x_C if math.isfinite(x_C) else float(xs[-1]), a_C_mps2=a_C, t_peak_s=float(t_A),
                peak_decel_mps2=float(a_A), x_peak_m=x_A,
                v_peak_mps=v_A, plateau_mps2=plateau, C_B_paper=C_B, C_V_paper=C_V, rate_hz=rate, notes=notes,
                clipped=clipped, excluded=excluded)


def _accel_tables(trial: Any) -> list[Any]:
    rec = trial.recording
    tabs = [t for t in rec.tables.values() if t.meta.get("sensor") == "accel" or
            {"a_x", "a_y", "a_z"} & set(t.columns)]
    if "accel" in rec.tables:
        return [rec.tables["accel"]]
    if not tabs:
        raise FitError(f"{trial.path}: no accelerometer table (columns a_x, a_y, a_z); found tables "
                       f"{', '.join(rec.tables) or 'none'}", trial=str(trial.path))
    return tabs


def _reference_tables(trial: Any, used: list[Any]) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Other accelerometer tables of the recording as (name, t_s, magnitude) for the free-fall window."""
    out = []
    for tab in trial.recording.tables.values():
        if any(tab is u for u in used) or not {"a_x", "a_y", "a_z"} <= set(tab.columns):
            continue
        mag = np.sqrt(sum(np.square(np.asarray(tab.columns[c], float)) for c in ("a_x", "a_y", "a_z")))
        out.append((tab.name, np.asarray(tab.t_s, float), mag))
    return out


def prepare_drops(trial: Any, defaults: Mapping[str, Any] | None = None, max_depth_m: float | None = None,
                  max_time_s: float | None = None, despike: bool = False, settings: Mapping[str, Any] | None = None,
                  skip_s: float | None = None) -> tuple[list[Drop], list[tuple[str, SuwaveError]]]:
    """Every drop of one trial (one per accelerometer table), and the drops that failed.

    ``settings`` (e.g. ``nose``, ``nose_radius_m`` from the command line) win over the sidecar's keys.
    """
    axis = str(trial.get("decel_axis", "+x") or "+x").strip().lower()
    sign = -1.0 if axis.startswith("-") else 1.0
    col = _AXES.get(axis[-1])
    cfg = {k: trial.get(k) for k in ("impact_velocity_mps", "drop_height_m", "mass_kg", "e_m", "phi_deg", "nose",
                                     "cone_half_angle_deg", "nose_radius_m", "accel_range_g")}
    cfg = {k: v for k, v in cfg.items() if v is not None}
    # the sidecar's mass_kg is always resolved (docs/model.md default 0.584); an explicit default wins over it
    if defaults and "mass_kg" in defaults and getattr(trial, "sources", {}).get("mass_kg", "default") == "default":
        cfg.pop("mass_kg", None)
    msrc = str(getattr(trial, "sources", {}).get("mass_kg", "default"))
    if defaults and "mass_kg" in defaults and msrc == "default":
        mass_source = "defaults argument"
    elif msrc == "default":
        mass_source = MASS_DEFAULT_SOURCE
    elif msrc == "override":
        mass_source = "command line"
    else:
        mass_source = msrc  # "sidecar:<path>" or "campaign:<path>"
    if getattr(trial, "vehicle", None):
        cfg["vehicle"] = dict(trial.vehicle)
        if "m" in trial.vehicle:
            mass_source = str(trial.sources.get("vehicle.m", "sidecar")) + " [vehicle] m"
    cfg.update({k: v for k, v in (settings or {}).items() if v is not None})
    tabs = _accel_tables(trial)
    refs = _reference_tables(trial, tabs) if len(tabs) == 1 else []
    drops, failed = [], []
    for tab in tabs:
        name = trial.name if len(tabs) == 1 else f"{trial.name}/{tab.name}"
        where = str(trial.path) if len(tabs) == 1 else f"{trial.path}#{tab.name}"
        try:
            if col not in tab.columns:
                raise FitError(f"{name}: decel_axis {axis!r} needs column {col!r}; found {', '.join(tab.columns)}",
                               trial=name)
            cols = [tab.columns[c] for c in ("a_x", "a_y", "a_z") if c in tab.columns]
            mag = np.sqrt(np.sum(np.square(np.asarray(cols, float)), axis=0))
            drop = drop_from_arrays(tab.t_s, sign * np.asarray(tab.columns[col], float), name=name,
                                    file=where, magnitude_mps2=mag, config=cfg, defaults=defaults,
                                    max_depth_m=max_depth_m, max_time_s=max_time_s, despike=despike,
                                    skip_s=skip_s, references=refs)
            drop.mass_source = mass_source
            drops.append(drop)
        except SuwaveError as exc:
            failed.append((where, exc))
    return drops, failed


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

    def param(self, name: str) -> dict[str, Any] | None:
        return None if self.result is None else self.result.param(name)

    def to_dict(self) -> dict[str, Any]:
        """The ``suwave fit impact --json`` document."""
        out: dict[str, Any] = {"C_B": self.param("C_B"), "C_V": self.param("C_V"),
                               "paper_procedure": dict(self.paper),
                               "drops": [d.to_dict() | {"entry_offset_s": self.entry_offset_s(i)}
                                         for i, d in enumerate(self.drops)],
                               "failures": [failure_dict(f, e) for f, e in self.failures],
                               "warnings": list(self.warnings), "flags": list(self.flags),
                               "mass": [{"mass_kg": m, "source": src} for m, src in self.masses()]}
        if self.result is not None:
            out["fit"] = {"rmse_mps2": self.result.rmse, "n": self.result.n, "success": self.result.success,
                          "cov_method": self.result.cov_method, "message": self.result.message}
        if self.bootstrap is not None:
            out["bootstrap"] = self.bootstrap.to_dict()
        return out

    def to_pandas(self):
        """The per-drop table as a DataFrame."""
        import pandas as pd

        return pd.DataFrame([d.to_dict() for d in self.drops])

    def __str__(self) -> str:
        from .report import format_value

        rows = [(d.name, f"{d.v0_mps:>9.3f} {d.peak_decel_mps2:>12.2f} {d.t_peak_s:>10.4f} "
                         f"{d.x_max_m:>10.4f} {d.C_B_paper:>7.3f} {d.C_V_paper:>8.2f}") for d in self.drops]
        lines = name_table("drop", f"{'v0 [m/s]':>9} {'peak [m/s²]':>12} {'t_peak [s]':>10} {'x_max [m]':>10} "
                                   f"{'C_B':>7} {'C_V':>8}", rows)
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
        for f, e in self.failures:
            lines.append(f"FAILED {f}: {e}")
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


MASS_DEFAULT_SOURCE = "docs/model.md default: the SUWAVE's mass"
#: bounds of C_B [1] and C_V [kg/m³] in the global fit (a value on one is flagged: fit/flags.py)
GLOBAL_BOUNDS: dict[str, tuple[float, float]] = {"C_B": (0.0, 10.0), "C_V": (0.0, 1e4)}
ENTRY_OFFSET_MAX_S = 0.010  #: bound of the per-drop entry-time correction of the global fit [s]


def _global_fit(drops: list[Drop], start: Mapping[str, float], cov_method: str = "cluster",
                fit_C_B: bool = True, entry_offsets: bool = True) -> FitResult:
    """C_B, C_V shared by all drops; optionally one entry-time correction ``dt[i]`` per drop (the model
    starts at ``t_entry + dt[i]``), which absorbs the sub-sample error of the detected entry."""
    specs = [ParamSpec("C_B", float(start.get("C_B", 0.6)), *GLOBAL_BOUNDS["C_B"], bool(fit_C_B), "1"),
             ParamSpec("C_V", float(start.get("C_V", 50.0)), *GLOBAL_BOUNDS["C_V"], True, "kg/m^3")]
    if entry_offsets:
        for i, d in enumerate(drops):
            # at most 10 ms, and no more than a tenth of the window (but two sample periods at least)
            lim = min(ENTRY_OFFSET_MAX_S, max(2.0 / d.rate_hz, 0.1 * float(d.t_s[-1])))
            specs.append(ParamSpec(f"dt[{i}]", float(np.clip(start.get(f"dt[{i}]", 0.0), -0.9 * lim, 0.9 * lim)),
                                   -lim, lim, True, "s"))

    def one(d: Drop, v: dict[str, float], i: int) -> np.ndarray:
        shift = v.get(f"dt[{i}]", 0.0)
        tm = d.t_s - shift
        out = np.zeros(tm.size)
        wet = tm > 0
        if wet.sum() >= 1:
            sim = d.simulate(v["C_B"], v["C_V"], tm[wet] if wet.sum() > 1 else np.array([tm[wet][0]]))
            out[wet] = np.nan_to_num(np.asarray(sim.specific_force_mps2, float), nan=0.0)
        r = out - d.f_mps2
        if d.clipped is not None:
            r = np.where(d.clipped, 0.0, r)
        return r if d.excluded is None else np.where(d.excluded, 0.0, r)

    def residual(v: dict[str, float]) -> np.ndarray:
        return np.concatenate([one(d, v, i) for i, d in enumerate(drops)])

    sizes = [d.t_s.size for d in drops]
    sparsity = None
    if entry_offsets:
        n_core = sum(1 for s_ in specs[:2] if s_.vary)
        sparsity = np.zeros((sum(sizes), n_core + len(drops)), dtype=np.int8)
        sparsity[:, :n_core] = 1
        row = 0
        for i, n in enumerate(sizes):
            sparsity[row:row + n, n_core + i] = 1
            row += n
    x_scale = {"C_B": 0.1, "C_V": 5.0} | {f"dt[{i}]": 1e-3 for i in range(len(drops))}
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
