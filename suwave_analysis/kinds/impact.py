"""Drop tests (docs/model.md §3, §6): the drop's preprocessing, decided once, and its measurement.

**Preprocessing** (used by ``suwave fit impact`` and by ``compare``/``diagnose`` alike):

1. **Tables**: the recording's ``accel`` table when it has one (the other accelerometer tables are
   references for the free fall, see 3), else every accelerometer table (a multi-drop ``.mat``: one drop each).
2. **Axis**: the specific force along ``decel_axis`` (default ``+x``, the axis that reads positive while
   the wing decelerates); the magnitude of all three axes is the free-fall test's signal.
3. **Free fall and bias**: the last segment before the largest reading where the magnitude stays below
   :data:`FREE_FALL_THRESHOLD` (2 m/s²) for at least :data:`FREE_FALL_MIN_S` (0.03 s)
   (:func:`~suwave_analysis.signals.events.detect_free_fall`); when the analysed table shows none, the
   first reference table that does. The bias is the dive-axis mean over it, :data:`TRIM_S` trimmed at
   each end.
4. **Entry**: :func:`~suwave_analysis.signals.events.detect_water_entry` after the middle of the free
   fall, on the bias-corrected reading (sub-sample).
5. **Entry speed**, one precedence (``v0_source`` in the results): the sidecar's ``impact_velocity_mps``
   (``sidecar``); else the flight log's own state (:mod:`._impact_state`): its EKF velocity at the entry
   (``ekf``), else its barometric rate before the entry (``baro``); else ``g (t_entry − t_release)`` from a
   free fall of at least :data:`MIN_FREE_FALL_FOR_SPEED_S` (0.2 s) (``free_fall``); else
   ``sqrt(2 g drop_height_m)`` (``drop_height``); else the drop is refused, naming them. A speed given or
   measured beats an estimate: the user's value first; the log's state measures the speed whatever the
   dive did before (a powered dive, a release while moving), where ``g t`` assumes a release from rest;
   the EKF (inertial + GNSS/baro fusion, 10-50 Hz) before the differentiated barometer (±0.1-0.3 m/s);
   and the free fall measured on this drop beats the rig's nominal height.
6. **Kinematics**: ``a_dec = f − bias − g`` integrated from the entry speed (:func:`integrate_depth`).
7. **Sidecar keys to SI**: :data:`CONFIG_PARAMS` (``mass_kg``, ``e_m``, ``phi_deg``, ...).

**Measurement**: channel ``"specific_force"`` [m/s²] = the ``decel_axis`` reading, over the comparison
window from entry to point C + 30 ms; the fit also uses up to 0.1 s of free fall before entry, which
pins the bias. The prediction is ``bias + f_model(t − t_entry)`` with ``f_model = a_dec + g`` (0 in free
fall before entry). Nuisance parameters:

* ``bias`` [m/s²]: the accelerometer's offset, started at the free-fall bias (3) and fitted within
  ±0.05 g of it (±0.5 g of 0 when the record has no free fall);
* ``t_entry`` [s]: water entry in the file's clock, started at the detected entry (4; without a free
  fall the last sample near the resting level before the peak) refined by a grid search against the
  model, then free;
* ``v0`` [m/s]: the entry speed (5), free within ±10 % (±15 % when estimated from the free fall).

A multi-drop file (.mat) gives one measurement per drop table, named ``"<trial>/<table>"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Iterable, Mapping

import numpy as np

from ..errors import FitError, SuwaveError
from ..ingest.campaign import Trial
from ..models.impact import ImpactModel
from ..signals.events import detect_free_fall, detect_water_entry, robust_std
from ..signals.noise import noise_floor
from ..data import sampling_rate
from ..signals.offset import grid_offset
from ..units import G
from . import basis
from ._impact_reading import AXES as _AXES, TRIM_S, entry_tilt, integrate_depth, measured_stop, unclipped
from ._impact_state import baro_speed, ekf_speed
from .base import DirectLibrary, Measurement, Phase, event_error
from .registry import DataLayout, TrialKind

__all__ = ["ImpactMeasurement", "FreeFall", "EntrySpeed", "accel_tables", "reference_tables", "dive_axis",
           "find_free_fall", "find_entry", "entry_speed", "log_state", "drop_entry_speed", "V0_SOURCES",
           "SPEED_TOLERANCE", "integrate_depth", "entry_tilt", "measured_stop", "unclipped", "CONFIG_PARAMS",
           "FREE_FALL_THRESHOLD", "FREE_FALL_MIN_S", "MIN_FREE_FALL_FOR_SPEED_S", "TRIM_S", "TILT_TOL_DEG"]

#: sidecar key -> (model parameter, conversion to SI): the one mapping of a drop's keys (docs/model.md §6)
CONFIG_PARAMS = {
    "mass_kg": ("m", float),
    "e_m": ("e", float),
    "phi_deg": ("phi", math.radians),
    "cone_half_angle_deg": ("cone_half_angle", math.radians),
    "nose_radius_m": ("R_nose", float),
}
FREE_FALL_THRESHOLD = 2.0  #: |specific force| (all axes) below this is free fall [m/s^2]
FREE_FALL_MIN_S = 0.03  #: shortest free-fall segment [s]
MIN_FREE_FALL_FOR_SPEED_S = 0.2  #: shortest free fall from which the entry speed is estimated [s]
AFTER_C_S = 0.03  #: the comparison window ends this long after point C [s]
LEAD_S = 0.1  #: free fall before entry used by the fit [s]
BIAS_TOL_G = 0.05  #: the bias is fitted within this (in g) of a measured free-fall bias
ENTRY_TOL_S = 0.02  #: the entry time is fitted within this of its estimates [s]
#: relative bounds of the fitted v0, by source (step 5)
SPEED_TOLERANCE = {"sidecar": 0.10, "ekf": 0.10, "baro": 0.15, "drop_height": 0.10, "free_fall": 0.15}
V0_SOURCES = tuple(SPEED_TOLERANCE)  #: the values of ``EntrySpeed.source`` (``v0_source`` in results)
#: the entry attitude is fitted within this of its three-axis estimate, and held at 0 below it: the
#: apparent tilt a cross-axis coupling of 8 % on both transverse axes gives (atan(0.08 sqrt 2) = 6.5 deg) [deg]
TILT_TOL_DEG = 7.0
TILT_MAX_DEG = 60.0  #: largest entry tilt fitted [deg]


@dataclass(frozen=True)
class FreeFall:
    """The free fall before a drop's impact.

    Attributes
    ----------
    t_start_s, t_end_s : float
        The segment (release to the end of the quiet reading), file's clock [s].
    bias_mps2 : float
        Mean dive-axis reading over it (trimmed by :data:`TRIM_S`) [m/s²].
    noise_mps2 : float
        Its noise level [m/s²].
    table : str or None
        The reference table it was found on (None: the analysed one).
    """

    t_start_s: float
    t_end_s: float
    bias_mps2: float
    noise_mps2: float
    table: str | None = None


@dataclass(frozen=True)
class EntrySpeed:
    """A drop's entry speed and where it came from (step 5 of the module docstring).

    ``source`` is ``"sidecar"``, ``"ekf"``, ``"baro"``, ``"free_fall"`` or ``"drop_height"``; ``label`` says it
    in words;
    ``tolerance`` is the relative range the comparison lets it move.
    """

    v0_mps: float
    source: str
    label: str

    @property
    def tolerance(self) -> float:
        """The relative bounds of the fitted entry speed, by where the speed came from."""
        return SPEED_TOLERANCE[self.source]


def accel_tables(trial: Trial) -> list[Any]:
    """The drop tables of a trial (step 1): its ``accel`` table, else every accelerometer table."""
    rec = trial.recording
    if "accel" in rec.tables:
        return [rec.tables["accel"]]
    tabs = [t for t in rec.tables.values() if t.meta.get("sensor") == "accel" or set(_AXES) & set(t.columns)]
    if not tabs:
        raise FitError(f"{trial.path}: no accelerometer table (columns a_x, a_y, a_z); found tables "
                       f"{', '.join(rec.tables) or 'none'}", trial=str(trial.path))
    return tabs


def reference_tables(trial: Trial, used: list[Any]) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Other accelerometer tables of the recording as (name, t_s, magnitude) for the free-fall window."""
    out = []
    for tab in trial.recording.tables.values():
        if any(tab is u for u in used) or not set(_AXES) <= set(tab.columns):
            continue
        mag = np.sqrt(sum(np.square(np.asarray(tab.columns[c], float)) for c in _AXES))
        out.append((tab.name, np.asarray(tab.t_s, float), mag))
    return out


