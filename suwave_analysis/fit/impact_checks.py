"""Checks of an impact analysis: where a drop's first water-entry event ends (so a secondary impact or an
arrest is never the peak or point C), the flags of a global fit (C_B/C_V on a bound, a window without
deceleration) and its warnings (entry-time corrections on their bound, disagreement with the paper procedure)."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.ndimage import median_filter

from ..units import G
from ..data import median_step
from .engine import FitResult
from .flags import bound_flags, no_deceleration_flags

__all__ = ["first_event_end", "fit_flags", "fit_warnings", "IMPACT_RISE_MAX_S", "DISAGREE_SIGMA", "DISAGREE_REL"]

IMPACT_RISE_MAX_S = 0.02  #: a second impact rises within this (or three first-pulse rise times, if shorter) [s]


def first_event_end(t_s: np.ndarray, f_mps2: np.ndarray, *, g: float = G, noise: float = 0.0,
                    smooth_s: float = 0.002) -> tuple[int, str] | None:
    """Where the first water-entry event of a drop ends, or None when it lasts to the end of the record.

    The event is the first deceleration pulse after entry. It ends (earliest of)

    * **a second impact or an arrest**: once the specific force has fallen from the pulse's peak ``M`` by
      ``h = max(0.2 M, 6 σ, 0.05 g)``, a rise of at least ``h`` within three rise times of the first pulse
      (at most 20 ms, at least three samples) starts another event; the first one ends at the minimum before that rise;
    * **a return to 1 g**: the specific force stays within ``max(5 σ, 0.1 g)`` of g for 50 ms after the peak
      (no deceleration any more: the body coasts, rests or hangs).

    Eq. 12's specific force falls monotonically from the peak to point C, so neither test fires inside a
    drop that the model describes; a slow rise (the growing buoyancy of a blunt nose) is not an impact.

    Parameters
    ----------
    t_s : ndarray
        Time [s] from (about) entry on.
    f_mps2 : ndarray
        Bias-corrected specific force along the dive axis [m/s²] on ``t_s``.
    g : float
        Gravity [m/s²].
    noise : float
        Noise standard deviation of ``f_mps2`` in free fall [m/s²].
    smooth_s : float
        Width of the running median applied first [s] (at least 3 samples).

    Returns
    -------
    (index, reason) or None
        Index into ``t_s`` of the last sample of the first event and a one-line reason.
    """
    t = np.asarray(t_s, float)
    f = np.asarray(f_mps2, float)
    if t.size < 8:
        return None
    dt = median_step(t)
    w = max(3, int(round(smooth_s / dt)))
    fs = median_filter(f, size=w, mode="nearest")  # a running median: single-sample glitches are no impact
    sig = noise / math.sqrt(w)
    i_max, M = 0, -math.inf
    peak = None
    for k in range(fs.size):
        if fs[k] > M:
            i_max, M = k, float(fs[k])
        elif fs[k] < M - max(0.2 * M, 6.0 * sig, 0.05 * g):
            peak = i_max
            break
    if peak is None:
        return None
    h = max(0.2 * M, 6.0 * sig, 0.05 * g)
    lag = max(3, int(round(min(3.0 * (t[peak] - t[0]), IMPACT_RISE_MAX_S) / dt)))
    band = max(5.0 * sig, 0.1 * g)
    n_rest = max(3, int(math.ceil(0.05 / dt)))
    m = M  # running minimum since the peak
    run = 0
    for k in range(peak + 1, fs.size):
        if fs[k] < m:
            m = float(fs[k])
        lo = max(peak, k - lag)
        j = lo + int(np.argmin(fs[lo:k + 1]))
        if fs[k] - fs[j] >= h and fs[k] - m >= h:
            return j, (f"a second impact: the specific force rises from {fs[j]:.3g} to {fs[k]:.3g} m/s² within "
                       f"{t[k] - t[j]:.3g} s, {t[j] - t[0]:.3g} s after entry")
        run = run + 1 if abs(fs[k] - g) <= band else 0
        if run >= n_rest:
            j = k - run + 1
            return j, (f"the specific force is back at 1 g ({g:.3g} ± {band:.2g} m/s²) for {n_rest * dt:.3g} s "
                       f"from {t[j] - t[0]:.3g} s after entry")
    return None


DISAGREE_SIGMA = 5.0  #: global fit and paper procedure disagree beyond this many combined standard errors
DISAGREE_REL = 0.2  #: ... and by more than this fraction of the paper value


def fit_flags(result: FitResult | None, drops: Sequence[Any],
              bounds: Mapping[str, Sequence[float]] | None = None) -> list[str]:
    """What makes an impact fit's result not an estimate (see :mod:`.flags`): C_B or C_V on a bound
    (``bounds`` for the message), or a drop whose window holds no deceleration."""
    core = [n for n in (result.at_bound if result is not None else []) if not n.startswith("dt[")]
    return bound_flags(result, core, bounds=bounds) + no_deceleration_flags(drops)


def fit_warnings(result: FitResult | None, paper: Mapping[str, Any]) -> list[str]:
    """What the user should know about a global fit: entry-time corrections on their bound, and a global fit
    that disagrees with the paper procedure by far more than their uncertainties (> 5 combined standard
    errors and > 20 %). C_B or C_V on a bound is a flag (:func:`fit_flags`)."""
    out: list[str] = []
    if result is None:
        return out
    if result.at_bound:
        offs = [n for n in result.at_bound if n.startswith("dt[")]
        if offs:
            out.append(f"global fit: {len(offs)} of the per-drop entry-time corrections ended on their bound "
                       f"({', '.join(offs)}): the measured rise differs from the model's (--no-entry-offsets to "
                       "compare)")
    for n in ("C_B", "C_V"):
        p = paper.get(n)
        if n not in result.free or p is None or not math.isfinite(float(p)):
            continue
        v, se_g = float(result.values[n]), float(result.stderr.get(n, math.nan))
        se_p = paper.get(f"{n}_stderr") or 0.0
        u = math.sqrt((se_g if math.isfinite(se_g) else 0.0) ** 2 + float(se_p) ** 2)
        diff = abs(v - float(p))
        if diff > DISAGREE_SIGMA * u and diff > DISAGREE_REL * abs(float(p)):
            sig = f"{diff / u:.0f} combined standard errors" if u > 0 else "no stated uncertainty"
            out.append(f"global fit {n} = {v:.4g} ± {se_g:.2g} disagrees with the paper procedure's {float(p):.4g}"
                       f"{f' ± {float(se_p):.2g}' if se_p else ''} ({sig}): the model does not describe these "
                       "drops over the window; neither value is trustworthy")
    return out
