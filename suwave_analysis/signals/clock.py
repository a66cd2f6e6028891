"""Clock alignment across sources: motion capture, drop logger, autopilot log, thrust stand.

Each source keeps its own clock (Vicon frames from 0, the autopilot's boot time, a tlog's ground-station
epoch). :func:`clock_offset` finds the offset that maps a source's clock onto a reference clock,
``t_reference = t_source + offset_s``, by cross-correlating a signal both see
(:func:`~.align.estimate_lag`, sub-sample), after removing each recording's own start so that an offset of
any size is found; its uncertainty is a delete-one-block jackknife over ``blocks`` stretches of the overlap.

Shared signals:

* :func:`align_imu_to_positions` -- the accelerometer's specific-force magnitude against ``|p'' + g ẑ|`` of
  a tracked position (Vicon Z up), which no rotation between the frames changes;
* :func:`align_throttle_to_thrust` -- a throttle against a stand's thrust (the offset then includes the
  motor's response delay: say so when it is used);
* :func:`boot_to_log_offset` -- the autopilot's boot clock on a tlog's (ground-station) clock from the boot
  times the autopilot puts in its messages (``TIMESYNC`` requests' ``ts1``, ``SYSTEM_TIME.time_boot_ms``)
  against the stamps the ground station gave them on arrival;
* :func:`system_time_offset` -- MAVLink ``SYSTEM_TIME`` (``time_unix_usec`` against ``time_boot_ms``): the
  autopilot's boot clock on the UNIX clock, with the scatter of the pairs as its uncertainty.

>>> import numpy as np
>>> t = np.arange(0, 20, 0.01)
>>> y = np.exp(-((t - 7.0) / 0.3) ** 2) + np.exp(-((t - 12.0) / 0.2) ** 2)
>>> off = clock_offset(t, y, t - 100.0, y, source="log", reference="vicon")
>>> round(off.offset_s, 3)
100.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..data import sampling_rate
from .align import estimate_lag
from .derivatives import savgol_derivative

__all__ = ["ClockOffset", "clock_offset", "align_imu_to_positions", "align_throttle_to_thrust",
           "system_time_offset", "specific_force_magnitude", "boot_to_log_offset"]

G_N = 9.81  #: gravity of the models [m/s^2] (docs/model.md)
TEMPLATE_RATIO = 0.8  #: a recording shorter than this fraction of the other is taken to lie within it
TEMPLATE_MARGIN_S = 0.5  #: the refinement after template matching searches this far either side [s]
SHOCK_S = 0.05  #: running-median window of the accelerometer magnitude against positions [s]


@dataclass(frozen=True)
class ClockOffset:
    """``t_reference = t_source + offset_s``, with its standard error.

    Attributes
    ----------
    source, reference : str
        The two clocks.
    offset_s, stderr_s : float
        Offset [s] and its standard error [s].
    correlation : float
        Normalised cross-correlation at the offset (1 for SYSTEM_TIME pairs).
    method : str
        What was correlated.
    resolution_s : float
        Grid step of the correlation [s] (the estimate is refined below it).
    """

    source: str
    reference: str
    offset_s: float
    stderr_s: float
    correlation: float
    method: str
    resolution_s: float

    def apply(self, t_s: np.ndarray) -> np.ndarray:
        """Source times on the reference clock."""
        return np.asarray(t_s, float) + self.offset_s

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly: non-finite numbers (a declared offset has no uncertainty) become None."""
        num = lambda x: float(x) if math.isfinite(x) else None  # noqa: E731
        return {"source": self.source, "reference": self.reference, "offset_s": self.offset_s,
                "stderr_s": num(self.stderr_s), "correlation": num(self.correlation), "method": self.method,
                "resolution_s": num(self.resolution_s)}