def dive_axis(trial: Trial, tab: Any, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t_s, f_axis, magnitude)`` of a drop table along the trial's ``decel_axis`` (step 2)."""
    axis = str(trial.get("decel_axis", "+x") or "+x").strip().lower()
    col = f"a_{axis[-1]}"
    if col not in tab.columns:
        raise FitError(f"{trial.path}: {name}: decel_axis {axis!r} needs column {col!r}; table {tab.name!r} has "
                       f"{', '.join(tab.columns)}", trial=name)
    sign = -1.0 if axis.startswith("-") else 1.0
    cols = [np.asarray(tab.columns[c], float) for c in _AXES if c in tab.columns]
    mag = np.sqrt(np.sum(np.square(cols), axis=0))
    return np.asarray(tab.t_s, float), sign * np.asarray(tab.columns[col], float), mag


def find_free_fall(t: np.ndarray, f: np.ndarray, mag: np.ndarray, t_peak: float,
                   references: Iterable[tuple[str, np.ndarray, np.ndarray]] = ()) -> FreeFall | None:
    """The last free fall before ``t_peak`` (step 3); None when neither this table nor a reference has one."""
    ok = np.isfinite(t) & np.isfinite(mag)
    falls = [e for e in detect_free_fall(t[ok], mag[ok], threshold=FREE_FALL_THRESHOLD,
                                         min_duration_s=FREE_FALL_MIN_S) if e.t_s < t_peak]
    used = None
    if not falls:
        for ref_name, t_ref, mag_ref in references:
            t_ref, mag_ref = np.asarray(t_ref, float), np.asarray(mag_ref, float)
            good = np.isfinite(t_ref) & np.isfinite(mag_ref)
            if good.sum() < 20:
                continue
            falls = [e for e in detect_free_fall(t_ref[good], mag_ref[good], threshold=FREE_FALL_THRESHOLD,
                                                 min_duration_s=FREE_FALL_MIN_S)
                     if e.t_s < t_peak and np.count_nonzero((t >= e.t_s) & (t <= e.t_end_s)) >= 5]
            if falls:
                used = ref_name
                break
    if not falls:
        return None
    ff = falls[-1]
    fin = np.isfinite(f)
    quiet = (t >= ff.t_s + TRIM_S) & (t <= ff.t_end_s - TRIM_S) & fin
    if quiet.sum() < 5:
        quiet = (t >= ff.t_s) & (t <= ff.t_end_s) & fin
    if not quiet.any():
        return None
    q = f[quiet]
    return FreeFall(float(ff.t_s), float(ff.t_end_s), float(np.mean(q)),
                    max(robust_std(q), float(np.std(q)), 1e-6), used)


