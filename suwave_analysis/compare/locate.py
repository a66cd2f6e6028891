"""Where a model fails: errors per physical phase and per rolling window, against the noise band.

A :class:`Finding` says: in this time range, on this channel, the model's error is ``rmse`` against a
noise floor ``noise_rms``; ``significant`` is True when the error is both clearly larger than the
noise (``ratio >= min_ratio``) and statistically so: under "the residual is white noise of σ" the sum
of squared residuals over n samples is σ² χ²_n, so the ratio must exceed ``sqrt(χ²_{1-α}(n)/n)``; as σ
is itself estimated from the data (with ν degrees of freedom) the ratio² is F(n, ν) and the threshold
``sqrt(F_{1-α}(n, ν))``. α is divided by the number of windows tested (Bonferroni) for rolling windows.

Phases are named time ranges built by the measurement models from the model's events (latch, point C,
onset) and the signals' events: takeoff ``emergence, pre-latch, latch, post-latch``; impact
``entry, peak, plateau, point C``; thrust ``onset, rise, steady state``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Mapping, Sequence

import numpy as np
from scipy import stats

from ..kinds.base import Phase

__all__ = ["Phase", "Finding", "significance_ratio", "phase_findings", "window_findings", "locate"]


@dataclass(frozen=True)
class Finding:
    """The model's error on one channel over one time range, against the noise band.

    Attributes
    ----------
    phase : str
        Phase name, or ``"window"`` for a rolling window.
    t_start_s, t_end_s : float
        Time range [s] in the file's clock.
    channel : str
        Measured channel (``"B1.x"``, ``"specific_force"``, ``"thrust"``).
    rmse : float
        RMSE of the residual over the range, in the channel's unit.
    noise_rms : float
        The channel's noise floor σ (same unit).
    ratio : float
        ``rmse / noise_rms``.
    significant : bool
        The error is above the noise band (see the module docstring).
    n : int
        Samples used (gaps excluded).
    bias : float
        Mean residual (predicted − measured) over the range.
    trial : str
        The trial the finding belongs to.
    unit : str
        The channel's unit.
    """

    phase: str
    t_start_s: float
    t_end_s: float
    channel: str
    rmse: float
    noise_rms: float
    ratio: float
    significant: bool
    n: int = 0
    bias: float = float("nan")
    trial: str = ""
    unit: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The finding as a JSON-ready dict."""
        return {"trial": self.trial, "phase": self.phase, "t_start_s": self.t_start_s, "t_end_s": self.t_end_s,
                "channel": self.channel, "rmse": self.rmse, "noise_rms": self.noise_rms, "ratio": self.ratio,
                "significant": self.significant, "n": self.n, "bias": self.bias, "unit": self.unit}


@lru_cache(maxsize=4096)
def significance_ratio(n: int, alpha: float = 0.01, sigma_dof: float | None = None) -> float:
    """The rmse/σ ratio that white noise exceeds with probability ``alpha`` over ``n`` samples.

    With σ known exactly the ratio² is χ²_n/n; when σ is itself estimated with ``sigma_dof`` degrees of
    freedom (:func:`~suwave_analysis.signals.noise.noise_floor_dof`) it is F(n, sigma_dof).
    """
    if n <= 0:
        return float("inf")
    if sigma_dof is None or not np.isfinite(sigma_dof):
        return float(np.sqrt(stats.chi2.ppf(1.0 - alpha, n) / n))
    return float(np.sqrt(stats.f.ppf(1.0 - alpha, n, max(float(sigma_dof), 1.0))))


def _finding(name: str, t0: float, t1: float, channel: str, resid: np.ndarray, sigma: float, alpha: float,
             min_ratio: float, trial: str, unit: str, sigma_dof: float | None = None) -> Finding | None:
    r = resid[np.isfinite(resid)]
    if r.size == 0:
        return None
    err = float(np.sqrt(np.mean(r ** 2)))
    ratio = err / sigma if sigma > 0 else float("inf")
    dof = None if sigma_dof is None or not np.isfinite(sigma_dof) else round(float(sigma_dof), 1)
    sig = bool(ratio >= max(min_ratio, significance_ratio(int(r.size), float(alpha), dof)))
    return Finding(name, float(t0), float(t1), channel, err, float(sigma), float(ratio), sig, int(r.size),
                   float(np.mean(r)), trial, unit)


