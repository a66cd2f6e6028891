"""Event detection with sub-sample timing.

Every detector returns :class:`Event` records: ``kind``, time ``t_s`` (interpolated between
samples), ``index`` (the first sample at or after the event), a ``confidence`` in [0, 1] (how far the
event stands out of the noise) and a ``level`` (the signal value that characterises it).

* :func:`detect_steps` -- throttle steps in a command or ESC pulse-width column (several per file).
* :func:`detect_onset` -- when a response (thrust) starts rising out of its pre-step noise.
* :func:`detect_free_fall` -- segments where the specific force is ≈ 0 for at least a duration.
* :func:`detect_water_entry` -- the contact after a free fall (linear back-extrapolation of the rise).
* :func:`detect_peak` -- a maximum, refined with a parabola through its neighbours.
* :func:`detect_zero_crossing` -- e.g. point C of a dive (v = 0), by linear interpolation.

>>> import numpy as np
>>> t = np.arange(0, 1, 0.01); cmd = np.where(t >= 0.5, 1.0, 0.0)
>>> [round(e.t_s, 3) for e in detect_steps(t, cmd)]
[0.5]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..data import median_step
from .align import parabolic_peak

__all__ = ["Event", "detect_steps", "detect_onset", "detect_free_fall", "detect_water_entry", "detect_peak",
           "detect_zero_crossing", "robust_std"]


@dataclass(frozen=True)
class Event:
    """A detected event.

    Attributes
    ----------
    kind : str
        ``"throttle_step"``, ``"onset"``, ``"free_fall"``, ``"water_entry"``, ``"peak"``, ``"zero_crossing"``.
    t_s : float
        Time of the event [s], interpolated between samples.
    index : int
        First sample at or after ``t_s``.
    confidence : float
        In [0, 1]: 1 when the event stands far out of the noise.
    level : float
        A characteristic value (step height, peak value, mean level of a segment), unit of the signal.
    t_end_s : float, optional
        End of a segment event (free fall) [s].
    extra : dict
        Detector-specific details (levels before/after, noise, ...).
    """

    kind: str
    t_s: float
    index: int
    confidence: float
    level: float
    t_end_s: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def duration_s(self) -> float | None:
        """``t_end_s - t_s`` [s] for an event with an end, else None."""
        return None if self.t_end_s is None else self.t_end_s - self.t_s

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (kind, time, index, confidence, level, end and the extra fields)."""
        return {"kind": self.kind, "t_s": self.t_s, "index": self.index, "confidence": self.confidence,
                "level": self.level, "t_end_s": self.t_end_s, **self.extra}