def find_entry(t: np.ndarray, f: np.ndarray, ff: FreeFall, t_peak: float) -> float | None:
    """Water entry after a free fall (step 4), file's clock [s]; None when the reading never rises out of it."""
    fin = np.isfinite(f)
    entry = detect_water_entry(t[fin], f[fin] - ff.bias_mps2, t_from_s=ff.t_start_s + 0.5 * (ff.t_end_s - ff.t_start_s),
                               noise=ff.noise_mps2, threshold=max(8.0 * ff.noise_mps2, 0.5))
    return None if entry is None or entry.t_s > t_peak else float(entry.t_s)


def log_state(rec: Any, t: np.ndarray, f: np.ndarray, ff: FreeFall | None, t_entry: float | None,
              g: float = G) -> list[tuple[str, float, str]]:
    """The flight log's own entry speeds, in step 5's order: ``[("ekf", v, label), ("baro", v, label)]``.

    Parameters
    ----------
    rec : Recording
        The trial's recording (its velocity and ``altitude`` tables, log clock).
    t, f : ndarray
        The dive-axis specific force [m/s²] (reads +g at rest) and its times [s] on the recording's clock.
    ff : FreeFall or None
        The detected free fall (its start and bias); None gives no speed.
    t_entry : float or None
        Water entry [s]; None gives no speed.
    g : float
        Gravitational acceleration [m/s²].

    Returns
    -------
    list of (str, float, str)
        ``(source, speed [m/s], label)`` of each source the log has with a finite positive speed; a source
        the log lacks is left out.
    """
    if ff is None or t_entry is None:
        return []
    out = []
    for source, got in (("ekf", lambda: ekf_speed(rec, ff.t_start_s, t_entry)),
                        ("baro", lambda: baro_speed(rec, t, f, ff.bias_mps2, t_entry, g))):
        v = got()
        if v is not None and math.isfinite(v[0]) and v[0] > 0:
            out.append((source, v[0], v[1]))
    return out


