"""One drop prepared for the impact fits (docs/model.md §3.3): steps 5-6 of ``fit.impact``.

The drop's preprocessing (tables, axis, free fall and bias, entry, entry speed, sidecar keys in SI) is
the kind's, :mod:`suwave_analysis.kinds.impact`, shared with ``compare`` and ``diagnose``; this module
adds the paper procedure's window (entry to point C, or a depth, time or event limit), the clipping
rule and the characteristic points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import FitError, SuwaveError
from ..data import sampling_rate
from ..ingest.campaign import Trial
from ..kinds.base import config_values
from ..kinds.impact import (CONFIG_PARAMS, FREE_FALL_MIN_S, FREE_FALL_THRESHOLD, accel_tables, dive_axis, entry_speed,
                            find_entry, find_free_fall, integrate_depth, log_state, reference_tables)
from ..models.impact import GEOMETRIES, ImpactModel
from ..signals.despike import despike as _despike
from ..signals.events import detect_peak, detect_zero_crossing
from ..units import G, RHO_WATER
from .impact_checks import first_event_end

__all__ = ["Drop", "drop_from_arrays", "prepare_drops", "paper_coefficients", "MASS_DEFAULT_SOURCE"]

MASS_DEFAULT_SOURCE = "docs/model.md default: the SUWAVE's mass"
MIN_WINDOW_SAMPLES = 8  #: fewest samples from entry to the end of the window


def paper_coefficients(geometry: str, values: Mapping[str, float], a_C: float, x_C: float, a_A: float, x_A: float,
                       v_A: float) -> tuple[float, float]:
    """C_B at point C and C_V at the peak A (docs/model.md §3.3; NaN C_V when ``v_A`` is 0)."""
    nose = ImpactModel(geometry=geometry)
    (V_C, V_A), (_, A_A) = nose.volume_area(values, [x_C, x_A])
    m, rho, g = values["m"], values.get("rho", RHO_WATER), values.get("g", G)
    C_B = m * (a_C + g) / (rho * g * float(V_C))
    denom = float(A_A) * v_A ** 2
    C_V = (m * (a_A + g) - C_B * rho * g * float(V_A)) / denom if denom > 0 else math.nan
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
    free_fall_s: tuple[float, float] | None = None

    @property
    def n_clipped(self) -> int:
        """Samples of the window at the sensor's range limit (left out of the global fit)."""
        return 0 if self.clipped is None else int(np.count_nonzero(self.clipped))

    def model(self) -> ImpactModel:
        """The impact model of this drop's nose geometry."""
        return ImpactModel(geometry=self.geometry)

    def simulate(self, C_B: float, C_V: float, t_s: np.ndarray | None = None, v0: float | None = None):
        """The model's response to this drop's entry speed (or ``v0`` [m/s]) with the given coefficients."""
        t = self.t_s if t_s is None else np.asarray(t_s, float)
        vals = dict(self.values, C_B=C_B, C_V=C_V)
        return self.model().simulate(vals, v0=self.v0_mps if v0 is None else float(v0), t_end=float(max(t[-1], 1e-4)),
                                     t_eval=t)

    def to_dict(self) -> dict[str, Any]:
        """The drop's measured quantities and settings as a JSON-ready dict."""
        return {"file": self.file, "name": self.name, "impact_velocity_mps": self.v0_mps,
                "velocity_source": self.v_source, "v0_source": self.v_source, "peak_decel_mps2": self.peak_decel_mps2,
                "t_peak_s": self.t_peak_s, "plateau_mps2": self.plateau_mps2, "max_depth_m": self.x_max_m,
                "t_C_s": self.t_C_s, "a_C_mps2": self.a_C_mps2, "t_entry_s": self.t_entry_s,
                "bias_mps2": self.bias_mps2, "geometry": self.geometry, "mass_kg": self.values["m"],
                "mass_source": self.mass_source,
                "C_B_paper": self.C_B_paper, "C_V_paper": self.C_V_paper, "rate_hz": self.rate_hz,
                "clipped_samples": self.n_clipped, "notes": list(self.notes)}



