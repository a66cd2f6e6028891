"""A dive's entry speed from the flight log's own state: the EKF velocity and the barometric rate.

Step 5 of :mod:`.impact` (its one precedence) takes these after the sidecar and before the free fall:

* **ekf** -- the log's velocity table (``XKF1``/``NKF1`` VN, VE, VD; ``LOCAL_POSITION_NED``,
  ``GLOBAL_POSITION_INT``; ROS 2 ``Odometry`` twist; PX4 ``vehicle_local_position``) at its last sample before
  the entry, carried on by ``g`` over the rest of the fall
  (:func:`suwave_analysis.ingest.segments.entry_speed`, the value ``suwave ingest --segments`` shows).
* **baro** -- the barometric altitude (``altitude`` table: ``BARO.Alt``, ``SCALED_PRESSURE``, ROS 2
  ``FluidPressure``, ...) over the last :data:`BARO_WINDOW_S` before the entry (less when the accelerometer
  record starts later: a segment starts 0.5 s before the release). The motion the
  accelerometer measured in that window (dive-axis specific force less its free-fall bias: ``a_down =
  g - f``, a vertical nose-first dive) is taken out first, which leaves a line whose slope is the entry
  speed: ``h(t) + X(t) = c - v_entry (t - t_entry)`` with ``X`` the accelerometer's displacement relative
  to a constant speed. The slope is a least-squares line (a symmetric FIR differentiator: zero phase, no
  lag) with its standard error from the residuals. The window may reach back before the release (a short
  fall after a powered dive); it ends :data:`BARO_GUARD_S` before the detected entry, so that no sample after
  the true entry is used (under water a barometer reads the depth's pressure).

Both are ``None`` when the log has no such table or too few samples in the window.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..ingest.segments import entry_speed as ekf_entry_speed

__all__ = ["ekf_speed", "baro_speed", "BARO_WINDOW_S", "BARO_MIN_SAMPLES", "BARO_GUARD_S"]

BARO_WINDOW_S = 1.0  #: the barometer is differentiated over this long before the entry [s]
BARO_MIN_SAMPLES = 5  #: fewest barometer samples in the window for a rate [1]
#: the window ends this long before the detected entry [s]: the detection is good to a few ms, and a sample
#: after the true entry may read the water's pressure (a metre of pressure altitude per 1.2 mm of depth)
BARO_GUARD_S = 0.02


def ekf_speed(rec: Any, t_release_s: float, t_entry_s: float) -> tuple[float, str] | None:
    """``(v [m/s], label)`` from the log's velocity table at the entry (None without one in the fall)."""
    got = ekf_entry_speed(rec, t_release_s, t_entry_s)
    if got is None:
        return None
    v, sentence = got
    return float(v), sentence.replace(" (no impact_velocity_mps given)", "")


def _cumtrapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def baro_speed(rec: Any, t_s: np.ndarray, f_mps2: np.ndarray, bias_mps2: float, t_entry_s: float, g: float,
               window_s: float = BARO_WINDOW_S) -> tuple[float, str] | None:
    """``(v [m/s], label)`` from the barometric rate before the entry (see the module docstring).

    Parameters
    ----------
    rec : Recording
        The trial's recording (its ``altitude`` table, log clock).
    t_s, f_mps2 : ndarray
        The dive-axis specific force [m/s²] (reads +g at rest) on the same clock [s].
    bias_mps2 : float
        Its bias (the free-fall mean) [m/s²].
    t_entry_s : float
        Water entry [s].
    g : float
        Gravitational acceleration [m/s²].
    window_s : float
        Length of the window before the entry [s].
    """
    alt = rec.tables.get("altitude") if hasattr(rec, "tables") else None
    if alt is None or not len(alt) or "alt" not in alt.columns:
        return None
    t, f = np.asarray(t_s, float), np.asarray(f_mps2, float)
    ok = np.isfinite(t) & np.isfinite(f)
    t, f = t[ok], f[ok]
    if t.size < 2 or t[-1] < t_entry_s:
        return None
    window_s = min(float(window_s), t_entry_s - float(t[0]))  # no further back than the accelerometer reaches
    ta, h = np.asarray(alt.t_s, float), np.asarray(alt.columns["alt"], float)
    sel = (ta >= t_entry_s - window_s) & (ta <= t_entry_s - BARO_GUARD_S) & np.isfinite(h)
    if np.count_nonzero(sel) < BARO_MIN_SAMPLES:
        return None
    # the accelerometer's motion over the window, relative to the entry: u = v - v_entry, X = ∫ u
    grid = np.union1d(t[(t >= t_entry_s - window_s) & (t <= t_entry_s)], [t_entry_s - window_s, t_entry_s])
    a_down = g - (np.interp(grid, t, f) - bias_mps2)
    u = _cumtrapz(a_down, grid)
    u -= u[-1]
    x = _cumtrapz(u, grid)
    x -= x[-1]
    tb = ta[sel]
    y = h[sel] + np.interp(tb, grid, x)
    tau = tb - t_entry_s
    design = np.column_stack([np.ones_like(tau), tau])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    res = y - design @ coef
    dof = max(tau.size - 2, 1)
    sxx = float(np.sum((tau - tau.mean()) ** 2))
    se = math.sqrt(float(np.sum(res ** 2)) / dof / sxx) if sxx > 0 else math.inf
    v = -float(coef[1])
    cs = dict(getattr(rec, "meta", {}).get("channel_sources", {}))
    src = cs.get("altitude/alt", {}).get("source", "altitude")
    return v, (f"barometer rate ({src}, {tau.size} samples over the last {window_s:.2f} s before entry, "
               f"accelerometer motion taken out) ± {se:.2f} m/s")