def robust_std(x: np.ndarray) -> float:
    """Noise level from the median absolute deviation of first differences (insensitive to steps)."""
    d = np.diff(np.asarray(x, float)[np.isfinite(x)])
    if d.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def _check(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 3:
        raise ParameterError(f"t_s and values must be 1-D of equal length >= 3; got {t.shape} and {y.shape}")
    return t, y


def _crossing(t: np.ndarray, y: np.ndarray, i: int, level: float) -> float:
    """Time where the segment (i-1, i) crosses ``level`` (linear interpolation)."""
    y0, y1 = y[i - 1], y[i]
    if y1 == y0:
        return float(t[i])
    w = float(np.clip((level - y0) / (y1 - y0), 0.0, 1.0))
    return float(t[i - 1] + w * (t[i] - t[i - 1]))


def detect_steps(t_s: np.ndarray, command: np.ndarray, *, min_step: float | None = None,
                 direction: str = "up", settle_samples: int = 3, jump: str = "first") -> list[Event]:
    """Steps of a command (throttle fraction, ESC pulse width [s]).

    A step is a change of the command by more than ``min_step`` (default: a quarter of the command's
    range, at least 10 noise levels) completed within ``settle_samples`` samples. Its time is where the
    command crosses the midpoint of its levels before and after; when the command jumps in a single
    sample there is no intermediate value to interpolate and ``jump`` decides: ``"first"`` (default)
    takes the time of the first sample at the new level (a sample-and-hold log records a command at the
    instant it takes effect), ``"mid"`` the midpoint between the two samples.

    Parameters
    ----------
    t_s, command : ndarray
        Time stamps [s] and command values.
    min_step : float, optional
        Smallest change counted as a step (command units); default above.
    direction : {"up", "down", "both"}
        Which steps to report.
    settle_samples : int
        Samples within which a step must complete.
    jump : {"first", "mid"}
        Time of a single-sample jump: the first sample at the new level, or the midpoint.

    Returns
    -------
    list of Event
        The steps, in time order.
    """
    t, y = _check(t_s, command)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if y.size < 3:
        return []
    noise = robust_std(y)
    rng_ = float(np.max(y) - np.min(y))
    if rng_ == 0:
        return []
    thr = min_step if min_step is not None else max(0.25 * rng_, 10 * noise)
    # candidate: change over settle_samples exceeds thr; group consecutive candidates
    k = max(1, int(settle_samples))
    change = y[k:] - y[:-k]
    cand = np.flatnonzero(np.abs(change) > thr)
    events: list[Event] = []
    if cand.size == 0:
        return events
    groups = np.split(cand, np.flatnonzero(np.diff(cand) > 1) + 1)
    for g in groups:
        a, b = int(g[0]), int(g[-1]) + k  # the change happens within samples a..b
        lo_i = max(0, a - 5)
        hi_i = min(y.size, b + 6)
        before = float(np.median(y[lo_i:a + 1]))
        after = float(np.median(y[b:hi_i]))
        height = after - before
        if abs(height) <= thr or (direction == "up" and height < 0) or (direction == "down" and height > 0):
            continue
        mid = 0.5 * (before + after)
        seg = y[a:b + 1]
        rel = (seg - mid) * np.sign(height)
        j = int(np.argmax(rel > 0))  # first sample beyond the midpoint
        i = a + j
        if i == 0:
            continue
        single = abs(y[i] - after) <= 0.1 * abs(height) and abs(y[i - 1] - before) <= 0.1 * abs(height)
        if single:
            ts = float(t[i]) if jump == "first" else float(0.5 * (t[i - 1] + t[i]))
        else:
            ts = _crossing(t, y, i, mid)
        conf = float(np.clip(1.0 - 10.0 * noise / abs(height), 0.0, 1.0))
        events.append(Event("throttle_step", ts, int(i), conf, height,
                            extra={"before": before, "after": after, "noise": noise}))
    # merge duplicates (a slow edge may yield overlapping groups)
    merged: list[Event] = []
    for e in events:
        if merged and e.index - merged[-1].index <= k and np.sign(e.level) == np.sign(merged[-1].level):
            continue
        merged.append(e)
    return merged


def detect_onset(t_s: np.ndarray, y: np.ndarray, *, t_from_s: float, baseline_s: float = 0.3,
                 k_sigma: float = 6.0, hold_samples: int = 5) -> Event | None:
    """First time after ``t_from_s`` when ``y`` leaves its baseline for good.

    The baseline (mean and noise) is taken over ``[t_from_s − baseline_s, t_from_s)``; the onset is
    the first crossing of ``mean + k_sigma·noise`` (in the direction of the final change) that holds
    for ``hold_samples`` samples, interpolated between samples. ``None`` if ``y`` never leaves.
    """
    t, y = _check(t_s, y)
    base = (t >= t_from_s - baseline_s) & (t < t_from_s) & np.isfinite(y)
    if base.sum() < 3:
        raise ParameterError(f"fewer than 3 samples in the baseline window [{t_from_s - baseline_s:.4g}, "
                             f"{t_from_s:.4g}) s")
    mu = float(np.mean(y[base]))
    sd = max(float(np.std(y[base])), robust_std(y[base]), 1e-12)
    after = np.flatnonzero(t >= t_from_s)
    if after.size < hold_samples:
        return None
    tail = y[after[-max(hold_samples, after.size // 10):]]
    sign = 1.0 if np.nanmedian(tail) >= mu else -1.0
    level = mu + sign * k_sigma * sd
    above = (sign * (y[after] - level) > 0)
    run = np.convolve(above.astype(int), np.ones(hold_samples, int), "valid") == hold_samples
    hits = np.flatnonzero(run)
    if hits.size == 0:
        return None
    i = int(after[hits[0]])
    ts = _crossing(t, y, i, level) if i > 0 else float(t[i])
    change = abs(float(np.nanmedian(tail)) - mu)
    return Event("onset", ts, i, float(np.clip(1.0 - k_sigma * sd / max(change, 1e-300), 0, 1)), level,
                 extra={"baseline": mu, "noise": sd})


def _moving_median(x: np.ndarray, w: int) -> np.ndarray:
    if w <= 1:
        return x
    from scipy.ndimage import median_filter

    return median_filter(x, size=w, mode="nearest")


def detect_free_fall(t_s: np.ndarray, f: np.ndarray, *, threshold: float = 2.0, min_duration_s: float = 0.2,
                     smooth_s: float = 0.01) -> list[Event]:
    """Segments where the specific force magnitude stays below ``threshold`` [m/s²].

    ``f`` is the magnitude (or one axis) of the measured specific force [m/s²], which is 0 in free
    fall. It is median-smoothed over ``smooth_s`` first. Segments shorter than ``min_duration_s`` are
    dropped; segment boundaries are interpolated at the threshold crossing.
    """
    t, f = _check(t_s, f)
    dt = median_step(t)
    m = _moving_median(np.abs(f), max(1, int(round(smooth_s / dt)) | 1))
    low = np.isfinite(m) & (m < threshold)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], low.astype(np.int8), [0]])))
    out = []
    for a, b in zip(edges[::2], edges[1::2]):
        t0 = _crossing(t, m, a, threshold) if a > 0 else float(t[a])
        t1 = _crossing(t, m, b, threshold) if b < t.size else float(t[b - 1])
        if t1 - t0 < min_duration_s:
            continue
        seg = f[a:b]
        lvl = float(np.mean(np.abs(seg)))
        out.append(Event("free_fall", t0, int(a), float(np.clip(1.0 - lvl / threshold, 0, 1)), lvl, t1,
                         extra={"end_index": int(b - 1), "mean": float(np.mean(seg))}))
    return out


