"""Thrust stand trials (docs/model.md §1, §6): the step's preprocessing, decided once, and its measurement.

**Preprocessing** (used by ``suwave fit thrust`` and by ``compare``/``diagnose`` alike):

1. **Table**: the recording's ``thrust`` table (else the first with a ``thrust`` column), sorted by time,
   duplicate times and gaps dropped (:func:`thrust_table`).
2. **Command time**, one precedence (:func:`command_times`): the sidecar's ``t_command_s``; else every
   up-step of the first of :data:`COMMAND_COLUMNS` (``command``, then ``esc``: the stand's logged input
   before its echo at the ESC) that the table has, found by
   :func:`~suwave_analysis.signals.events.detect_steps` (a jump between two samples of more than 10 % of
   the range and 10 noise levels; a ramp is not a step) and placed at the midpoint between the last
   sample at the old level and the first at the new one, known to ± half that interval; else none (the
   fit refuses the log; the comparison estimates the time against the model).
3. **Tare**: the mean over :func:`tare_window` before the command: 0.3 s (docs/model.md §1.3), or 5
   sample periods on a slow stand.

**Measurement**: the noise floor is the standard deviation of everything above 100 Hz for logs sampled
above 500 Hz (the step model's bandwidth is 1.6 Hz, so load-cell noise and the propeller's vibration at
the rotor frequency are both noise for it; a stand resonance below 100 Hz is not), see
:func:`~suwave_analysis.signals.noise.band_noise_floor`; slower logs, or ``noise_band_hz=None``, use the
differencing estimator (white noise only). Channel ``"thrust"`` [N] over the comparison window
``[t_cmd, t_cmd + 2 s]``; the fit also uses the tare window before the command. Nuisance parameters:

* ``tare`` [N]: the load-cell offset, started at the tare (3);
* ``t_cmd`` [s]: the command time in the file's clock (2). From the sidecar: held. From a command
  column: free within the sample interval around the step. Otherwise estimated by a grid search
  against the model and left free (±0.5 s). It is held when a fitted model parameter has the same
  effect (the onset ``t0``, a dead time): :class:`~suwave_analysis.compare.problem.ComparisonProblem`
  checks the Jacobian columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from scipy import signal as sps

from ..data import sampling_rate
from ..errors import FitError
from ..ingest.campaign import Trial
from ..models.thrust import ThrustModel
from ..signals.events import detect_steps, robust_std
from ..signals.noise import band_noise_floor
from ..signals.offset import grid_offset
from . import basis
from .base import DirectLibrary, Measurement, Phase, event_error
from .registry import DataLayout, TrialKind

__all__ = ["ThrustMeasurement", "CommandTimes", "thrust_table", "command_times", "tare_window", "rise_time",
           "steady_value", "COMMAND_COLUMNS", "TARE_S"]

CONFIG_PARAMS: dict = {}  #: a thrust trial's sidecar sets no model parameter (t_command_s is a time)
COMMAND_COLUMNS = ("command", "esc")  #: where a command step is searched, in this order
WINDOW_S = 2.0  #: comparison window after the command [s]
TARE_S = 0.3  #: tare window before the command [s] (docs/model.md §1.3)
TARE_MIN_SAMPLES = 5  #: on a slow stand the tare window spans at least this many sample periods
GAIN_TOL = 0.05  #: a log's thrust gain is fitted within ±5 %
NOISE_BAND_HZ = 100.0  #: default: content above this is noise for the step model (logs sampled above 500 Hz) [Hz]


@dataclass(frozen=True)
class CommandTimes:
    """The command steps of a thrust trial (step 2 of the module docstring).

    Attributes
    ----------
    times_s : tuple of float
        Command times in the file's clock [s] (empty: none found).
    source : str
        ``"sidecar"``, the column (``"command"``, ``"esc"``), or ``"none"``.
    resolution_s : tuple of float
        Per step, the interval between the samples around it (0 from the sidecar) [s]: the time is
        their midpoint, known to ± half of it.
    """

    times_s: tuple[float, ...]
    source: str
    resolution_s: tuple[float, ...] = ()


def thrust_table(trial: Trial) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """``(table, t_s, thrust_N, rows)``: the thrust samples sorted, gaps and repeated times dropped (step 1)."""
    rec = trial.recording
    tab = rec.tables.get("thrust")
    if tab is None or "thrust" not in tab.columns:
        cands = [t for t in rec.tables.values() if "thrust" in t.columns]
        if not cands:
            raise FitError(f"{trial.path}: no table 'thrust' with a column 'thrust' [N]; found tables "
                           f"{', '.join(rec.tables) or 'none'}", trial=str(trial.path))
        tab = cands[0]
    t = np.asarray(tab.t_s, float)
    y = np.asarray(tab.columns["thrust"], float)
    ok = np.isfinite(y) & np.isfinite(t)
    order = np.argsort(t[ok], kind="stable")
    keep = np.flatnonzero(ok)[order]
    t, y = t[keep], y[keep]
    uniq = np.concatenate([[True], np.diff(t) > 0])
    return tab, t[uniq], y[uniq], keep[uniq]


def command_times(trial: Trial, tab: Any, rows: np.ndarray) -> CommandTimes:
    """The command steps by the one precedence of step 2 (``rows`` as from :func:`thrust_table`).

    A command column with no step in it is an error (FitError naming its range): the log says where the
    command is, and it does not show one.
    """
    t_cmd = trial.get("t_command_s")
    if t_cmd is not None:
        return CommandTimes((float(t_cmd),), "sidecar", (0.0,))
    for col in COMMAND_COLUMNS:
        if col not in tab.columns:
            continue
        c = np.asarray(tab.columns[col], float)[rows]
        t = np.asarray(tab.t_s, float)[rows]
        ok = np.isfinite(c)
        if ok.sum() < 3:
            continue
        span = float(np.nanmax(c) - np.nanmin(c))
        # a step is a jump between consecutive samples (a ramp is not a step)
        min_step = max(0.1 * span, 10 * robust_std(c[ok])) if span > 0 else None
        steps = detect_steps(t[ok], c[ok], min_step=min_step, direction="up", settle_samples=1)
        if not steps:
            unit = tab.units.get(col, "")
            lo_, hi_ = float(np.nanmin(c)), float(np.nanmax(c))
            if unit == "s":  # an ESC pulse width, stored in SI: show it in µs as the user knows it
                rng_ = f"{lo_ * 1e6:.6g} ... {hi_ * 1e6:.6g} µs, range {span * 1e6:.4g} µs"
            else:
                rng_ = f"{lo_:.6g} ... {hi_:.6g} {unit}, range {span:.4g} {unit}".rstrip()
            raise FitError(f"{trial.path}: no throttle step found in column {col!r} ({rng_}); expected an "
                           "up-step (a jump between two samples of > 10 % of the range), or give t_command_s "
                           "in the sidecar", trial=str(trial.path))
        # the command happened between the last sample at the old level and the first at the new one
        times, res = [], []
        for e in steps:
            j = int(np.clip(np.searchsorted(t, e.t_s), 1, t.size - 1))
            r = float(t[j] - t[j - 1])
            times.append(float(e.t_s) - 0.5 * r)
            res.append(r)
        return CommandTimes(tuple(times), col, tuple(res))
    return CommandTimes((), "none", ())


def tare_window(t: np.ndarray) -> float:
    """The tare window before the command [s] (step 3): :data:`TARE_S`, or 5 sample periods on a slow stand."""
    fs = sampling_rate(t)
    return max(TARE_S, TARE_MIN_SAMPLES / fs) if np.isfinite(fs) and fs > 0 else TARE_S


def steady_value(t: np.ndarray, y: np.ndarray, t_end: float, span: float = 0.5) -> float:
    """Mean of ``y`` over the last ``span`` seconds before ``t_end`` (gaps ignored)."""
    sel = (t > t_end - span) & (t <= t_end) & np.isfinite(y)
    return float(np.mean(y[sel])) if sel.any() else float("nan")


def rise_time(t: np.ndarray, y: np.ndarray, final: float, lo: float = 0.1, hi: float = 0.9) -> float:
    """10–90 % rise time [s] of a step response ``y`` towards ``final`` (linear interpolation, NaN if none)."""
    if not np.isfinite(final) or final <= 0:
        return float("nan")

    def crossing(level: float) -> float:
        ok = np.isfinite(y)
        tt, yy = t[ok], y[ok]
        idx = np.flatnonzero(yy >= level)
        if idx.size == 0:
            return float("nan")
        i = int(idx[0])
        if i == 0:
            return float(tt[0])
        w = (level - yy[i - 1]) / (yy[i] - yy[i - 1]) if yy[i] != yy[i - 1] else 1.0
        return float(tt[i - 1] + w * (tt[i] - tt[i - 1]))

    return crossing(hi * final) - crossing(lo * final)


class ThrustMeasurement(Measurement):
    """One thrust-stand trial (see the module docstring)."""

    kind = "thrust"
    config_params = CONFIG_PARAMS

    def __init__(self, trial: Trial, model: Any, name: str, table: str = "thrust",
                 options: Mapping[str, Any] | None = None) -> None:
        super().__init__(trial, model, name, table, options)
        self._duration = float(self.options.get("duration_s", WINDOW_S))
        tab, _, _, rows = thrust_table(trial)
        t_all = self._rebase(np.asarray(tab.t_s, dtype=float))
        y_all = np.asarray(tab.columns["thrust"], dtype=float)
        self._t_all, self._y_all = t_all, y_all
        col = next((c for c in COMMAND_COLUMNS if c in tab.columns), None)
        self._cmd = None if col is None else (col, np.asarray(tab.columns[col], dtype=float))
        try:
            self.commands = command_times(trial, tab, rows)
        except FitError:  # a command column without a step: estimated against the model below
            self.commands = CommandTimes((), "none", ())
        known = bool(self.commands.times_s)
        source = self.commands.source
        if known:
            t_cmd = self.commands.times_s[0] - self.t_ref_s
        else:
            t_cmd, source = self._estimate_command(), "estimated"
        t_cmd = float(t_cmd)
        self.tare_s = tare_window(t_all[np.isfinite(y_all)])
        pre = (t_all >= t_cmd - self.tare_s) & (t_all < t_cmd) & np.isfinite(y_all)
        tare = float(np.mean(y_all[pre])) if pre.any() else 0.0
        span = max(0.5, 0.2 * float(np.nanmax(np.abs(y_all)) if np.isfinite(y_all).any() else 1.0))
        self._add_nuisance("tare", tare, tare - span, tare + span, "N", "load-cell offset (tare)",
                           "pre-command mean" if pre.any() else "zero (no pre-command samples)")
        fs_all = sampling_rate(t_all)
        if source == "sidecar":
            lo_t, hi_t, vary = t_cmd - 0.5, t_cmd + 0.5, False
        elif known:  # from a sampled command column: the step lies between the samples around the midpoint
            dt = self.commands.resolution_s[0]
            lo_t, hi_t, vary = t_cmd - 1.0 * dt, t_cmd + 0.75 * dt, True
            source = f"{source} column"
        else:
            lo_t, hi_t, vary = t_cmd - 0.5, t_cmd + 0.5, True
        self._add_nuisance("t_cmd", t_cmd, lo_t, hi_t, "s", "command time in the file's clock", source, vary=vary)
        # a per-log gain (battery state, load-cell calibration), as a per-experiment nuisance; with T_ss
        # fitted, one log's gain is held (compare.problem: a nuisance degenerate with a shared parameter)
        self._add_nuisance("gain", 1.0, 1.0 - GAIN_TOL, 1.0 + GAIN_TOL, "1", "thrust gain of this log", "one")
        self.command_known = known
        self.window = (t_cmd, t_cmd + self._duration)
        # fitted samples include the tare window before the command (it pins the tare); metrics use the window
        sel = (t_all >= self.window[0] - self.tare_s) & (t_all <= self.window[1])
        self.t_s = t_all[sel]
        if self.t_s.size < 5:
            raise FitError(f"{trial.path}: trial {name!r}: only {self.t_s.size} samples in the comparison window "
                           f"[{self.window[0]:.3f}, {self.window[1]:.3f}] s; expected at least 5", trial=name)
        # the step model is slow (τ ≈ 0.1 s: 1.6 Hz): everything above NOISE_BAND_HZ (load-cell noise, the
        # propeller's vibration at the rotor frequency) is measurement noise for it; options["noise_band_hz"]
        # changes the band, None keeps only the white (near-Nyquist) noise, so a vibration shows as model error
        band = self.options.get("noise_band_hz", NOISE_BAND_HZ)
        sigma = None
        if band is not None:
            band = float(band)
            if np.isfinite(fs_all) and band < 0.2 * fs_all and np.isfinite(y_all).sum() > 8 * fs_all / band:
                sigma = band_noise_floor(y_all, fs_all, band)
        self._add_channel("thrust", y_all[sel], "N", source=y_all, sigma=sigma)
        self._fill_sigmas(0.02)
        fs = sampling_rate(self.t_s)
        self.window_s = max(0.1, 10.0 / fs) if np.isfinite(fs) else 0.1

    def _estimate_command(self) -> float:
        """Grid search of the command time: the model (defaults, zero tare) against the thrust."""
        t, y = self._t_all, self._y_all
        ok = np.isfinite(y)
        if ok.sum() < 10:
            raise FitError(f"{self.trial.path}: trial {self.name!r}: too few thrust samples to find the command "
                           "time; give t_command_s in the sidecar", trial=self.name)
        t, y = t[ok], y[ok]
        y0 = float(np.median(y[: max(3, y.size // 20)]))
        vals = self.base_values
        fs = sampling_rate(t)

        def misfit(tc: float) -> float:
            sel = (t >= tc - TARE_S) & (t <= tc + self._duration)
            if sel.sum() < 5:
                return float("inf")
            pred = self._thrust(vals, t[sel] - tc) + y0
            return float(np.mean((pred - y[sel]) ** 2))

        lo, hi = float(t[0]) + TARE_S * 0.0, float(t[-1]) - 0.2
        step = max(1.0 / fs if np.isfinite(fs) else 0.01, (hi - lo) / 400.0)
        return grid_offset(misfit, lo, max(hi, lo + step), step)

    # ------------------------------------------------------------------ model
    def _thrust(self, mvals: Mapping[str, float], tau: np.ndarray) -> np.ndarray:
        return np.asarray(self.model.simulate(dict(mvals), tau).thrust_N, dtype=float)

    def _simulate(self, mvals: dict[str, float], *extra: float) -> Any:
        return None  # analytic: nothing worth caching

    def predict(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        tau = self.t_s - nvals["t_cmd"]
        return {"thrust": nvals.get("gain", 1.0) * self._thrust(mvals, tau) + nvals["tare"]}

    def signals(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        tau = self.t_s - nvals["t_cmd"]
        T = nvals.get("gain", 1.0) * self._thrust(mvals, tau)
        out = {"t_from_command_s": tau, "T": T, "dT_dt": np.gradient(T, self.t_s) if T.size > 1 else T * 0}
        if self._cmd is not None:
            out[self._cmd[0]] = np.interp(self.t_s, self._t_all, self._cmd[1])
        return out

    def _filtered_measured(self) -> np.ndarray:
        """The measured thrust filtered as docs/model.md §1.2 (6th-order Butterworth at 8 Hz, forward-backward)."""
        y = self.channels["thrust"].y
        fs = sampling_rate(self.t_s)
        ok = np.isfinite(y)
        if not np.isfinite(fs) or fs <= 2 * 8.0 * 1.2 or ok.sum() < 40 or not ok.all():
            return y
        sos = sps.butter(6, 8.0, btype="low", fs=fs, output="sos")
        return sps.sosfiltfilt(sos, y)

    def events(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[dict[str, Any]]:
        t = self.t_s
        meas = self._filtered_measured() - nvals["tare"]
        pred = self.predict(mvals, nvals)["thrust"] - nvals["tare"]
        end = self.window[1]
        ss_m, ss_p = steady_value(t, meas, end), steady_value(t, pred, end)
        return [event_error("T_ss", ss_m, ss_p, "N"),
                event_error("rise_time", rise_time(t, meas, ss_m), rise_time(t, pred, ss_p), "s")]

    def phases(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[Phase]:
        """Onset (until the predicted thrust reaches 5 % of its final value), rise (to 95 %), steady state."""
        w0, w1 = self.window
        tt = np.linspace(w0, w1, 2001)
        T = self._thrust(mvals, tt - nvals["t_cmd"])
        final = float(T[-1])
        if not np.isfinite(final) or final <= 0:
            return [Phase("onset", w0, w1)]
        a = float(tt[np.argmax(T >= 0.05 * final)])
        b = float(tt[np.argmax(T >= 0.95 * final)])
        return [Phase("onset", w0, a), Phase("rise", a, b), Phase("steady state", b, w1)]


def _build(trial: Trial, model: Any, options: Mapping[str, Any]) -> list[Measurement]:
    return [ThrustMeasurement(trial, model, trial.name, options=options)]


#: direct discovery's candidate terms on a stand log, from the declared basis (kinds.basis): monomials of
#: the thrust T up to degree 3, a tare, drifts and drifts times T (a time-varying thrust), lags of T
LIBRARY_TERMS, _library_columns = basis.direct_library(
    "thrust", (("T", False),), chan="T", unit="N", offset="tare", force_words="a thrust change proportional to",
    lag_words="the thrust (a further rotor pole or a load-cell low-pass)", drifts_times_chan=True,
    drift_from_zero=True)


def _result_signals(result: Any) -> dict[str, np.ndarray]:
    return {"T": np.asarray(result.thrust_N, float)}


def _measured_signals(get: Any) -> dict[str, np.ndarray]:
    T = get("T")
    return {"T": T, "chan": T}


LIBRARY = DirectLibrary(LIBRARY_TERMS, _library_columns, _result_signals, _measured_signals, "thrust_N")

def _settings(trial: Trial | None, config: Mapping[str, Any], tables: list[Any]) -> str | None:
    """What a stand log's sidecar misses: a command time, from ``t_command_s`` or a command column."""
    if config.get("t_command_s") is not None:
        return None
    tab = next(iter(tables), None)
    if tab is None or not (set(COMMAND_COLUMNS) & set(tab.columns)):
        return ("no throttle command: the sidecar gives no t_command_s and the file has no "
                f"{' or '.join(map(repr, COMMAND_COLUMNS))} column")
    return None


#: the tables with a thrust column, one row a line, the thrust finite
DATA = DataLayout(lambda rec: [tab for tab in rec if "thrust" in tab.columns] or list(rec),
                  lambda tab, cols: ["thrust"] if "thrust" in cols else [], rows_are_lines=True, settings=_settings)

KIND = TrialKind("thrust", ThrustModel, _build, CONFIG_PARAMS, fitted=("T_ss", "tau", "t0"),
                 results=("T_ss_N", "tau_s", "t0_s"), measures_force=True, analytic=True, order=0, library=LIBRARY,
                 data=DATA, pooled_trials_key="logs", colour="tab:orange",
                 doc="a thrust-stand step: load cell and ESC/command column")