def _clean(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    return t[ok], y[ok]


def clock_offset(t_ref: np.ndarray, y_ref: np.ndarray, t_src: np.ndarray, y_src: np.ndarray, *,
                 source: str = "source", reference: str = "reference", method: str = "cross-correlation",
                 max_lag_s: float | None = None, rate_hz: float | None = None, blocks: int = 5) -> ClockOffset:
    """Offset of the source clock onto the reference clock from one signal seen by both.

    Parameters
    ----------
    t_ref, y_ref : ndarray
        Reference clock times [s] and the signal.
    t_src, y_src : ndarray
        Source clock times [s] and the same physical signal (same unit and scale).
    max_lag_s : float, optional
        Largest offset searched beyond the difference of the two starts [s] (default: the longer duration).
    rate_hz : float, optional
        Correlation grid rate (default: the faster signal's).
    blocks : int
        Jackknife blocks for the standard error (>= 3).
    source, reference : str
        Names of the two clocks, for the result.
    method : str
        How the offset was found, for the result.

    Returns
    -------
    ClockOffset
        The offset [s], its standard error and how it was found.

    Raises
    ------
    ParameterError
        Fewer than 10 samples on either side, or fewer than 3 blocks.
    """
    t_ref, y_ref = _clean(t_ref, y_ref)
    t_src, y_src = _clean(t_src, y_src)
    if t_ref.size < 10 or t_src.size < 10:
        raise ParameterError(f"clock offset {source} -> {reference}: {t_src.size} and {t_ref.size} samples; "
                             "expected at least 10 on each side")
    if blocks < 3:
        raise ParameterError(f"blocks = {blocks}; expected >= 3")
    base = float(t_ref[0] - t_src[0])
    ts = t_src + base  # both start together: the rest of the offset is a lag of any sign
    span = max(t_ref[-1] - t_ref[0], t_src[-1] - t_src[0])
    short = min(t_ref[-1] - t_ref[0], t_src[-1] - t_src[0])
    if max_lag_s is None and short <= TEMPLATE_RATIO * span:
        # one recording within the other: find it by normalised template matching, then refine near there
        rate = rate_hz or max(sampling_rate(t_ref), sampling_rate(ts))
        coarse = _template_lag(t_ref, y_ref, ts, y_src, rate)
        # the same stretch of both (a part of one that the other lacks biases the correlation)
        keep = (ts - coarse >= t_ref[0]) & (ts - coarse <= t_ref[-1])
        keep_r = (t_ref >= ts[0] - coarse) & (t_ref <= ts[-1] - coarse)
        if keep.sum() >= 10 and keep_r.sum() >= 10:
            ts, y_src, t_ref, y_ref = ts[keep], y_src[keep], t_ref[keep_r], y_ref[keep_r]
            ts, base = ts - coarse, base - coarse  # the lag left is small
            max_lag_s = max(TEMPLATE_MARGIN_S, 10.0 / rate)
    lag = estimate_lag(t_ref, y_ref, ts, y_src, max_lag_s=float(max_lag_s or span), rate_hz=rate_hz)
    offset = base - lag.lag_s
    # jackknife: drop one block of the overlap at a time and correlate again near the estimate
    lo = max(t_ref[0], ts[0] - lag.lag_s)
    hi = min(t_ref[-1], ts[-1] - lag.lag_s)
    est = []
    edges = np.linspace(lo, hi, blocks + 1)
    near = 5.0 * lag.resolution_s
    for k in range(blocks):
        keep_r = ~((t_ref >= edges[k]) & (t_ref < edges[k + 1]))
        t_s2 = ts - lag.lag_s
        keep_s = ~((t_s2 >= edges[k]) & (t_s2 < edges[k + 1]))
        if keep_r.sum() < 10 or keep_s.sum() < 10:
            continue
        yr = np.where(keep_r, y_ref, np.nan)
        ys = np.where(keep_s, y_src, np.nan)
        try:
            e = estimate_lag(t_ref, yr, t_s2, ys, max_lag_s=near, rate_hz=1.0 / lag.resolution_s)
        except ParameterError:
            continue
        est.append(e.lag_s)
    if len(est) >= 3:
        arr = np.asarray(est)
        stderr = math.sqrt((arr.size - 1) / arr.size * float(np.sum((arr - arr.mean()) ** 2)))
    else:
        stderr = lag.resolution_s
    return ClockOffset(source, reference, float(offset), float(max(stderr, 1e-3 * lag.resolution_s)),
                       float(lag.correlation), method, float(lag.resolution_s))


def _template_lag(t_a: np.ndarray, a: np.ndarray, t_b: np.ndarray, b: np.ndarray, rate: float) -> float:
    """Lag of ``b`` against ``a`` (as :func:`~.align.estimate_lag`) where the shorter lies within the longer:
    the maximum of the normalised cross-correlation of the shorter over every window of the longer (each
    window's own mean and energy, so stretches of the longer that the shorter does not cover do not count)."""
    ga = np.arange(t_a[0], t_a[-1], 1.0 / rate)
    gb = np.arange(t_b[0], t_b[-1], 1.0 / rate)
    ya, yb = np.interp(ga, t_a, a), np.interp(gb, t_b, b)
    a_is_short = ga.size <= gb.size
    tpl, lng = (ya, yb) if a_is_short else (yb, ya)
    n, m = tpl.size, lng.size
    tz = tpl - tpl.mean()
    nfft = 1 << int(np.ceil(np.log2(n + m)))
    num = np.fft.irfft(np.fft.rfft(lng, nfft) * np.conj(np.fft.rfft(tz, nfft)), nfft)[:m - n + 1]
    c1 = np.concatenate([[0.0], np.cumsum(lng)])
    c2 = np.concatenate([[0.0], np.cumsum(lng * lng)])
    s1, s2 = c1[n:] - c1[:-n], c2[n:] - c2[:-n]
    var = np.maximum(s2 - s1 * s1 / n, 1e-12 * max(float(s2.max()), 1e-300))
    r = num / (np.sqrt(var) * max(float(np.linalg.norm(tz)), 1e-300))
    k = int(np.argmax(r))
    if 0 < k < r.size - 1:  # parabolic refinement between grid points
        den = r[k - 1] - 2.0 * r[k] + r[k + 1]
        k = k + (0.5 * (r[k - 1] - r[k + 1]) / den if den < 0 else 0.0)
    if a_is_short:  # b's time gb[0] + k dt shows a's start
        return float(gb[0] + k / rate - ga[0])
    return float(gb[0] - (ga[0] + k / rate))


def specific_force_magnitude(t_s: np.ndarray, p_m: np.ndarray, *, window_s: float = 0.2, g: float = G_N,
                             up_axis: int = 2) -> np.ndarray:
    """``|p'' + g ẑ|`` [m/s^2] of positions ``p_m`` (n, 3) in axes with ``up_axis`` pointing up.

    ``p''`` is a Savitzky-Golay second derivative over ``window_s`` (motion capture noise, doubled twice).
    """
    p = np.asarray(p_m, float)
    acc = np.stack([savgol_derivative(t_s, p[:, i], window_s=window_s, deriv=2) for i in range(3)], axis=1)
    acc[:, up_axis] += g
    return np.linalg.norm(acc, axis=1)


def align_imu_to_positions(t_pos: np.ndarray, p_m: np.ndarray, t_imu: np.ndarray, a_mps2: np.ndarray, *,
                           window_s: float = 0.2, source: str = "autopilot", reference: str = "motion capture",
                           up_axis: int = 2, median_s: float = SHOCK_S) -> ClockOffset:
    """Offset of an IMU's clock onto a motion-capture clock: ``|f|`` against ``|p'' + g ẑ|``.

    The accelerometer magnitude goes through a running median over ``median_s`` (a shock shorter than
    about half of it -- a latch closing, a water slap -- is felt by the accelerometer but is a mere kink in
    the positions, and would pull the correlation), then is smoothed over the same window as the positions
    (a Savitzky-Golay filter of order 3), so both signals have the same bandwidth.
    """
    from scipy.ndimage import median_filter

    from .derivatives import savgol_smooth

    t_imu = np.asarray(t_imu, float)
    mag = np.linalg.norm(np.asarray(a_mps2, float), axis=1)
    if median_s > 0 and t_imu.size > 2:
        k = int(round(median_s / float(np.median(np.diff(t_imu))))) | 1
        mag = median_filter(mag, size=k, mode="nearest") if k > 1 else mag
    mag_s = savgol_smooth(t_imu, mag, window_s=window_s)
    ref = specific_force_magnitude(t_pos, p_m, window_s=window_s, up_axis=up_axis)
    return clock_offset(t_pos, ref, t_imu, mag_s, source=source, reference=reference,
                        method="|specific force| against |p'' + g| of the tracked position")


def align_throttle_to_thrust(t_thrust: np.ndarray, thrust_N: np.ndarray, t_throttle: np.ndarray,
                             throttle: np.ndarray, *, source: str = "autopilot",
                             reference: str = "thrust stand") -> ClockOffset:
    """Offset of an autopilot clock onto a thrust stand's from throttle against thrust (both normalised).

    The result includes the motor's response delay (onset and time constant): it aligns commands with
    their effect, not the instants the clocks share.
    """
    y = np.asarray(thrust_N, float)
    c = np.asarray(throttle, float)
    y = (y - np.nanmin(y)) / max(float(np.nanmax(y) - np.nanmin(y)), 1e-12)
    c = (c - np.nanmin(c)) / max(float(np.nanmax(c) - np.nanmin(c)), 1e-12)
    return clock_offset(t_thrust, y, t_throttle, c, source=source, reference=reference,
                        method="throttle against thrust (includes the motor's response delay)")


def system_time_offset(t_boot_s: np.ndarray, t_unix_s: np.ndarray, *, source: str = "autopilot boot clock",
                       reference: str = "UNIX time") -> ClockOffset:
    """Boot clock -> UNIX clock from MAVLink ``SYSTEM_TIME`` pairs (``time_boot_ms``, ``time_unix_usec``).

    The offset is the median of ``unix - boot``; its standard error the scatter of the pairs (robust, MAD)
    over the square root of their number, at least the 1 ms resolution of ``time_boot_ms`` / sqrt(12).
    """
    tb, tu = _clean(t_boot_s, t_unix_s)
    ok = tu > 0  # an autopilot without GPS time sends 0
    if ok.sum() < 1:
        raise ParameterError(f"{source}: no SYSTEM_TIME pair with a UNIX time; expected time_unix_usec > 0")
    d = tu[ok] - tb[ok]
    med = float(np.median(d))
    mad = 1.4826 * float(np.median(np.abs(d - med)))
    stderr = max(mad / math.sqrt(d.size), 1e-3 / math.sqrt(12.0))
    return ClockOffset(source, reference, med, stderr, 1.0, "SYSTEM_TIME pairs", 1e-3)


def boot_to_log_offset(rec: Any) -> ClockOffset:
    """Autopilot boot clock -> a tlog's stamps, from ``TIMESYNC`` requests and ``SYSTEM_TIME``.

    Every such message carries the autopilot's boot time when it was sent and the tlog stamp when the
    ground station received it: ``stamp - boot`` is the offset plus the link delay, which is never negative,
    so the offset is the smallest difference; its standard error is the robust scatter (MAD) of the
    differences (the delay's jitter), at least 1 ms / sqrt(12).

    Raises
    ------
    ParameterError
        The recording has neither ``TIMESYNC`` requests (``tc1 == 0``) nor ``SYSTEM_TIME`` boot times.
    """
    diffs = []
    used = []
    ts = rec.tables.get("TIMESYNC")
    if ts is not None and {"tc1", "ts1"} <= set(ts.columns):
        req = (np.asarray(ts.columns["tc1"], float) == 0) & (np.asarray(ts.columns["ts1"], float) > 0)
        diffs.append(np.asarray(ts.t_s, float)[req] - np.asarray(ts.columns["ts1"], float)[req])
        used.append(f"TIMESYNC ({int(req.sum())})")
    st = rec.tables.get("SYSTEM_TIME")
    if st is not None and "time_boot_ms" in st.columns:
        boot = np.asarray(st.columns["time_boot_ms"], float)
        ok = boot > 0
        diffs.append(np.asarray(st.t_s, float)[ok] - boot[ok])
        used.append(f"SYSTEM_TIME ({int(ok.sum())})")
    d = np.concatenate(diffs) if diffs else np.zeros(0)
    d = d[np.isfinite(d)]
    if d.size == 0:
        raise ParameterError(f"{getattr(rec, 'path', 'recording')}: no TIMESYNC request and no SYSTEM_TIME boot "
                             "time; expected a tlog with either")
    mad = 1.4826 * float(np.median(np.abs(d - np.median(d))))
    return ClockOffset("autopilot boot clock", "tlog stamps", float(np.min(d)), max(mad, 1e-3 / math.sqrt(12.0)),
                       1.0, "smallest (tlog stamp - boot time) of " + ", ".join(used) + " (link delay >= 0)", 1e-3)