def _drop_values(cfg: Mapping[str, Any], settings: Mapping[str, Any], name: str) -> tuple[str, dict[str, float]]:
    """Nose and model values: the model's defaults < the sidecar's keys < ``[vehicle]`` < ``settings``."""
    geometry = str(cfg.get("nose", "wedge"))
    if geometry not in GEOMETRIES:
        raise FitError(f"{name}: nose = {geometry!r}; expected one of {', '.join(map(repr, GEOMETRIES))}",
                       trial=name)
    spec = ImpactModel(geometry=geometry).params()
    vals = config_values(spec.valuesdict(), cfg.get, CONFIG_PARAMS)
    for k, v in dict(cfg.get("vehicle", {}) or {}).items():
        if k in vals and k not in ("C_B", "C_V"):  # a value with a unit: its dimension is checked
            vals[k] = float(spec[k].coerce(v))
    vals = config_values(vals, settings.get, CONFIG_PARAMS)
    if not vals["R_nose"] > 0:
        raise FitError(f"{name}: nose radius {vals['R_nose']} m; expected > 0", trial=name)
    return geometry, vals


def _window(tt: np.ndarray, fw: np.ndarray, v0: float, g: float, noise: float, max_depth_m: float | None,
            max_time_s: float | None, name: str) -> tuple[tuple[np.ndarray, ...], float, float, float, str]:
    """The analysis window from entry: to point C, or to a depth, time or first-event limit before it.

    ``tt`` starts at the entry, ``fw`` is the bias-corrected specific force on it. Returns
    ``((t from entry, f, a_dec, v, x), t_C, a_C, x_C, note)`` (NaN point C when a limit ends the window).
    """
    t_e = float(tt[0])
    a_dec = fw - g
    v, x = integrate_depth(tt, a_dec, v0)
    C = detect_zero_crossing(tt, v, direction="down")
    deep = None
    limit_note = ""
    # the window never goes past the end of the FIRST water-entry event (a second impact, the arrest)
    event = first_event_end(tt, fw, g=g, noise=noise)
    if max_depth_m is not None:
        hits = np.flatnonzero(x >= max_depth_m)
        if hits.size and (C is None or hits[0] < C.index):
            deep, limit_note = int(hits[0]), f"the depth limit {max_depth_m:g} m"
    if max_time_s is not None:
        hits = np.flatnonzero(tt - t_e >= max_time_s)
        if hits.size and (C is None or hits[0] < C.index) and (deep is None or hits[0] < deep):
            deep, limit_note = int(hits[0]), f"the time limit {max_time_s:g} s"
    if event is not None and (C is None or event[0] < C.index) and (deep is None or event[0] < deep):
        k_ev, why = event
        if max_depth_m is None and max_time_s is None:
            raise FitError(f"{name}: no point C inside the first water-entry event: it ends {tt[k_ev] - t_e:.4g} s "
                           f"after entry ({why}) with the integrated velocity still {v[k_ev]:.3g} m/s (v0 = "
                           f"{v0:.3g} m/s); expected v = 0 before it. To analyse the entry alone, pass --max-depth "
                           "(e.g. the nose length) or --max-time", trial=name)
        deep, limit_note = max(int(k_ev), 1), f"the end of the first water-entry event ({why})"
    if C is None and deep is None:
        raise FitError(f"{name}: the integrated velocity never reaches 0 (no point C) after entry at "
                       f"t = {t_e:.4g} s with v0 = {v0:.3g} m/s; expected the dive to stop in the record", trial=name)
    iC = deep + 1 if deep is not None else C.index
    arrays = (tt[:iC] - t_e, fw[:iC], a_dec[:iC], v[:iC], x[:iC])
    if deep is not None:
        ts, xs = arrays[0], arrays[4]
        note = f"window ends at {limit_note} (t = {ts[-1]:.4g} s after entry, depth {xs[-1]:.4g} m), before C"
        return arrays, math.nan, math.nan, math.nan, note
    t_C = C.t_s
    a_C = float(np.interp(t_C, tt, a_dec))
    x_C = float(np.interp(t_C, tt, x))
    ends = (t_C - t_e, a_C + g, a_C, 0.0, x_C)
    return tuple(np.append(a, e) for a, e in zip(arrays, ends)), t_C - t_e, a_C, x_C, ""


def _clip_level(f: np.ndarray, accel_range_g: Any) -> float | None:
    """The reading at the sensor's range limit: ``accel_range_g``, else a flat top of the record (None: none)."""
    if accel_range_g is not None:
        return 0.999 * float(accel_range_g) * 9.80665
    top = float(np.max(np.abs(f)))
    at_top = np.abs(np.abs(f) - top) <= 1e-9 * max(top, 1.0)
    if np.count_nonzero(at_top[1:] & at_top[:-1]) >= 2:  # a flat top: clipped
        return top * (1 - 1e-9)
    return None


