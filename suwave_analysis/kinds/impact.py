"""Drop tests: predicted specific force vs the accelerometer along ``decel_axis`` (docs/model.md §3, §6).

Channel ``"specific_force"`` [m/s²] = the accelerometer's ``decel_axis`` reading, over the comparison
window from entry to point C + 30 ms; the fit also uses up to 0.1 s of free fall before entry, which
pins the bias. The prediction is ``bias + f_model(t − t_entry)`` with ``f_model = a_dec + g`` (0 in free
fall before entry). Nuisance parameters:

* ``bias`` [m/s²]: the accelerometer's offset, started at the free-fall median and fitted within
  ±0.05 g of it (±0.5 g of 0 when the record has no free fall);
* ``t_entry`` [s]: water entry in the file's clock, from the rise before the peak refined by a grid
  search against the model, then free;
* ``v0`` [m/s]: the entry speed, from ``impact_velocity_mps``, else ``drop_height_m`` (√(2gh)), else
  the free-fall duration (g·t, at least 0.2 s of free fall); free within ±10 % (±15 % when estimated
  from free fall).

A multi-drop file (.mat) gives one measurement per accelerometer table, named ``"<trial>/<table>"``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..errors import FitError
from ..units import G
from ..signals.offset import grid_offset, uniform_rate
from .base import Measurement, Phase, event_error, register_measurement
from ..signals.noise import noise_floor

__all__ = ["ImpactMeasurement", "free_fall_run", "integrate_depth"]

AFTER_C_S = 0.03  #: the comparison window ends this long after point C [s]
LEAD_S = 0.1  #: free fall before entry used by the fit [s]
FREE_FALL_G = 0.3  #: |specific force| below this (in g) counts as free fall
BIAS_TOL_G = 0.05  #: the bias is fitted within this (in g) of a measured free-fall median


def free_fall_run(f: np.ndarray, before: int, threshold: float) -> tuple[int, int] | None:
    """The longest run of ``|f| < threshold`` before index ``before``: (start, stop) indices, or None."""
    ok = np.abs(f[:before]) < threshold
    if not ok.any():
        return None
    d = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    lengths = stops - starts
    i = int(np.argmax(lengths))
    return int(starts[i]), int(stops[i])


def integrate_depth(t: np.ndarray, a_dec: np.ndarray, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and depth from a deceleration record starting at entry (trapezoidal, gaps interpolated)."""
    a = np.asarray(a_dec, dtype=float)
    ok = np.isfinite(a)
    if not ok.all() and ok.any():
        a = np.interp(t, t[ok], a[ok])
    dt = np.diff(t)
    v = v0 - np.concatenate(([0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * dt)))
    x = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)))
    return v, x