def phase_findings(t: np.ndarray, resid: np.ndarray, sigma: float, phases: Sequence[Phase], channel: str,
                   *, alpha: float = 0.01, min_ratio: float = 1.5, trial: str = "",
                   unit: str = "", sigma_dof: float | None = None) -> list[Finding]:
    """One finding per phase that holds at least one finite residual sample.

    Parameters
    ----------
    t : array_like
        Sample times [s], same clock as the phases.
    resid : array_like
        Residual predicted − measured (NaN = gap), in the channel's unit.
    sigma : float
        The channel's noise floor.
    phases : sequence of Phase
        Half-open ranges [t_start, t_end) (the last phase includes its end).
    sigma_dof : float, optional
        Degrees of freedom of the noise-floor estimate (F test instead of χ²).
    channel : str
        The measured channel's name.
    alpha : float
        Significance level of a finding against white noise of ``sigma``.
    min_ratio : float
        Smallest rmse / ``sigma`` ratio reported.
    trial : str
        The trial's name, for the findings.
    unit : str
        The channel's unit.

    Returns
    -------
    list of Finding
        One per phase with residual samples, in phase order.
    """
    t = np.asarray(t, dtype=float)
    resid = np.asarray(resid, dtype=float)
    out = []
    for i, ph in enumerate(phases):
        last = i == len(phases) - 1
        sel = (t >= ph.t_start_s) & ((t <= ph.t_end_s) if last else (t < ph.t_end_s))
        f = _finding(ph.name, ph.t_start_s, ph.t_end_s, channel, resid[sel], sigma, alpha, min_ratio, trial, unit,
                     sigma_dof)
        if f is not None:
            out.append(f)
    return out


def window_findings(t: np.ndarray, resid: np.ndarray, sigma: float, width_s: float, channel: str, *,
                    step_s: float | None = None, alpha: float = 0.01, min_ratio: float = 1.5,
                    trial: str = "", unit: str = "", only_significant: bool = True,
                    sigma_dof: float | None = None) -> list[Finding]:
    """Rolling windows of ``width_s`` every ``step_s`` (default half a width), Bonferroni-corrected.

    Consecutive significant windows are merged into one finding spanning them all (its rmse is over
    the union), so a failing stretch is reported once with its time range.
    """
    t = np.asarray(t, dtype=float)
    resid = np.asarray(resid, dtype=float)
    if t.size == 0 or width_s <= 0:
        return []
    step = step_s or width_s / 2.0
    starts = np.arange(t[0], max(t[0], t[-1] - width_s) + 1e-12, step)
    a = alpha / max(1, starts.size)
    wins = []
    for s in starts:
        sel = (t >= s) & (t < s + width_s)
        f = _finding("window", s, min(s + width_s, t[-1]), channel, resid[sel], sigma, a, min_ratio, trial, unit,
                     sigma_dof)
        if f is not None:
            wins.append(f)
    if not only_significant:
        return wins
    merged: list[Finding] = []
    run: list[Finding] = []
    for f in wins + [None]:  # type: ignore[list-item]
        if f is not None and f.significant and (not run or f.t_start_s <= run[-1].t_end_s + 1e-12):
            run.append(f)
            continue
        if run:
            t0, t1 = run[0].t_start_s, run[-1].t_end_s
            sel = (t >= t0) & (t <= t1)
            m = _finding("window", t0, t1, channel, resid[sel], sigma, a, min_ratio, trial, unit, sigma_dof)
            if m is not None:
                merged.append(m)
            run = []
        if f is not None and f.significant:
            run = [f]
    return merged


def locate(channels: Mapping[str, tuple[np.ndarray, np.ndarray, float, str]], phases: Sequence[Phase],
           window_s: float, *, alpha: float = 0.01, min_ratio: float = 1.5, trial: str = "") -> list[Finding]:
    """Phase findings (all) and significant window findings for every channel of one trial.

    Parameters
    ----------
    channels : mapping
        ``channel -> (t_s, residual, sigma, unit)``.
    phases : sequence of Phase
    window_s : float
        Rolling-window width [s].
    alpha : float
        Significance level of a finding against white noise of the noise floor.
    min_ratio : float
        Smallest rmse / noise-floor ratio reported.
    trial : str
        The trial's name, for the findings.

    Returns
    -------
    list of Finding
        The phase findings, then the significant window findings, channel by channel.
    """
    out: list[Finding] = []
    for name, (t, r, sigma, unit) in channels.items():
        out += phase_findings(t, r, sigma, phases, name, alpha=alpha, min_ratio=min_ratio, trial=trial, unit=unit)
        out += window_findings(t, r, sigma, window_s, name, alpha=alpha, min_ratio=min_ratio, trial=trial,
                               unit=unit)
    return out