def _points(geometry: str, vals: Mapping[str, float], ts: np.ndarray, ad: np.ndarray, vs: np.ndarray,
            xs: np.ndarray, v0: float, t_Cr: float, a_C: float, x_C: float, notes: list[str]) -> dict[str, Any]:
    """Point A, the plateau B and the paper procedure's C_B, C_V (docs/model.md §3.2-3.3)."""
    g = vals["g"]
    pk = detect_peak(ts, ad)
    t_A, a_A = pk.t_s, pk.level
    x_A = float(np.interp(t_A, ts, xs))
    v_A = float(np.interp(t_A, ts, vs))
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
        (V_A,), (A_A,) = ImpactModel(geometry=geometry).volume_area(vals, [x_A])
        denom = float(A_A) * v_A ** 2
        if denom > 0 and v_A >= 0.25 * v0:
            C_V = float((vals["m"] * (a_A + g) - vals["C_B"] * vals["rho"] * g * float(V_A)) / denom)
            notes.append(f"C_V at the peak with C_B = {vals['C_B']:g} (no point C in the window)")
    return {"t_peak_s": float(t_A), "peak_decel_mps2": float(a_A), "x_peak_m": x_A, "v_peak_mps": v_A,
            "plateau_mps2": plateau, "C_B_paper": C_B, "C_V_paper": C_V}