def entry_speed(get: Any, name: str, free_fall_s: float | None, g: float = G,
                state: Iterable[tuple[str, float, str]] = ()) -> EntrySpeed:
    """The entry speed by the one precedence of step 5.

    Parameters
    ----------
    get : callable
        ``get(key)`` of the trial's keys (``impact_velocity_mps``, ``drop_height_m``; None when unset).
    name : str
        The drop, for the error.
    free_fall_s : float or None
        Release to entry [s] (None: no free fall).
    g : float
        Gravitational acceleration [m/s²].
    state : iterable of (source, v, label)
        The log's own speeds (:func:`log_state`), in order: the first is taken.

    Returns
    -------
    EntrySpeed
        The speed [m/s] and where it came from.
    """
    v = get("impact_velocity_mps")
    h = get("drop_height_m")
    logged = next(iter(state), None)
    if v is not None:
        out = EntrySpeed(float(v), "sidecar", "sidecar impact_velocity_mps")
    elif logged is not None:
        out = EntrySpeed(float(logged[1]), logged[0], logged[2])
    elif free_fall_s is not None and free_fall_s >= MIN_FREE_FALL_FOR_SPEED_S:
        out = EntrySpeed(g * free_fall_s, "free_fall", f"free fall of {free_fall_s:.3f} s")
    elif h is not None:
        out = EntrySpeed(math.sqrt(2.0 * g * float(h)), "drop_height", "sidecar drop_height_m")
    else:
        fall = "there is no free fall" if free_fall_s is None else \
            f"the free fall before entry lasts {free_fall_s:.3f} s (< {MIN_FREE_FALL_FOR_SPEED_S} s needed)"
        raise FitError(f"{name}: impact velocity missing: no impact_velocity_mps in the sidecar, no EKF velocity or "
                       f"barometer in the log, {fall} and no drop_height_m is given", trial=name)
    if not out.v0_mps > 0:
        raise FitError(f"{name}: impact velocity {out.v0_mps} m/s; expected > 0", trial=name)
    return out


def drop_entry_speed(trial: Trial) -> EntrySpeed:
    """The entry speed of the trial's (first) drop by steps 1-5: what ``fit impact`` and ``compare`` take.

    FitError (step 5's message) when there is none; used by ``validate``'s sidecar check.
    """
    name = f"{trial.path}: trial {trial.name!r}"
    if trial.get("impact_velocity_mps") is not None:
        return entry_speed(trial.get, name, None)
    tabs = accel_tables(trial)
    t, f, mag = dive_axis(trial, tabs[0], name)
    fin = np.isfinite(f) & np.isfinite(t)
    duration = None
    if fin.sum() >= 20:
        t_peak = float(t[fin][int(np.argmax(f[fin]))])
        ff = find_free_fall(t, f, mag, t_peak, reference_tables(trial, tabs) if len(tabs) == 1 else ())
        t_e = find_entry(t, f, ff, t_peak) if ff is not None else None
        duration = None if t_e is None else t_e - ff.t_start_s
        return entry_speed(trial.get, name, duration, state=log_state(trial.recording, t, f, ff, t_e))
    return entry_speed(trial.get, name, duration)