def _hinge_refine(t: np.ndarray, y: np.ndarray, t_guess: float, t_floor: float, t_hi: float, t_cross: float) -> float:
    """Change point of ``y = [t > te]·(a (t − te) + b (t − te)²)``, ``a, b >= 0``, by least squares."""
    from scipy import optimize

    dt = median_step(t)
    span = max(t_hi - t_guess, 5 * dt)
    pre = max(2 * span, 20 * dt)
    sel = (t >= t_guess - pre) & (t <= t_hi)
    tt, yy = t[sel], y[sel]
    if tt.size < 6:
        return t_guess

    def rss(te: float) -> float:
        d = np.clip(tt - te, 0.0, None)
        X = np.column_stack([d, d * d])
        _, res = optimize.nnls(X, yy)
        return float(res ** 2)

    lo, hi = max(t_guess - pre, float(tt[0])), t_cross
    if not hi > lo:
        return t_guess
    best = optimize.minimize_scalar(rss, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
    return float(best.x) if best.fun <= rss(t_guess) else t_guess


def detect_water_entry(t_s: np.ndarray, a: np.ndarray, *, t_from_s: float | None = None,
                       threshold: float | None = None, baseline: float = 0.0,
                       noise: float | None = None, refine: bool = True) -> Event | None:
    """Contact with the water: the start of the deceleration rise after a free fall.

    Parameters
    ----------
    t_s : ndarray
        Time [s].
    a : ndarray
        Specific force along the dive axis [m/s²] (≈ ``baseline`` before entry, rising after).
    t_from_s : float, optional
        Search from here (e.g. the start of the free fall).
    threshold : float, optional
        Rise that counts as entry [m/s²] above ``baseline`` (default: max(8 noise levels, 0.5 m/s²)).
    baseline : float
        Level before entry (0 for free fall, after bias removal).
    noise : float, optional
        Noise level [m/s²] (default :func:`robust_std` of the searched signal).

    refine : bool
        Refine the time by fitting a hinge ``[t > te]·(a (t − te) + b (t − te)²)`` (the early water-entry
        response is linear plus quadratic in time) to the samples around the rise.

    Returns
    -------
    Event or None
        ``t_s``: first estimate, the line through the first rising samples (between 1× and 3× the
        threshold) extrapolated back to the baseline, never before the last sample still at the baseline
        level; then the hinge refinement.
    """
    t, y = _check(t_s, a)
    start = 0 if t_from_s is None else int(np.searchsorted(t, t_from_s))
    ys = y[start:] - baseline
    if noise is None:
        noise = robust_std(ys)
    thr = threshold if threshold is not None else max(8.0 * noise, 0.5)
    above = np.flatnonzero(ys > thr)
    if above.size == 0:
        return None
    # require the rise to hold (not a lone spike): the next few samples above half the threshold
    for i in above:
        if np.all(ys[i:i + 4] > 0.5 * thr):
            break
    else:
        return None
    i = int(i) + start
    j = i
    while j + 1 < y.size and y[j + 1] - baseline < 3.0 * thr and j - i < 50:
        j += 1
    if j > i:
        slope, icpt = np.polyfit(t[i:j + 1], y[i:j + 1] - baseline, 1)
    else:
        slope, icpt = 0.0, 0.0
    k = i - 1
    while k > start and y[k] - baseline > 2.0 * noise:
        k -= 1
    t_floor = float(t[max(k, start)])
    ts = float(-icpt / slope) if slope > 0 else _crossing(t, y - baseline, i, thr)
    ts = float(np.clip(ts, t_floor, t[i]))
    if refine:
        ts = _hinge_refine(t, y - baseline, ts, t_floor, float(t[j]), float(t[i]))
    idx = int(np.searchsorted(t, ts))
    peak = float(np.max(ys))
    return Event("water_entry", ts, idx, float(np.clip(1.0 - thr / max(peak, 1e-300), 0, 1)), float(y[i]),
                 extra={"threshold": thr, "noise": noise, "slope": float(slope)})


def detect_peak(t_s: np.ndarray, y: np.ndarray, *, t_from_s: float | None = None,
                t_to_s: float | None = None) -> Event:
    """The maximum of ``y`` in ``[t_from_s, t_to_s]``, refined by a parabola through its neighbours."""
    t, y = _check(t_s, y)
    sel = np.ones(t.size, bool)
    if t_from_s is not None:
        sel &= t >= t_from_s
    if t_to_s is not None:
        sel &= t <= t_to_s
    idx = np.flatnonzero(sel & np.isfinite(y))
    if idx.size == 0:
        raise ParameterError(f"no finite samples in [{t_from_s}, {t_to_s}] s to find a peak in")
    i = int(idx[np.argmax(y[idx])])
    if 0 < i < t.size - 1 and np.isfinite(y[i - 1]) and np.isfinite(y[i + 1]):
        off, val = parabolic_peak(y[i - 1], y[i], y[i + 1])
        ts = float(t[i] + off * (t[i + 1] - t[i] if off > 0 else t[i] - t[i - 1]))
    else:
        ts, val = float(t[i]), float(y[i])
    noise = robust_std(y[idx])
    prom = val - float(np.min(y[idx]))
    return Event("peak", ts, i, float(np.clip(1.0 - 10 * noise / max(prom, 1e-300), 0, 1)), val,
                 extra={"noise": noise})


def detect_zero_crossing(t_s: np.ndarray, v: np.ndarray, *, t_from_s: float | None = None,
                         direction: str = "down") -> Event | None:
    """First crossing of zero by ``v`` after ``t_from_s`` (``"down"``: from positive to ≤ 0)."""
    t, v = _check(t_s, v)
    start = 0 if t_from_s is None else int(np.searchsorted(t, t_from_s))
    s = v[start:]
    if direction == "down":
        hits = np.flatnonzero((s[:-1] > 0) & (s[1:] <= 0))
    elif direction == "up":
        hits = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    else:
        raise ParameterError(f"direction {direction!r}; expected 'down' or 'up'")
    if hits.size == 0:
        return None
    i = int(hits[0]) + start + 1
    ts = _crossing(t, v, i, 0.0)
    slope = abs((v[i] - v[i - 1]) / (t[i] - t[i - 1]))
    return Event("zero_crossing", ts, i, 1.0, 0.0, extra={"slope": float(slope)})