def _despiked(f: np.ndarray, mag: np.ndarray, own_magnitude: bool, notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """``f`` with isolated single-sample outliers replaced, and the magnitude to match (noted)."""
    f_clean, spikes = _despike(f)
    if spikes.any():
        mag = np.where(spikes, np.abs(f_clean) * mag / np.maximum(np.abs(f), 1e-12), mag) if own_magnitude \
            else np.abs(f_clean)
        f = f_clean
    notes.append(f"despike: {int(spikes.sum())} isolated sample(s) replaced by the running median")
    return f, mag


def _skipped(ts: np.ndarray, skip_s: float, name: str, notes: list[str]) -> np.ndarray:
    """The mask of the first ``skip_s`` after entry, left out of the global fit (noted)."""
    excluded = ts < float(skip_s)
    if np.count_nonzero(~excluded) < MIN_WINDOW_SAMPLES:
        raise FitError(f"{name}: only {int(np.count_nonzero(~excluded))} samples after the skipped first "
                       f"{skip_s:g} s of the window; expected at least {MIN_WINDOW_SAMPLES}", trial=name)
    notes.append(f"the first {skip_s:g} s after entry ({int(excluded.sum())} samples) are left out of the global fit")
    return excluded


def _clip(t: np.ndarray, f: np.ndarray, t_e: float, range_g: Any, series: tuple[np.ndarray, ...],
          point_c: tuple[float, float, float], pts: dict[str, Any], notes: list[str], name: str) -> tuple[Any, ...]:
    """End the window at the first sample at the sensor's range limit (its kinematics are wrong from there).

    Returns ``(series, clipped, t_C, a_C, x_C)``: the window's series ``(t, f, a, v, x)`` cut there, the
    clipped mask (None without a range limit) and point C (NaN once clipped; ``x_C`` the last depth).
    """
    ts = series[0]
    t_Cr, a_C, x_C = point_c
    clip_level = _clip_level(f, range_g)
    if clip_level is None:
        return series, None, t_Cr, a_C, x_C
    clipped = np.interp(ts + t_e, t, np.abs(f)) >= clip_level
    if not clipped.any():
        return series, clipped, t_Cr, a_C, x_C
    k = int(np.argmax(clipped))
    if k < MIN_WINDOW_SAMPLES:
        raise FitError(f"{name}: the accelerometer clips {k} samples after entry (at {clip_level:.4g} m/s²); "
                       f"expected at least {MIN_WINDOW_SAMPLES} clean samples", trial=name)
    notes.append(f"{int(clipped.sum())} samples clipped at the sensor range ({clip_level:.4g} m/s²): the "
                 f"window ends at the first one ({ts[k]:.4g} s after entry); no paper-procedure values")
    series = tuple(a[:k] for a in series)
    pts.update(C_B_paper=math.nan, C_V_paper=math.nan, plateau_mps2=None)
    return series, clipped[:k], math.nan, math.nan, float(series[4][-1])


def drop_from_arrays(t_s: np.ndarray, f_axis_mps2: np.ndarray, *, name: str, file: str = "",
                     magnitude_mps2: np.ndarray | None = None, config: Mapping[str, Any] | None = None,
                     defaults: Mapping[str, Any] | None = None, max_depth_m: float | None = None,
                     max_time_s: float | None = None, despike: bool = False, skip_s: float | None = None,
                     references: Iterable[tuple[str, np.ndarray, np.ndarray]] = (),
                     settings: Mapping[str, Any] | None = None, recording: Any = None) -> Drop:
    """Prepare one drop from its dive-axis specific force (steps 2-6 of ``fit.impact``).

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
        clipped; without it a flat top of the record is taken as clipping), ``vehicle`` (a mapping).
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
    settings : mapping, optional
        Keys that win over ``config`` and its ``vehicle`` (``nose``, ``nose_radius_m`` from the command line).
    recording : Recording, optional
        The drop's recording on the clock of ``t_s``: a flight log's EKF velocity and barometer give the entry
        speed when the config has none (step 5 of :mod:`suwave_analysis.kinds.impact`).

    Returns
    -------
    Drop
        The prepared drop (entry, point C, peak, plateau, kinematics).
    """
    settings = {k: v for k, v in (settings or {}).items() if v is not None}
    cfg = dict(defaults or {})
    cfg.update({k: v for k, v in (config or {}).items() if v is not None})
    cfg.update({k: v for k, v in settings.items() if k not in CONFIG_PARAMS})  # nose = "sphere" ...
    t = np.asarray(t_s, float)
    f = np.asarray(f_axis_mps2, float)
    ok = np.isfinite(t) & np.isfinite(f)
    t, f = t[ok], f[ok]
    mag = np.abs(f) if magnitude_mps2 is None else np.asarray(magnitude_mps2, float)[ok]
    if t.size < 20:
        raise FitError(f"{name}: {t.size} accelerometer samples; expected a drop recording", trial=name)
    rate = sampling_rate(t)
    notes: list[str] = []
    if despike:
        f, mag = _despiked(f, mag, magnitude_mps2 is not None, notes)
    geometry, vals = _drop_values(cfg, settings, name)
    g = vals["g"]
    # the impact is the largest reading; the free fall is the last quiet segment before it
    i_peak = int(np.argmax(f))
    ff = find_free_fall(t, f, mag, float(t[i_peak]), references)
    if ff is None:
        tried = "".join(f", nor in {r[0]!r}" for r in references)
        raise FitError(f"{name}: no detectable water entry: no free-fall segment (|f| < {FREE_FALL_THRESHOLD} m/s² "
                       f"for >= {FREE_FALL_MIN_S} s) before the largest reading at t = {t[i_peak]:.4g} s{tried}",
                       trial=name)
    if ff.table is not None:
        notes.append(f"free fall {ff.t_start_s:.4f}-{ff.t_end_s:.4f} s found on {ff.table!r} (none on this channel); "
                     f"bias {ff.bias_mps2:.4g} m/s² is this channel's mean over it")
    t_e = find_entry(t, f, ff, float(t[i_peak]))
    if t_e is None:
        raise FitError(f"{name}: no detectable water entry after the free fall ending at t = {ff.t_end_s:.4g} s "
                       "(the specific force never rises out of the free-fall noise)", trial=name)
    state = log_state(recording, t, f, ff, t_e, g) if recording is not None and \
        cfg.get("impact_velocity_mps") is None else []
    speed = entry_speed(cfg.get, name, t_e - ff.t_start_s, g, state)
    v0 = speed.v0_mps
    if speed.source == "free_fall":
        notes.append(f"entry speed from {t_e - ff.t_start_s:.3f} s of free fall")
    elif speed.source in ("ekf", "baro"):
        notes.append(f"entry speed {v0:.3f} m/s from the log's {speed.label}")
    fc = f - ff.bias_mps2
    # integrate from the entry (first point exactly at t_e)
    j = int(np.searchsorted(t, t_e, side="right"))
    tt = np.concatenate([[t_e], t[j:]])
    fw = np.concatenate([[float(np.interp(t_e, t, fc))], fc[j:]])
    (ts, fs_, ad, vs, xs), t_Cr, a_C, x_C, note = _window(tt, fw, v0, g, ff.noise_mps2, max_depth_m, max_time_s, name)
    if note:
        notes.append(note)
    if ts.size < MIN_WINDOW_SAMPLES:
        raise FitError(f"{name}: only {ts.size} samples from entry to point C; expected at least "
                       f"{MIN_WINDOW_SAMPLES}", trial=name)
    pts = _points(geometry, vals, ts, ad, vs, xs, v0, t_Cr, a_C, x_C, notes)
    # samples at the sensor's range limit: the kinematics through them are wrong, the fit leaves them out
    (ts, fs_, ad, vs, xs), clipped, t_Cr, a_C, x_C = _clip(t, f, t_e, cfg.get("accel_range_g"), (ts, fs_, ad, vs, xs),
                                                           (t_Cr, a_C, x_C), pts, notes, name)
    excluded = _skipped(ts, skip_s, name, notes) if skip_s else None
    return Drop(file=file or name, name=name, geometry=geometry, values=vals, t_entry_s=float(t_e), v0_mps=float(v0),
                v_source=speed.source, bias_mps2=ff.bias_mps2, t_s=ts, f_mps2=fs_, a_dec_mps2=ad, v_mps=vs, x_m=xs,
                t_C_s=float(t_Cr), x_max_m=x_C if math.isfinite(x_C) else float(xs[-1]), a_C_mps2=a_C,
                rate_hz=rate, notes=notes, clipped=clipped, excluded=excluded, free_fall_s=(ff.t_start_s, ff.t_end_s),
                **pts)


def _mass_source(trial: Trial, defaults: Mapping[str, Any] | None) -> str:
    """Where a drop's mass comes from, in words (the JSON's ``mass_source``)."""
    msrc = str(getattr(trial, "sources", {}).get("mass_kg", "default"))
    if getattr(trial, "vehicle", None) and "m" in trial.vehicle:
        return str(trial.sources.get("vehicle.m", "sidecar")) + " [vehicle] m"
    if defaults and "mass_kg" in defaults and msrc == "default":
        return "defaults argument"
    if msrc == "default":
        return MASS_DEFAULT_SOURCE
    return "command line" if msrc == "override" else msrc  # else "sidecar:<path>" or "campaign:<path>"


def prepare_drops(trial: Trial, defaults: Mapping[str, Any] | None = None, max_depth_m: float | None = None,
                  max_time_s: float | None = None, despike: bool = False, settings: Mapping[str, Any] | None = None,
                  skip_s: float | None = None) -> tuple[list[Drop], list[tuple[str, SuwaveError]]]:
    """Every drop of one trial (:func:`~suwave_analysis.kinds.impact.accel_tables`), and the drops that failed.

    ``settings`` (e.g. ``nose``, ``nose_radius_m`` from the command line) win over the sidecar's keys.
    """
    cfg = {k: trial.get(k) for k in ("impact_velocity_mps", "drop_height_m", "nose", "accel_range_g",
                                     *CONFIG_PARAMS)}
    cfg = {k: v for k, v in cfg.items() if v is not None}
    # the sidecar's mass_kg is always resolved (docs/model.md default 0.584); an explicit default wins over it
    if defaults and "mass_kg" in defaults and getattr(trial, "sources", {}).get("mass_kg", "default") == "default":
        cfg.pop("mass_kg", None)
    mass_source = _mass_source(trial, defaults)
    if getattr(trial, "vehicle", None):
        cfg["vehicle"] = dict(trial.vehicle)
    tabs = accel_tables(trial)
    refs = reference_tables(trial, tabs) if len(tabs) == 1 else []
    drops, failed = [], []
    for tab in tabs:
        name = trial.name if len(tabs) == 1 else f"{trial.name}/{tab.name}"
        where = str(trial.path) if len(tabs) == 1 else f"{trial.path}#{tab.name}"
        try:
            t, f, mag = dive_axis(trial, tab, name)
            drop = drop_from_arrays(t, f, name=name, file=where, magnitude_mps2=mag, config=cfg, defaults=defaults,
                                    max_depth_m=max_depth_m, max_time_s=max_time_s, despike=despike,
                                    skip_s=skip_s, references=refs, settings=settings, recording=trial.recording)
            drop.mass_source = mass_source
            drops.append(drop)
        except SuwaveError as exc:
            failed.append((where, exc))
    return drops, failed
