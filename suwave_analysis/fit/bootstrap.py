"""Resampled confidence intervals: a moving-block residual bootstrap and a trial-level bootstrap.

* :func:`block_bootstrap` refits a time-series model to ``ŷ + r*``, where ``r*`` is made of blocks of
  the fit residual drawn with replacement (circular moving blocks). Blocks keep the residual's serial
  correlation (filter smear, vibration, drift), which an i.i.d. bootstrap or the plain Jacobian
  covariance would ignore.
* :func:`trial_bootstrap` refits a pooled fit to trials drawn with replacement, so trial-to-trial
  scatter (not only within-trial noise) enters the interval.

Intervals are percentile intervals (2.5 % and 97.5 % quantiles of the replicates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from ..errors import FitError, ParameterError, SuwaveError
from ..models.params import Parameter, Parameters
from .engine import FitResult, as_parameters, least_squares_fit

__all__ = ["BootstrapResult", "block_bootstrap", "trial_bootstrap", "bootstrap", "auto_block_length"]


@dataclass
class BootstrapResult:
    """Replicates of a fit and the intervals they give.

    Attributes
    ----------
    samples : DataFrame
        One row per successful replicate, one column per free parameter.
    values : dict
        Point estimates of the original fit.
    stderr : dict
        Standard deviation of the replicates.
    ci95 : dict
        ``name -> (lo, hi)``, percentile interval.
    method : str
        ``"block"`` or ``"trial"``.
    n_boot, n_failed : int
        Replicates asked for, and those whose refit failed (left out).
    block_length : int or None
        Block length of the residual bootstrap [samples].
    """

    samples: pd.DataFrame
    values: dict[str, float]
    stderr: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    method: str
    n_boot: int
    n_failed: int
    block_length: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def param(self, name: str) -> dict[str, Any]:
        """``{"value", "stderr", "ci95"}`` of one parameter."""
        return {"value": self.values[name], "stderr": self.stderr[name], "ci95": list(self.ci95[name])}

    def typed(self, template: Mapping[str, Parameter]) -> Parameters:
        """The bootstrap estimates as typed parameters: unit, bounds and vary of ``template[name]`` (the
        fit's parameters), the replicates' standard deviation and percentile interval, source
        ``"<method> bootstrap (<n> replicates)"``."""
        src = f"{self.method} bootstrap ({self.n_boot - self.n_failed} replicates)"
        return Parameters(template[n].estimated(self.values[n], self.stderr[n], self.ci95[n], source=src)
                          for n in self.stderr)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (values without units; see :meth:`typed`)."""
        return {"method": self.method, "n_boot": self.n_boot, "n_failed": self.n_failed,
                "block_length": self.block_length,
                "params": {k: self.param(k) for k in self.stderr}}


def _summarise(rows: list[dict[str, float]], names: list[str], point: Mapping[str, float], method: str,
               n_boot: int, block_length: int | None) -> BootstrapResult:
    samples = pd.DataFrame(rows, columns=names)
    if len(samples) < 2:
        raise FitError(f"{method} bootstrap: only {len(samples)} of {n_boot} replicates could be fitted; "
                       "expected at least 2")
    stderr = {n: float(samples[n].std(ddof=1)) for n in names}
    ci = {n: (float(np.percentile(samples[n], 2.5)), float(np.percentile(samples[n], 97.5))) for n in names}
    return BootstrapResult(samples, {n: float(point[n]) for n in names}, stderr, ci, method, n_boot,
                           n_boot - len(samples), block_length)


def auto_block_length(r: np.ndarray) -> int:
    """A block length for residual ``r`` [samples]: twice the lag where its autocorrelation first falls
    inside the ±2/√n white-noise band, at least ``n^(1/3)`` and at most ``n/5``."""
    r = np.asarray(r, float) - np.mean(r)
    n = r.size
    if n < 10:
        return 1
    spec = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf = acf / acf[0] if acf[0] > 0 else acf
    inside = np.nonzero(np.abs(acf[1:]) < 2.0 / math.sqrt(n))[0]
    first = int(inside[0]) + 1 if inside.size else n
    return int(min(max(2 * first, math.ceil(n ** (1.0 / 3.0))), max(n // 5, 1)))


def block_bootstrap(
    model: Callable[[dict[str, float]], np.ndarray],
    y: np.ndarray,
    params: Any,
    *,
    result: FitResult | None = None,
    n_boot: int = 200,
    block_length: int | None = None,
    seed: int = 0,
    **fit_opts: Any,
) -> BootstrapResult:
    """Moving-block residual bootstrap of the fit of ``model(values)`` to ``y``.

    Parameters
    ----------
    model : callable
        ``model(values) -> ndarray`` of predictions, the shape of ``y`` (the residual is ``model − y``).
    y : ndarray
        Data (one series; for several series concatenate them and bootstrap each separately).
    params : Parameters or mapping
        Start values and bounds, as for :func:`~suwave_analysis.fit.engine.least_squares_fit`.
    result : FitResult, optional
        The fit to the original data (refitted when absent).
    n_boot : int
        Replicates.
    block_length : int, optional
        Block length [samples]; default :func:`auto_block_length` of the residual.
    seed : int
        Seed of the generator (results are reproducible).
    **fit_opts
        Passed to ``least_squares_fit``.

    Returns
    -------
    BootstrapResult
        The resampled estimates and their percentile intervals.
    """
    y = np.asarray(y, float).ravel()
    if result is None:
        result = least_squares_fit(lambda v: np.ravel(model(v)) - y, params, **fit_opts)
    yhat = np.ravel(model(result.values))
    r = y - yhat
    n = r.size
    L = int(block_length or auto_block_length(r))
    if not 1 <= L <= n:
        raise ParameterError(f"block_length = {L}; expected 1 <= block_length <= {n}")
    rng = np.random.default_rng(seed)
    start = {s.name: s for s in as_parameters(params)}
    # restart each replicate from the original solution (faster, and the same basin)
    restart = {k: (result.values[k], start[k].lower, start[k].upper, start[k].vary) for k in start}
    n_blocks = math.ceil(n / L)
    rows = []
    for _ in range(n_boot):
        idx = (rng.integers(0, n, n_blocks)[:, None] + np.arange(L)[None, :]).ravel()[:n] % n
        ystar = yhat + r[idx]
        try:
            fit = least_squares_fit(lambda v, ys=ystar: np.ravel(model(v)) - ys, restart, **fit_opts)
        except SuwaveError:
            continue
        rows.append({k: fit.values[k] for k in result.free})
    return _summarise(rows, list(result.free), result.values, "block", n_boot, L)


def trial_bootstrap(
    fit_fn: Callable[[list[Any]], FitResult | Mapping[str, float]],
    items: Sequence[Any],
    *,
    n_boot: int = 200,
    seed: int = 0,
    point: FitResult | Mapping[str, float] | None = None,
) -> BootstrapResult:
    """Trial-level bootstrap of a pooled fit.

    Parameters
    ----------
    fit_fn : callable
        ``fit_fn(items) -> FitResult`` (or a mapping of parameter values) for a list of trials (or
        any per-trial data); it is called on resamples drawn with replacement.
    items : sequence
        The trials (at least 2).
    n_boot : int
        Replicates.
    seed : int
        Seed of the generator.
    point : FitResult or mapping, optional
        The fit to all items (computed when absent).

    Returns
    -------
    BootstrapResult
        The resampled estimates and their percentile intervals.
    """
    items = list(items)
    if len(items) < 2:
        raise FitError(f"trial bootstrap needs at least 2 trials; got {len(items)}")

    def vals(fit: FitResult | Mapping[str, float]) -> dict[str, float]:
        if isinstance(fit, FitResult):
            return {k: fit.values[k] for k in fit.free}
        return {k: float(v) for k, v in fit.items()}

    base = vals(point if point is not None else fit_fn(items))
    names = list(base)
    rng = np.random.default_rng(seed)
    rows = []
    m = len(items)
    for _ in range(n_boot):
        pick = rng.integers(0, m, m)
        try:
            rows.append(vals(fit_fn([items[i] for i in pick])))
        except SuwaveError:
            continue
    return _summarise(rows, names, base, "trial", n_boot, None)


def bootstrap(*args: Any, method: str = "block", **kwargs: Any) -> BootstrapResult:
    """Dispatch to :func:`block_bootstrap` (``method="block"``) or :func:`trial_bootstrap` (``"trial"``)."""
    if method == "block":
        return block_bootstrap(*args, **kwargs)
    if method == "trial":
        return trial_bootstrap(*args, **kwargs)
    raise ParameterError(f"bootstrap method {method!r}; expected 'block' or 'trial'")
