"""A drop's accelerometer reading (step 6 of :mod:`.impact`): kinematics integrated from the entry, samples
on the sensor's rail, the measured point C and the entry attitude from the three axes."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..ingest.campaign import Trial
from ..units import G

__all__ = ["AXES", "TRIM_S", "CLIP_FRACTION", "integrate_depth", "unclipped", "measured_stop", "entry_tilt"]

AXES = ("a_x", "a_y", "a_z")  #: an accelerometer table's three axes
TRIM_S = 0.02  #: the bias is the mean over the free fall less this at each end [s]
CLIP_FRACTION = 0.999  #: a reading at this fraction of the declared full scale is on the rail (a gap)


def integrate_depth(t: np.ndarray, a_dec: np.ndarray, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and depth from a deceleration record starting at entry (trapezoidal, gaps interpolated).

    Parameters
    ----------
    t : ndarray
        Time [s], from the entry.
    a_dec : ndarray
        Deceleration [m/s²] (positive while slowing down); NaN gaps are interpolated.
    v0 : float
        Entry speed [m/s].

    Returns
    -------
    v, x : ndarray
        Speed [m/s] and depth [m] at ``t``.
    """
    a = np.asarray(a_dec, dtype=float)
    ok = np.isfinite(a)
    if not ok.all() and ok.any():
        a = np.interp(t, t[ok], a[ok])
    dt = np.diff(t)
    v = v0 - np.concatenate(([0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * dt)))
    x = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)))
    return v, x


def unclipped(tab: Any, f: np.ndarray) -> np.ndarray:
    """``f`` with the samples at the table's declared accelerometer full scale made gaps.

    A reading on the rail is not a measurement of the force.

    Parameters
    ----------
    tab : Table
        The accelerometer table (its ``meta["full_scale"]["accel"]``, the ingest's ``accel_range_g``) [m/s²].
    f : ndarray
        A channel of ``tab`` [m/s²].

    Returns
    -------
    ndarray
        ``f``, NaN where ``|f|`` reaches :data:`CLIP_FRACTION` of the full scale (``f`` itself without one).
    """
    rail = (tab.meta.get("full_scale") or {}).get("accel") if isinstance(tab.meta, Mapping) else None
    if not rail:
        return f
    return np.where(np.abs(f) >= CLIP_FRACTION * float(rail), np.nan, f)


def measured_stop(t: np.ndarray, f: np.ndarray, t_entry: float, bias: float, v0: float, tilt: float = 0.0,
                  g: float = G) -> float | None:
    """Point C of the measured drop: when the integrated deceleration brings the speed to zero.

    Parameters
    ----------
    t, f : ndarray
        Time [s] and dive-axis specific force [m/s²].
    t_entry : float
        Water entry [s].
    bias : float
        The dive axis's bias [m/s²].
    v0 : float
        Entry speed [m/s].
    tilt : float
        Entry attitude [rad]: the axis reads ``cos(tilt)`` of the specific force.
    g : float
        Gravitational acceleration [m/s²].

    Returns
    -------
    float or None
        Seconds after entry at which ``v0`` minus the integral of ``(f - bias) / cos(tilt) - g`` reaches
        zero; None when it never does.
    """
    sel = (t > t_entry) & np.isfinite(f)
    if sel.sum() < 3:
        return None
    tt = np.concatenate(([t_entry], t[sel]))
    a = np.concatenate(([0.0], (f[sel] - bias) / math.cos(tilt) - g))
    v, _ = integrate_depth(tt, a, v0)
    stop = np.flatnonzero(v <= 0.0)
    if not stop.size or stop[0] == 0:
        return None
    k = int(stop[0])
    w = v[k - 1] / (v[k - 1] - v[k])
    return float(tt[k - 1] + w * (tt[k] - tt[k - 1]) - t_entry)


def entry_tilt(trial: Trial, tab: Any, t: np.ndarray, ff: Any, window: tuple[float, float]
               ) -> float | None:
    """The drop's entry attitude from its three axes: the tilt of the dive axis from the specific force [rad].

    In the water the specific force points along the motion (the vertical, docs/model.md §6), so the
    direction of the summed, bias-corrected three-axis reading over the comparison ``window`` (file's
    clock, rebased as ``t``) is the vertical in the sensor's frame; the tilt is its angle from the
    ``decel_axis``. The per-axis biases are the means over the free fall ``ff`` (zero without one).

    Parameters
    ----------
    trial : Trial
        The drop (its ``decel_axis``, default ``+x``).
    tab : Table
        The accelerometer table with ``a_x``, ``a_y``, ``a_z`` [m/s²].
    t : ndarray
        The table's times rebased like ``window`` [s].
    ff : FreeFall or None
        The free fall whose means are the per-axis biases.
    window : (float, float)
        The comparison window [s].

    Returns
    -------
    float or None
        The tilt [rad]; None when the table lacks an axis, the window has no finite sample or the
        reading does not point along the dive axis.
    """
    if not set(AXES) <= set(tab.columns):
        return None
    axis = str(trial.get("decel_axis", "+x") or "+x").strip().lower()
    sign = -1.0 if axis.startswith("-") else 1.0
    a = np.stack([np.asarray(tab.columns[c], float) for c in AXES], axis=1)
    if ff is not None:
        quiet = (t >= ff.t_start_s + TRIM_S) & (t <= ff.t_end_s - TRIM_S) & np.isfinite(a).all(axis=1)
        if quiet.sum() >= 5:
            a = a - a[quiet].mean(axis=0)
    sel = (t >= window[0]) & (t <= window[1]) & np.isfinite(a).all(axis=1)
    if not sel.any():
        return None
    s = a[sel].sum(axis=0)
    k = AXES.index(f"a_{axis[-1]}")
    along = sign * s[k]
    across = math.hypot(*(s[j] for j in range(3) if j != k))
    return float(math.atan2(across, along)) if along > 0 else None
