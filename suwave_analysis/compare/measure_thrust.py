"""Thrust stand trials: predicted thrust (plus a tare) vs the load cell (docs/model.md §1, §6).

The noise floor is the standard deviation of everything above 100 Hz for logs sampled above 500 Hz
(the step model's bandwidth is 1.6 Hz, so load-cell noise and the propeller's vibration at the rotor
frequency are both noise for it; a stand resonance below 100 Hz is not), see
:func:`~suwave_analysis.compare.metrics.band_noise_floor`; slower logs, or ``noise_band_hz=None``, use the
differencing estimator (white noise only). Channel ``"thrust"`` [N] over the comparison window ``[t_cmd, t_cmd + 2 s]``; the fit also uses the
0.3 s before the command (the tare window). Nuisance parameters:

* ``tare`` [N]: the load-cell offset, started at the mean over ``[t_cmd − 0.3 s, t_cmd)`` (§1.3);
* ``t_cmd`` [s]: the command time in the file's clock. Taken from the sidecar's ``t_command_s`` and
  held; or from the ESC/command column (the first sample at the new level) and refined within the
  sample period before it; otherwise estimated by a grid search against the model and left free
  (±0.5 s). It is held when a fitted model parameter has the same effect (the onset ``t0``, a dead
  time): :class:`~.problem.ComparisonProblem` checks the Jacobian columns.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
from scipy import signal as sps

from ..errors import ChannelNotFoundError, FitError
from .align import detect_step, grid_offset, uniform_rate
from .locate import Phase
from .measure import Measurement, register_measurement
from .metrics import band_noise_floor, event_error

__all__ = ["ThrustMeasurement", "rise_time", "steady_value"]

WINDOW_S = 2.0  #: comparison window after the command [s]
TARE_S = 0.3  #: tare window before the command [s]
GAIN_TOL = 0.05  #: a log's thrust gain is fitted within ±5 %
NOISE_BAND_HZ = 100.0  #: default: content above this is noise for the step model (logs sampled above 500 Hz) [Hz]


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

    def __init__(self, trial: Any, model: Any, name: str, table: str = "thrust",
                 options: Mapping[str, Any] | None = None) -> None:
        super().__init__(trial, model, name, table, options)
        self._duration = float(self.options.get("duration_s", WINDOW_S))
        rec = trial.recording
        try:
            tab = rec.table(table)
        except ChannelNotFoundError:
            raise FitError(f"{trial.path}: trial {name!r}: no thrust table; expected a thrust-stand recording "
                           f"with table 'thrust' (found {', '.join(rec.tables) or 'none'})", trial=name) from None
        if "thrust" not in tab.columns:
            raise FitError(f"{trial.path}: table 'thrust' has no column 'thrust'; found {', '.join(tab.columns)}",
                           trial=name)
        t_all = self._rebase(np.asarray(tab.t_s, dtype=float))
        y_all = np.asarray(tab.columns["thrust"], dtype=float)
        self._t_all, self._y_all = t_all, y_all
        self._cmd = None
        for col in ("esc", "command"):
            if col in tab.columns:
                self._cmd = (col, np.asarray(tab.columns[col], dtype=float))
                break
        t_cmd = self._config_time("t_command_s")
        source = "sidecar"
        if t_cmd is None and self._cmd is not None:
            t_cmd, source = detect_step(t_all, self._cmd[1]), f"{self._cmd[0]} column"
            if not np.isfinite(t_cmd):
                t_cmd = None
        known = t_cmd is not None
        if not known:
            t_cmd, source = self._estimate_command(), "estimated"
        t_cmd = float(t_cmd)
        pre = (t_all >= t_cmd - TARE_S) & (t_all < t_cmd) & np.isfinite(y_all)
        tare = float(np.mean(y_all[pre])) if pre.any() else 0.0
        span = max(0.5, 0.2 * float(np.nanmax(np.abs(y_all)) if np.isfinite(y_all).any() else 1.0))
        self._add_nuisance("tare", tare, tare - span, tare + span, "N", "load-cell offset (tare)",
                           "pre-command mean" if pre.any() else "zero (no pre-command samples)")
        fs_all = uniform_rate(t_all)
        if source == "sidecar":
            lo_t, hi_t, vary = t_cmd - 0.5, t_cmd + 0.5, False
        elif known:  # from a sampled command column: the step lies within the sample before
            dt = 1.0 / fs_all if np.isfinite(fs_all) else 0.01
            lo_t, hi_t, vary = t_cmd - 1.5 * dt, t_cmd + 0.25 * dt, True
        else:
            lo_t, hi_t, vary = t_cmd - 0.5, t_cmd + 0.5, True
        self._add_nuisance("t_cmd", t_cmd, lo_t, hi_t, "s", "command time in the file's clock", source, vary=vary)
        # a per-log gain (battery state, load-cell calibration), as a per-experiment nuisance; with T_ss
        # fitted, one log's gain is held (compare.problem: a nuisance degenerate with a shared parameter)
        self._add_nuisance("gain", 1.0, 1.0 - GAIN_TOL, 1.0 + GAIN_TOL, "1", "thrust gain of this log", "one")
        self.command_known = known
        self.window = (t_cmd, t_cmd + self._duration)
        # fitted samples include the tare window before the command (it pins the tare); metrics use the window
        sel = (t_all >= self.window[0] - TARE_S) & (t_all <= self.window[1])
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
        fs = uniform_rate(self.t_s)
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
        fs = uniform_rate(t)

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
        fs = uniform_rate(self.t_s)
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


def _build(trial: Any, model: Any, options: Mapping[str, Any]) -> list[Measurement]:
    return [ThrustMeasurement(trial, model, trial.name, options=options)]


register_measurement("thrust", _build)