def _shifted(ff: FreeFall, dt: float) -> FreeFall:
    """The free fall with its times moved by ``dt`` [s] (back to the recording's clock)."""
    return FreeFall(ff.t_start_s + dt, ff.t_end_s + dt, ff.bias_mps2, ff.noise_mps2, ff.table)


class ImpactMeasurement(Measurement):
    """One drop (see the module docstring).

    Attributes
    ----------
    free_fall : FreeFall or None
        The drop's free fall (step 3), None when the record has none.
    speed : EntrySpeed
        The entry speed (step 5) that starts ``v0``.
    t_entry_detected_s : float or None
        The detected entry (step 4) that starts the grid search of ``t_entry``.
    """

    kind = "impact"
    config_params = CONFIG_PARAMS
    #: free in every drop, the tilts would absorb any gain the drops share: held in one (compare.problem)
    hold_one: ClassVar[tuple[str, ...]] = ("tilt",)

    def __init__(self, trial: Trial, model: Any, name: str, table: str, options: Mapping[str, Any] | None = None,
                 references: Iterable[tuple[str, np.ndarray, np.ndarray]] = ()) -> None:
        nose = trial.get("nose")
        if nose and getattr(model, "geometry", nose) != nose:
            model = type(model)(effects=model.effects, geometry=nose)
        super().__init__(trial, model, name, table, options)
        after_C = float(self.options.get("after_C_s", AFTER_C_S))
        t, f, mag = dive_axis(trial, trial.recording.tables[table], name)
        f = unclipped(trial.recording.tables[table], f)
        t = self._rebase(t)
        refs = [(n, self._rebase(tr), m) for n, tr, m in references]
        self._t_all, self._f_all = t, f
        fs = sampling_rate(t)
        fin = np.isfinite(f)
        if fin.sum() < 20:
            raise FitError(f"{trial.path}: trial {name!r}: {int(fin.sum())} finite samples; expected a drop record",
                           trial=name)
        i_peak = int(np.nanargmax(f))
        g = float(self.base_values.get("g", G))
        self.free_fall = find_free_fall(t, f, mag, float(t[i_peak]), refs)
        ff = self.free_fall
        bias0 = ff.bias_mps2 if ff is not None else 0.0
        t_detected = find_entry(t, f, ff, float(t[i_peak])) if ff is not None else None
        self.t_entry_detected_s = t_detected
        t_guess = t_detected if t_detected is not None else self._coarse_entry(t, f, i_peak, bias0)
        state = [] if trial.get("impact_velocity_mps") is not None or ff is None else log_state(
            trial.recording, t + self.t_ref_s, f, _shifted(ff, self.t_ref_s), t_guess + self.t_ref_s, g)
        self.speed = entry_speed(trial.get, f"{trial.path}: trial {name!r}",
                                 None if ff is None else t_guess - ff.t_start_s, g, state)
        v0, vtol = self.speed.v0_mps, self.speed.tolerance
        base = self.base_values
        t_C = float(self.model.simulate(base, v0).t_C_s)
        if not math.isfinite(t_C):
            raise FitError(f"{trial.path}: trial {name!r}: the model never reaches point C at v0 = {v0:.3g} m/s",
                           trial=name)
        self._t_end = t_C + after_C + 0.08

        def misfit(te: float) -> float:
            sel = (t >= te - 0.05) & (t <= te + t_C + after_C) & fin
            if sel.sum() < 5:
                return float("inf")
            pred = bias0 + self._sf(base, v0, t[sel] - te)
            return float(np.mean((pred - f[sel]) ** 2))

        dt = 1.0 / fs if np.isfinite(fs) else 1e-3
        t_entry = grid_offset(misfit, t_guess - min(0.05, 0.5 * t_C), t_guess + 2 * dt, dt / 2, refine=2)
        # a measured free fall pins the bias: it may move by what air drag and drift explain (0.05 g), not
        # by the half g a wrong model would push it; without one it is free within 0.5 g
        bias_tol = (BIAS_TOL_G if ff is not None else 0.5) * G
        self._add_nuisance("bias", bias0, bias0 - bias_tol, bias0 + bias_tol, "m/s^2",
                           "accelerometer bias along the dive axis",
                           "free-fall mean" if ff is not None else "zero (no free fall)")
        # within 20 ms of the grid search's entry, and of the detected one: a model that misses an effect
        # moves the grid search's (a strong drag or lag shifts the best match), never the reading's rise
        t_lo = min(t_entry, t_detected if t_detected is not None else t_entry)
        t_hi = max(t_entry, t_detected if t_detected is not None else t_entry)
        self._add_nuisance("t_entry", t_entry, t_lo - ENTRY_TOL_S, t_hi + ENTRY_TOL_S, "s",
                           "water entry in the file's clock", "estimated")
        if t_detected is not None:
            self.alternative_starts["t_entry"] = float(t_detected)
        self._add_nuisance("v0", v0, v0 * (1 - vtol), v0 * (1 + vtol), "m/s", "entry speed", self.speed.label)
        self.window = (t_entry, t_entry + t_C + after_C)
        self._add_tilt(entry_tilt(trial, trial.recording.tables[table], t, ff, self.window))
        # the window ends after point C, the model's or the measured one, whichever comes first: past the
        # vehicle's stop the one-dimensional model of docs/model.md §3 is not compared (it rises again)
        t_stop = measured_stop(t, f, t_entry, bias0, v0, self.nuisance["tilt"].value, g)
        if t_stop is not None and t_stop < t_C:
            self.window = (t_entry, t_entry + t_stop + after_C)
        lead = LEAD_S if ff is None else min(LEAD_S, max(0.0, t_entry - ff.t_start_s))
        sel = (t >= self.window[0] - lead) & (t <= self.window[1])
        self.t_s = t[sel]
        self._add_channel("specific_force", f[sel], "m/s^2", source=f)
        self._fill_sigmas(0.05 * G)
        self.window_s = max(8.0 * dt, t_C / 10.0)

    @property
    def info(self) -> dict[str, str]:
        """``v0_source`` (step 5: sidecar, ekf, baro, free_fall, drop_height) and ``v0_label`` (in words)."""
        return {"v0_source": self.speed.source, "v0_label": self.speed.label}

    def _add_tilt(self, tilt: float | None) -> None:
        """The entry attitude ``tilt`` (the dive axis reads ``cos(tilt)`` of the specific force), from the
        three-axis estimate: fitted within ±:data:`TILT_TOL_DEG` of it when it exceeds that (what a
        cross-axis coupling alone can fake), else held at 0 (its cosine is within 1 - cos(TILT_TOL_DEG)
        of 1, and free it would trade with a shared gain)."""
        tol = math.radians(TILT_TOL_DEG)
        if tilt is None:
            self._add_nuisance("tilt", 0.0, 0.0, 0.0, "rad", "entry attitude: tilt of the dive axis",
                               "no three-axis reading: held at 0", vary=False)
        elif tilt <= tol:
            self._add_nuisance("tilt", 0.0, 0.0, tol, "rad", "entry attitude: tilt of the dive axis",
                               f"three-axis estimate {math.degrees(tilt):.1f} deg, within {TILT_TOL_DEG:g} deg: "
                               "held at 0", vary=False)
        else:
            self._add_nuisance("tilt", tilt, tilt - tol, min(tilt + tol, math.radians(TILT_MAX_DEG)), "rad",
                               "entry attitude: tilt of the dive axis",
                               f"three-axis estimate {math.degrees(tilt):.1f} deg")

    @staticmethod
    def _coarse_entry(t: np.ndarray, f: np.ndarray, i_peak: int, level: float) -> float:
        """Without a free fall: back from the peak to the last sample near the resting level."""
        sigma = noise_floor(f)
        thr = level + max(5.0 * (sigma if np.isfinite(sigma) else 0.1), 0.02 * (f[i_peak] - level))
        j = i_peak
        while j > 0 and not f[j] <= thr:  # NaN (a gap) counts as above
            j -= 1
        return float(t[j])

    # ------------------------------------------------------------------ model
    def _simulate(self, mvals: dict[str, float], *extra: float) -> Any:
        return self.model.simulate(mvals, float(extra[0]), t_end=self._t_end)

    def _sf(self, mvals: Mapping[str, float], v0: float, tau: np.ndarray) -> np.ndarray:
        r = self.simulate(mvals, v0)
        ts, sf = np.asarray(r.t_s, float), np.asarray(r.specific_force_mps2, float)
        ok = np.isfinite(sf)
        ts, sf = ts[ok], sf[ok]
        xs = np.asarray(r.x_m, float)[ok]
        after = 0.0 if xs.size and xs[-1] <= 0.0 else (float(sf[-1]) if sf.size else 0.0)
        return np.interp(tau, ts, sf, left=0.0, right=after)

    def predict(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        tau = self.t_s - nvals["t_entry"]
        return {"specific_force": nvals["bias"] + math.cos(nvals.get("tilt", 0.0)) * self._sf(mvals, nvals["v0"], tau)}

    def signals(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        r = self.simulate(mvals, nvals["v0"])
        tau = self.t_s - nvals["t_entry"]
        ts = np.asarray(r.t_s, float)

        def at(arr: Any, left: float) -> np.ndarray:
            a = np.asarray(arr, float)
            ok = np.isfinite(a)
            return np.interp(tau, ts[ok], a[ok], left=left)

        x = np.where(tau < 0, 0.0, at(r.x_m, 0.0))
        v = np.where(tau < 0, nvals["v0"], at(r.v_mps, nvals["v0"]))
        a_dec = np.where(tau < 0, -G, at(r.a_dec_mps2, -G))
        return {"t_since_entry_s": tau, "x": x, "v": v, "a_dec": a_dec,
                "specific_force": math.cos(nvals.get("tilt", 0.0)) * self._sf(mvals, nvals["v0"], tau),
                "immersed": (tau >= 0).astype(float)}

    def events(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[dict[str, Any]]:
        r = self.simulate(mvals, nvals["v0"])
        te, bias = nvals["t_entry"], nvals["bias"]
        y = self.channels["specific_force"].y
        sel = self.in_window & np.isfinite(y)
        t = self.t_s[sel]
        a = (y[sel] - bias) / math.cos(nvals.get("tilt", 0.0)) - G  # the deceleration along the motion
        pk_m = tp_m = xmax_m = tC_m = float("nan")
        if t.size >= 3:
            i = int(np.argmax(a))
            pk_m, tp_m = float(a[i]), float(t[i] - te)
            if 0 < i < a.size - 1:  # parabolic refinement of the sampled peak
                den = a[i - 1] - 2 * a[i] + a[i + 1]
                if den < 0:
                    d = 0.5 * (a[i - 1] - a[i + 1]) / den
                    pk_m = float(a[i] - 0.25 * (a[i - 1] - a[i + 1]) * d)
                    tp_m = float(t[i] - te + d * (t[1] - t[0]))
            tt = np.concatenate(([te], t[t > te]))
            aa = np.concatenate(([0.0], a[t > te]))
            v, x = integrate_depth(tt, aa, nvals["v0"])
            stop = np.flatnonzero(v <= 0.0)
            if stop.size:
                k = int(stop[0])
                w = v[k - 1] / (v[k - 1] - v[k]) if k > 0 and v[k - 1] != v[k] else 1.0
                tC_m = float(tt[k - 1] + w * (tt[k] - tt[k - 1]) - te) if k > 0 else 0.0
                xmax_m = float(x[k - 1] + w * (x[k] - x[k - 1])) if k > 0 else 0.0
        sf = np.asarray(r.specific_force_mps2, float) - G
        ts = np.asarray(r.t_s, float)
        before_C = ts <= r.t_C_s
        j = int(np.nanargmax(np.where(before_C, sf, -np.inf)))
        return [event_error("peak_decel", pk_m, float(sf[j]), "m/s^2"),
                event_error("t_peak", tp_m, float(ts[j]), "s"),
                event_error("max_depth", xmax_m, float(r.x_max_m), "m"),
                event_error("t_C", tC_m, float(r.t_C_s), "s")]

    def phases(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[Phase]:
        r = self.simulate(mvals, nvals["v0"])
        te = nvals["t_entry"]
        w0, w1 = self.window
        tC = float(r.t_C_s)
        ts = np.asarray(r.t_s, float)
        sf = np.asarray(r.specific_force_mps2, float)
        before = ts <= tC
        tA = float(ts[int(np.nanargmax(np.where(before, sf, -np.inf)))])
        clip = lambda s: min(max(te + s, w0), w1)  # noqa: E731
        if tC - tA > 0.05 * tC:  # A before C: a plateau exists (v >= 6 m/s)
            b = [clip(0.5 * tA), clip(tA + 0.25 * (tC - tA)), clip(tA + 0.75 * (tC - tA))]
            return [Phase("entry", w0, b[0]), Phase("peak", b[0], b[1]), Phase("plateau", b[1], b[2]),
                    Phase("point C", b[2], w1)]
        b = [clip(0.5 * tC), clip(0.85 * tC)]
        return [Phase("entry", w0, b[0]), Phase("peak", b[0], b[1]), Phase("point C", b[1], w1)]


def _build(trial: Trial, model: Any, options: Mapping[str, Any]) -> list[Measurement]:
    tabs = accel_tables(trial)
    if len(tabs) == 1:
        refs = reference_tables(trial, tabs)
        return [ImpactMeasurement(trial, model, trial.name, tabs[0].name, options, refs)]
    return [ImpactMeasurement(trial, model, f"{trial.name}/{tab.name}", tab.name, options) for tab in tabs]


#: direct discovery's candidate terms on a drop, from the declared basis (kinds.basis): monomials of the
#: depth x and velocity v up to degree 4 while wet (forces), a bias, drifts, lags of the deceleration
LIBRARY_TERMS, _library_columns = basis.direct_library(
    "impact", (("x", False), ("v", True)), chan="pred", unit="m/s^2", offset="bias",
    force_words="a force while wet proportional to", lag_words="the measured deceleration (sensor low-pass)",
    wet="x")


def _result_signals(result: Any) -> dict[str, np.ndarray]:
    a = np.nan_to_num(np.asarray(result.a_dec_mps2, float))
    return {"x": np.nan_to_num(np.asarray(result.x_m, float)), "v": np.nan_to_num(np.asarray(result.v_mps, float)),
            "a_dec": a, "pred": a}


def _measured_signals(get: Any) -> dict[str, np.ndarray]:
    return {"x": get("x"), "v": get("v"), "a_dec": get("a_dec"), "pred": get("a_dec"), "chan": get("specific_force")}


LIBRARY = DirectLibrary(LIBRARY_TERMS, _library_columns, _result_signals, _measured_signals, "specific_force_mps2")

def _settings(trial: Trial | None, config: Mapping[str, Any], tables: list[Any]) -> str | None:
    """What a drop's sidecar misses: an entry speed by :func:`drop_entry_speed` (None when complete)."""
    if trial is None:
        return None
    try:
        drop_entry_speed(trial)
    except SuwaveError as exc:
        return f"no impact velocity: {exc}"
    return None


#: the accelerometer tables (the others are references), one row a line, their three axes finite
DATA = DataLayout(lambda rec: [tab for tab in rec if tab.meta.get("sensor") == "accel"] or list(rec),
                  lambda tab, cols: list(_AXES) if tab.meta.get("sensor") == "accel" else [],
                  rows_are_lines=True, settings=_settings)

KIND = TrialKind("impact", ImpactModel, _build, CONFIG_PARAMS, fitted=("C_B", "C_V"), results=("C_B", "C_V"),
                 measures_force=True, order=1, library=LIBRARY, data=DATA, colour="tab:blue",
                 doc="a drop test: an accelerometer through free fall, water entry and point C")