class ImpactMeasurement(Measurement):
    """One drop (see the module docstring)."""

    kind = "impact"
    config_params = {
        "mass_kg": ("m", float),
        "e_m": ("e", float),
        "phi_deg": ("phi", math.radians),
        "cone_half_angle_deg": ("cone_half_angle", math.radians),
    }

    def __init__(self, trial: Any, model: Any, name: str, table: str, options: Mapping[str, Any] | None = None
                 ) -> None:
        nose = trial.get("nose")
        if nose and getattr(model, "geometry", nose) != nose:
            model = type(model)(effects=model.effects, geometry=nose)
        super().__init__(trial, model, name, table, options)
        after_C = float(self.options.get("after_C_s", AFTER_C_S))
        tab = trial.recording.tables[table]
        axis = str(trial.get("decel_axis", "+x") or "+x").strip().lower()
        col = f"a_{axis[1]}"
        if col not in tab.columns:
            raise FitError(f"{trial.path}: trial {name!r}: decel_axis {axis!r} needs column {col!r}; table "
                           f"{table!r} has {', '.join(tab.columns)}", trial=name)
        sign = -1.0 if axis[0] == "-" else 1.0
        t = self._rebase(np.asarray(tab.t_s, dtype=float))
        f = sign * np.asarray(tab.columns[col], dtype=float)
        self._t_all, self._f_all = t, f
        fs = uniform_rate(t)
        sigma = noise_floor(f)
        fin = np.isfinite(f)
        if fin.sum() < 20:
            raise FitError(f"{trial.path}: trial {name!r}: {int(fin.sum())} finite samples; expected a drop record",
                           trial=name)
        i_peak = int(np.nanargmax(f))
        run = free_fall_run(np.where(fin, f, np.inf), i_peak, FREE_FALL_G * G)
        if run is not None and run[1] - run[0] >= 5:
            a, b = run
            core = f[a + (b - a) // 10: b - (b - a) // 10 or b]
            bias0 = float(np.nanmedian(core)) if core.size else 0.0
        else:
            a = b = None
            bias0 = 0.0
        # coarse entry: back from the peak to the last sample near the free-fall level
        thr = bias0 + max(5.0 * (sigma if np.isfinite(sigma) else 0.1), 0.02 * (f[i_peak] - bias0))
        j = i_peak
        while j > 0 and not f[j] <= thr:  # NaN (a gap) counts as above
            j -= 1
        t_thr = float(t[j])
        # entry speed
        v0, vsrc, vtol = self._entry_speed(trial, name, t, run, t_thr)
        base = self.base_values
        first = self.model.simulate(base, v0)
        t_C = float(first.t_C_s)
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
        t_entry = grid_offset(misfit, t_thr - min(0.05, 0.5 * t_C), t_thr + 2 * dt, dt / 2, refine=2)
        # a measured free fall pins the bias: it may move by what air drag and drift explain (0.05 g), not
        # by the half g a wrong model would push it; without one it is free within 0.5 g
        bias_tol = (BIAS_TOL_G if run is not None else 0.5) * G
        self._add_nuisance("bias", bias0, bias0 - bias_tol, bias0 + bias_tol, "m/s^2",
                           "accelerometer bias along the dive axis",
                           "free-fall median" if run is not None else "zero (no free fall)")
        self._add_nuisance("t_entry", t_entry, t_entry - 0.02, t_entry + 0.02, "s", "water entry in the file's clock",
                           "estimated")
        self._add_nuisance("v0", v0, v0 * (1 - vtol), v0 * (1 + vtol), "m/s", "entry speed", vsrc)
        self.window = (t_entry, t_entry + t_C + after_C)
        lead = LEAD_S
        if run is not None:
            lead = min(LEAD_S, max(0.0, t_entry - float(t[a])))
        sel = (t >= self.window[0] - lead) & (t <= self.window[1])
        self.t_s = t[sel]
        self._add_channel("specific_force", f[sel], "m/s^2", source=f)
        self._fill_sigmas(0.05 * G)
        self.window_s = max(8.0 * dt, t_C / 10.0)

    def _entry_speed(self, trial: Any, name: str, t: np.ndarray, run: tuple[int, int] | None,
                     t_thr: float) -> tuple[float, str, float]:
        v = trial.get("impact_velocity_mps")
        if v is not None:
            return float(v), "sidecar impact_velocity_mps", 0.10
        h = trial.get("drop_height_m")
        if h is not None:
            return float(np.sqrt(2.0 * G * float(h))), "sidecar drop_height_m", 0.10
        if run is not None:
            dur = t_thr - float(t[run[0]])
            if dur >= 0.2:
                return G * dur, f"free fall of {dur:.3f} s", 0.15
        raise FitError(f"{trial.path}: trial {name!r}: no entry speed: the sidecar has neither impact_velocity_mps "
                       "nor drop_height_m and there is no free fall of at least 0.2 s before entry; expected one "
                       "of them", trial=name)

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
        return {"specific_force": nvals["bias"] + self._sf(mvals, nvals["v0"], tau)}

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
                "specific_force": self._sf(mvals, nvals["v0"], tau), "immersed": (tau >= 0).astype(float)}

    def events(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[dict[str, Any]]:
        r = self.simulate(mvals, nvals["v0"])
        te, bias = nvals["t_entry"], nvals["bias"]
        y = self.channels["specific_force"].y
        sel = self.in_window & np.isfinite(y)
        t = self.t_s[sel]
        a = y[sel] - bias - G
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


def _build(trial: Any, model: Any, options: Mapping[str, Any]) -> list[Measurement]:
    rec = trial.recording
    tables = [n for n, tab in rec.tables.items() if tab.meta.get("sensor") == "accel"]
    if not tables and "accel" in rec.tables:
        tables = ["accel"]
    if not tables:
        raise FitError(f"{trial.path}: trial {trial.name!r}: no accelerometer table; expected a table with "
                       f"meta sensor 'accel' (found {', '.join(rec.tables) or 'none'})", trial=trial.name)
    if len(tables) == 1:
        return [ImpactMeasurement(trial, model, trial.name, tables[0], options)]
    return [ImpactMeasurement(trial, model, f"{trial.name}/{tab}", tab, options) for tab in tables]


register_measurement("impact", _build)
