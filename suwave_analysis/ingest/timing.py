"""Clock and range checks shared by the sensor ingesters (accelerometer CSV, .mat, enDAQ).

Thresholds (documented in docs/ingest.md):

* :data:`RATE_TOLERANCE` -- a declared rate that differs from the measured one (1 / median step) by
  more than 1 % is a ``"rate_mismatch"`` defect.
* :data:`DROPOUT_FACTOR` -- a step longer than 1.5 nominal steps is a ``"dropout"`` (samples lost).
* :data:`JITTER_THRESHOLD` -- when the RMS deviation of the other steps from the nominal step exceeds
  5 % of it, the clock is reported as ``"jitter"``.
* clipping is a flat top at a rail, never a smooth peak: runs of at least :data:`CLIP_RUN` consecutive
  samples with exactly the same value, that value being the channel's maximum or minimum, and either at a
  declared rail (``|value|`` >= 99.9 % of the declared full scale) or at an inferred one (the extreme is
  at least twice the median magnitude and holds less than half of the samples). A peak that passes the
  full scale without sitting on one value is out of range, not clipped (``suwave validate`` reports it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from ..data import Defect
from ..errors import FormatError

__all__ = ["RATE_TOLERANCE", "DROPOUT_FACTOR", "JITTER_THRESHOLD", "CLIP_RUN", "check_increasing",
           "clock_defects", "clipping_defect", "flat_top_runs", "rail_stands_out", "true_runs"]

RATE_TOLERANCE = 0.01
DROPOUT_FACTOR = 1.5
JITTER_THRESHOLD = 0.05
CLIP_RUN = 3


def check_increasing(t: np.ndarray, path: Path, where: Callable[[int], str]) -> None:
    """Raise :class:`FormatError` at the first NaN, repeated or decreasing time stamp.

    ``where(i)`` names the place in the file of sample ``i`` (``"line 12"``).
    """
    if not np.isfinite(t.sum()):  # one reduction instead of a mask on the common, clean path
        bad = ~np.isfinite(t)
        if bad.any():
            i = int(np.argmax(bad))
            raise FormatError(path, where(i), found="an empty or non-finite time stamp",
                              expected="a time in every row")
    if t.size < 2:
        return
    dt = np.diff(t)
    if dt.min() <= 0:
        i = int(np.argmax(dt <= 0)) + 1
        what = "a repeated" if dt[i - 1] == 0 else "a decreasing"
        raise FormatError(path, where(i), found=f"{what} time stamp t = {t[i]:.9g} s after {t[i - 1]:.9g} s",
                          expected="strictly increasing time stamps")


def clock_defects(t: np.ndarray, declared_hz: float | None, channel: str,
                  where: Callable[[int], str] | None = None) -> list[Defect]:
    """Rate mismatch, dropouts and jitter of an increasing clock ``t`` [s]."""
    out: list[Defect] = []
    if t.size < 3:
        return out
    dt = np.diff(t)
    step = max(1, dt.size // 100_000)  # a strided median is as robust and much cheaper on long records
    measured = 1.0 / float(np.median(dt[::step]))
    if declared_hz is not None and abs(measured / declared_hz - 1.0) > RATE_TOLERANCE:
        out.append(Defect("rate_mismatch", f"declared {declared_hz:g} Hz, measured {measured:.6g} Hz "
                          f"(tolerance {RATE_TOLERANCE:.0%})", channel=channel))
    nominal = 1.0 / declared_hz if declared_hz else 1.0 / measured
    if declared_hz and abs(measured / declared_hz - 1.0) > RATE_TOLERANCE:
        nominal = 1.0 / measured
    drop = dt > DROPOUT_FACTOR * nominal if dt.max() > DROPOUT_FACTOR * nominal else None
    if drop is not None:
        idx = np.flatnonzero(drop)
        lost = int(np.round(dt[idx] / nominal).sum() - idx.size)
        i0 = int(idx[0])
        out.append(Defect("dropout", f"{idx.size} gap(s) in the clock, about {lost} sample(s) missing; first at "
                          f"t = {t[i0]:.6g} s ({dt[i0] * 1e3:.4g} ms step, nominal {nominal * 1e3:.4g} ms)",
                          channel=channel, t_start_s=float(t[i0]), t_end_s=float(t[i0 + 1]),
                          location=where(i0 + 1) if where else None, count=max(lost, idx.size)))
    rest = dt if drop is None else dt[~drop]
    if rest.size:
        dev = rest - nominal
        rel = float(np.sqrt(np.dot(dev, dev) / dev.size) / nominal)
        if rel > JITTER_THRESHOLD:
            out.append(Defect("jitter", f"time-step RMS deviation {rel:.1%} of the nominal {nominal * 1e3:.4g} ms "
                              f"(threshold {JITTER_THRESHOLD:.0%})", channel=channel, count=int(rest.size)))
    return out


def flat_top_runs(values: np.ndarray, min_run: int = CLIP_RUN) -> list[tuple[int, int, float]]:
    """``(start, length, value)`` of the runs of >= ``min_run`` consecutive samples exactly equal to the
    channel's finite maximum or minimum (a flat top), in time order."""
    v = np.asarray(values, dtype=float)
    hi, lo = np.nanmax(v, initial=-np.inf), np.nanmin(v, initial=np.inf)
    if not (np.isfinite(hi) and np.isfinite(lo)) or hi == lo:
        return []
    out = []
    for extreme in (hi, lo):
        out += [(i, n, float(extreme)) for i, n in true_runs(v == extreme) if n >= min_run]
    return sorted(out)


def rail_stands_out(values: np.ndarray, extreme: float) -> bool:
    """Whether a flat top at ``extreme`` can be an inferred rail: it stands out of the signal (at least
    twice the median magnitude) and is not the bulk of the samples (less than half of them)."""
    v = np.asarray(values, dtype=float)
    a = np.abs(v[np.isfinite(v)])
    return bool(a.size) and abs(extreme) >= 2.0 * float(np.median(a)) and float(np.mean(v == extreme)) < 0.5


def clipping_defect(values: np.ndarray, t: np.ndarray, channel: str, full_scale: float | None,
                    unit: str) -> Defect | None:
    """A ``"clipping"`` defect when ``values`` have a flat top at a declared or an inferred rail."""
    runs = flat_top_runs(values)
    if not runs:
        return None  # the common, clean path: two reductions and two masks
    keep = []
    for i, n, val in runs:
        declared = full_scale is not None and abs(val) >= 0.999 * full_scale
        if declared or rail_stands_out(values, val):
            keep.append((i, n, val, declared))
    if not keep:
        return None
    count = sum(k[1] for k in keep)
    i, n, val, declared = max(keep, key=lambda k: k[1])
    rail = f"the declared full scale {full_scale:.6g} {unit}" if declared else "an inferred rail (a flat top)"
    return Defect("clipping", f"{count} sample(s) in {len(keep)} flat run(s) at {val:.6g} {unit}, longest {n} "
                  f"consecutive equal samples, at {rail}", channel=channel, t_start_s=float(t[keep[0][0]]),
                  t_end_s=float(t[keep[-1][0] + keep[-1][1] - 1]), count=count)


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of the runs of True in ``mask``."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    return list(zip(starts.tolist(), (ends - starts).tolist()))
