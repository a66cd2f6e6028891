"""The least-squares engine: :func:`least_squares_fit` and its :class:`FitResult`.

A fit problem is a residual function of named parameter values and a set of parameters (value,
bounds, vary). Only ``vary=True`` parameters are free; bounds are respected (never clipped: a start
value outside its bounds raises :class:`~suwave_analysis.errors.ParameterError`). The result carries
the covariance from the Jacobian at the solution, ``cov = s² (JᵀJ)⁻¹`` with ``s² = RSS/(n − k)``,
95 % intervals from the t-distribution with ``n − k`` degrees of freedom, and the information
criteria of a Gaussian likelihood (``AIC = n ln(RSS/n) + 2k``, ``BIC = n ln(RSS/n) + k ln n``).

Residuals of a time series are often correlated (a filtered signal, a vibration): the plain
Jacobian covariance is then too narrow. ``cov_method="hac"`` uses a Newey–West (Bartlett-kernel)
sandwich estimate instead, and ``n_eff`` scales the covariance by ``n / n_eff`` when the effective
number of independent samples is known (e.g. for a low-pass filtered record).

>>> import numpy as np
>>> t = np.linspace(0.0, 1.0, 50)
>>> y = 2.0 * t + 1.0
>>> res = least_squares_fit(lambda p: p["a"] * t + p["b"] - y, {"a": 1.0, "b": 0.0})
>>> round(res.values["a"], 6), round(res.values["b"], 6)
(2.0, 1.0)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

import numpy as np
import pandas as pd
from scipy import optimize, stats

from ..errors import FitError, ParameterError

__all__ = ["ParamSpec", "FitResult", "least_squares_fit", "param_specs"]

Residual = Callable[[dict[str, float]], np.ndarray]


@dataclass(frozen=True)
class ParamSpec:
    """One parameter as the engine sees it (read from a ``models.Parameter`` or a plain number)."""

    name: str
    value: float
    lower: float = -math.inf
    upper: float = math.inf
    vary: bool = True
    unit: str = ""


def param_specs(params: Any) -> list[ParamSpec]:
    """Read parameters in any of the accepted forms.

    Parameters
    ----------
    params : Parameters, mapping or iterable
        A :class:`suwave_analysis.models.Parameters` (or any mapping of name to an object with
        ``value``, ``lower``, ``upper``, ``vary`` attributes), a mapping of name to a float (free and
        unbounded), a mapping of name to ``(value, lower, upper)`` or ``(value, lower, upper, vary)``,
        or an iterable of :class:`ParamSpec`.

    Returns
    -------
    list of ParamSpec
        In the given order.
    """
    if isinstance(params, Mapping):
        items: Iterable[tuple[str, Any]] = params.items()
    else:
        items = ((p.name, p) for p in params)
    out = []
    for name, p in items:
        if isinstance(p, ParamSpec):
            spec = p
        elif hasattr(p, "value"):
            spec = ParamSpec(str(name), float(p.value), float(getattr(p, "lower", -math.inf)),
                             float(getattr(p, "upper", math.inf)), bool(getattr(p, "vary", True)),
                             str(getattr(p, "unit", "")))
        elif isinstance(p, (tuple, list)):
            vals = list(p) + [True] * (4 - len(p)) if len(p) < 4 else list(p)
            spec = ParamSpec(str(name), float(vals[0]), float(vals[1]), float(vals[2]), bool(vals[3]))
        else:
            spec = ParamSpec(str(name), float(p))
        if not spec.lower < spec.upper and spec.vary:
            raise ParameterError(f"parameter {spec.name!r}: bounds [{spec.lower}, {spec.upper}] are empty; "
                                 "expected lower < upper", parameter=spec.name)
        if spec.vary and not spec.lower <= spec.value <= spec.upper:
            raise ParameterError(f"parameter {spec.name!r}: start value {spec.value} is outside its bounds "
                                 f"[{spec.lower}, {spec.upper}]", parameter=spec.name)
        if not math.isfinite(spec.value):
            raise ParameterError(f"parameter {spec.name!r}: value {spec.value} is not finite", parameter=spec.name)
        out.append(spec)
    return out


@dataclass
class FitResult:
    """The outcome of a least-squares fit.

    Attributes
    ----------
    values : dict
        Every parameter (free and fixed) at the solution, SI.
    stderr : dict
        Standard error of each parameter (0 for fixed ones, NaN when not identifiable).
    ci95 : dict
        ``name -> (lo, hi)``, the 95 % interval ``value ± t₀.₉₇₅(n − k)·stderr``.
    cov : ndarray
        Covariance of the free parameters, in the order of :attr:`free`.
    free : list of str
        Names of the free parameters.
    residual : ndarray
        Residual vector at the solution.
    n, k : int
        Number of residuals and of free parameters.
    success : bool
        Whether the optimiser converged and the covariance is finite.
    message : str
        The optimiser's message plus notes (parameters at a bound, singular Jacobian).
    units : dict
        Unit of each parameter, when the parameters carried one.
    cov_method : str
        ``"jacobian"`` or ``"hac"``.
    at_bound : list of str
        Free parameters that ended on a bound (their interval is unreliable).
    nfev : int
        Residual evaluations.
    """

    values: dict[str, float]
    stderr: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    cov: np.ndarray
    free: list[str]
    residual: np.ndarray
    n: int
    k: int
    success: bool
    message: str
    units: dict[str, str] = field(default_factory=dict)
    cov_method: str = "jacobian"
    at_bound: list[str] = field(default_factory=list)
    nfev: int = 0
    jac: np.ndarray | None = field(default=None, repr=False)

    @property
    def rss(self) -> float:
        """Residual sum of squares."""
        return float(np.sum(self.residual ** 2))

    @property
    def rmse(self) -> float:
        """Root-mean-square residual, ``sqrt(RSS / n)``."""
        return math.sqrt(self.rss / self.n) if self.n else math.nan

    @property
    def dof(self) -> int:
        """Degrees of freedom ``n − k``."""
        return self.n - self.k

    def _loglik_term(self) -> float:
        rss = max(self.rss, np.finfo(float).tiny)
        return self.n * math.log(rss / self.n)

    @property
    def aic(self) -> float:
        """Akaike information criterion, ``n ln(RSS/n) + 2k``."""
        return self._loglik_term() + 2 * self.k

    @property
    def aicc(self) -> float:
        """AIC with the small-sample correction ``2k(k + 1)/(n − k − 1)`` (inf when n ≤ k + 1)."""
        denom = self.n - self.k - 1
        return self.aic + (2 * self.k * (self.k + 1) / denom if denom > 0 else math.inf)

    @property
    def bic(self) -> float:
        """Bayesian information criterion, ``n ln(RSS/n) + k ln n``."""
        return self._loglik_term() + self.k * math.log(self.n)

    def correlation(self) -> pd.DataFrame:
        """Correlation matrix of the free parameters as a DataFrame."""
        sd = np.sqrt(np.diag(self.cov))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = self.cov / np.outer(sd, sd)
        return pd.DataFrame(corr, index=self.free, columns=self.free)

    def to_pandas(self) -> pd.DataFrame:
        """One row per parameter: value, stderr, ci95_lo, ci95_hi, unit, vary."""
        rows = [{"name": k, "value": v, "stderr": self.stderr[k], "ci95_lo": self.ci95[k][0],
                 "ci95_hi": self.ci95[k][1], "unit": self.units.get(k, ""), "vary": k in self.free}
                for k, v in self.values.items()]
        return pd.DataFrame(rows).set_index("name")

    def param(self, name: str) -> dict[str, Any]:
        """``{"value", "stderr", "ci95"}`` of one parameter (the JSON block used by the CLI)."""
        return {"value": self.values[name], "stderr": self.stderr[name], "ci95": list(self.ci95[name])}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "params": {k: {**self.param(k), "unit": self.units.get(k, ""), "vary": k in self.free}
                       for k in self.values},
            "n": self.n, "k": self.k, "rss": self.rss, "rmse": self.rmse,
            "aic": self.aic, "aicc": self.aicc, "bic": self.bic,
            "success": self.success, "message": self.message, "cov_method": self.cov_method,
            "at_bound": list(self.at_bound), "nfev": self.nfev,
        }

    def __str__(self) -> str:
        from .report import format_fit

        return format_fit(self)


def _hac_meat(jac: np.ndarray, r: np.ndarray, lags: int) -> np.ndarray:
    """Newey–West estimate of ``Jᵀ Σ J`` with Bartlett weights up to ``lags``."""
    g = jac * r[:, None]
    meat = g.T @ g
    for lag in range(1, lags + 1):
        w = 1.0 - lag / (lags + 1.0)
        gamma = g[lag:].T @ g[:-lag]
        meat += w * (gamma + gamma.T)
    return meat


def _spectral_meat(jac: np.ndarray, r: np.ndarray, smooth_bins: int | None) -> np.ndarray:
    """``Jᵀ Σ J`` for a stationary residual: Σ from the smoothed periodogram of ``r`` (the DFT of its
    autocovariance), so that noise only counts in the frequency band where the Jacobian has energy."""
    n = r.size
    N = 1 << int(math.ceil(math.log2(2 * n)))
    R = np.fft.rfft(r - r.mean(), N)
    P = (np.abs(R) ** 2) / n  # periodogram: estimates sum_l C(l) e^{-i w l}
    w = int(smooth_bins if smooth_bins is not None else max(8, N // 128))
    kern = np.ones(2 * w + 1) / (2 * w + 1)
    Pe = np.concatenate([P[w:0:-1], P, P[-2:-w - 2:-1]])  # even extension at both ends
    Ps = np.convolve(Pe, kern, mode="valid")
    JF = np.fft.rfft(jac, N, axis=0)
    wgt = np.full(Ps.size, 2.0)
    wgt[0] = 1.0
    if N % 2 == 0:
        wgt[-1] = 1.0
    meat = (JF.conj().T * (wgt * Ps)) @ JF / N
    return np.real(meat)


class _Objective:
    """The flattened residual as a function of the free parameters' vector; non-finite values raise."""

    def __init__(self, residual: Residual, base: Mapping[str, float], names: list[str], trial: str | None) -> None:
        self.residual, self.base, self.names, self.trial = residual, dict(base), list(names), trial

    def values(self, x: np.ndarray) -> dict[str, float]:
        vals = dict(self.base)
        vals.update(zip(self.names, (float(v) for v in x)))
        return vals

    def __call__(self, x: np.ndarray) -> np.ndarray:
        r = np.asarray(self.residual(self.values(x)), dtype=float).ravel()
        if not np.all(np.isfinite(r)):
            bad = int(np.count_nonzero(~np.isfinite(r)))
            where = f"{self.trial}: " if self.trial else ""
            raise FitError(f"{where}residual has {bad} non-finite values at "
                           f"{ {k: round(v, 6) for k, v in self.values(x).items()} }; expected finite numbers",
                           trial=self.trial)
        return r


def _held(r: np.ndarray, base: Mapping[str, float], units: dict[str, str], cov_method: str) -> FitResult:
    """The result of a fit with no free parameter: the residual at the given values."""
    return FitResult(dict(base), {k: 0.0 for k in base}, {k: (v, v) for k, v in base.items()}, np.zeros((0, 0)),
                     [], r, r.size, 0, True, "no free parameters", units, cov_method, [], 1)


def _start(free: list[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(x0, lower, upper, span)`` of the free parameters, the start strictly inside finite bounds.

    ``least_squares`` wants a start strictly inside finite bounds for 'trf': a start sitting on one is nudged.
    """
    x0 = np.array([s.value for s in free])
    lb = np.array([s.lower for s in free])
    ub = np.array([s.upper for s in free])
    span = np.where(np.isfinite(ub - lb), ub - lb, 1.0)
    return np.clip(x0, lb + 1e-9 * span, ub - 1e-9 * span), lb, ub, span


def _covariance(jac: np.ndarray, r: np.ndarray, cov_method: str, hac_lags: int | None, clusters: np.ndarray | None,
                absolute_sigma: bool, n_eff: float | None, notes: list[str]) -> tuple[np.ndarray, np.ndarray, float]:
    """``(covariance, standard errors, degrees of freedom of the t-quantile)`` of a fit (see :func:`least_squares_fit`).

    A singular Jacobian gives NaN (noted in ``notes``).
    """
    n, k = jac.shape
    dof = n - k
    rss = float(r @ r)
    # covariance via SVD of J (pseudo-inverse of JᵀJ with a relative singular-value cut, as curve_fit)
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    thresh = np.finfo(float).eps * max(jac.shape) * (sv[0] if sv.size else 0.0)
    keep = sv > thresh
    singular = not np.all(keep)
    jtj_inv = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    if cov_method == "hac":
        lags = hac_lags if hac_lags is not None else int(math.ceil(4.0 * (n / 100.0) ** (2.0 / 9.0)))
        cov = jtj_inv @ _hac_meat(jac, r, min(lags, n - 1)) @ jtj_inv * (n / dof if dof > 0 else math.inf)
    elif cov_method == "spectral":
        cov = jtj_inv @ _spectral_meat(jac, r, hac_lags) @ jtj_inv * (n / dof if dof > 0 else math.inf)
    elif cov_method == "cluster":
        labels = np.asarray(clusters).ravel() if clusters is not None else None
        if labels is None or labels.size != n:
            raise ParameterError(f"cov_method 'cluster' needs one cluster label per residual ({n})")
        groups = np.unique(labels)
        if groups.size < 3:
            raise ParameterError(f"cov_method 'cluster' needs at least 3 clusters; got {groups.size}")
        meat = np.zeros((k, k))
        for gl in groups:
            sel = labels == gl
            sg = jac[sel].T @ r[sel]
            meat += np.outer(sg, sg)
        G_ = groups.size
        cov = jtj_inv @ meat @ jtj_inv * (G_ / (G_ - 1)) * ((n - 1) / dof if dof > 0 else math.inf)
    else:
        s2 = 1.0 if absolute_sigma else (rss / dof if dof > 0 else math.inf)
        cov = jtj_inv * s2
    eff_dof = float(dof) if cov_method != "cluster" else float(np.unique(np.asarray(clusters)).size - 1)
    if n_eff is not None:
        if not 0 < n_eff <= n:
            raise ParameterError(f"n_eff = {n_eff}; expected 0 < n_eff <= n = {n}")
        cov = cov * (n / n_eff)
        eff_dof = max(n_eff - k, 1.0)
    if singular:
        notes.append("Jacobian is singular: some parameters are not identifiable")
        cov = np.full((k, k), np.nan)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None)) if not singular else np.full(k, np.nan)
    return cov, sd, eff_dof


def least_squares_fit(
    residual: Residual,
    params: Any,
    *,
    x_scale: str | np.ndarray | Mapping[str, float] = "jac",
    loss: str = "linear",
    method: str = "trf",
    max_nfev: int | None = None,
    ftol: float = 1e-10,
    xtol: float = 1e-10,
    gtol: float = 1e-10,
    diff_step: float | None = None,
    cov_method: str = "jacobian",
    hac_lags: int | None = None,
    n_eff: float | None = None,
    absolute_sigma: bool = False,
    raise_on_failure: bool = False,
    trial: str | None = None,
    jac_sparsity: np.ndarray | None = None,
    clusters: np.ndarray | None = None,
) -> FitResult:
    """Minimise ``sum(residual(values)**2)`` over the free parameters.

    Parameters
    ----------
    residual : callable
        ``residual(values: dict[str, float]) -> ndarray`` (any shape; flattened). Non-finite residuals
        raise :class:`FitError`.
    params : Parameters or mapping
        Start values, bounds and vary flags (see :func:`param_specs`).
    x_scale : "jac", array or mapping, optional
        Characteristic scale of each free parameter (``scipy.optimize.least_squares``).
    loss, method, max_nfev, ftol, xtol, gtol, diff_step
        Passed to ``scipy.optimize.least_squares``.
    cov_method : {"jacobian", "hac", "spectral", "cluster"}
        ``"jacobian"``: ``s² (JᵀJ)⁻¹``. ``"hac"``: Newey–West sandwich
        ``(JᵀJ)⁻¹ Ĵ (JᵀJ)⁻¹`` for serially correlated residuals, ``Ĵ`` from the residual
        autocovariance up to ``hac_lags`` (default ``⌈4 (n/100)^(2/9)⌉``). ``"spectral"``: the same
        sandwich with ``Ĵ = Σ_f J(f)ᴴ S(f) J(f)``, ``S`` the residual periodogram smoothed over
        ``hac_lags`` bins on each side (default N/128 of the 2n-point FFT): residual power counts only
        where the Jacobian has energy (a sample-ordered, uniformly sampled residual is assumed).
        ``"cluster"``: cluster-robust sandwich over ``clusters`` (see there).
    n_eff : float, optional
        Effective number of independent residuals; the covariance is multiplied by ``n / n_eff``
        (and the t-quantile uses ``n_eff − k`` degrees of freedom).
    absolute_sigma : bool
        When the residuals are already divided by their known standard deviation, use ``s² = 1``.
    raise_on_failure : bool
        Raise :class:`FitError` if the optimiser does not converge (default: report it in ``success``).
    trial : str, optional
        Name used in error messages.
    clusters : ndarray, optional
        For ``cov_method="cluster"``: a label per residual (e.g. the trial it belongs to). The
        cluster-robust sandwich ``(JᵀJ)⁻¹ [Σ_g s_g s_gᵀ] (JᵀJ)⁻¹``, ``s_g = J_gᵀ r_g``, allows any correlation
        inside a cluster (a per-trial systematic error such as a wrong entry speed) and takes the
        t-quantile with ``G − 1`` degrees of freedom (G clusters, at least 3).
    jac_sparsity : ndarray, optional
        ``(n, k)`` 0/1 pattern of the Jacobian (columns in the order of the free parameters): columns
        that share no row are finite-differenced together (e.g. per-trial nuisance parameters).

    Returns
    -------
    FitResult
    """
    specs = param_specs(params)
    where = f"{trial}: " if trial else ""
    free = [s for s in specs if s.vary]
    base = {s.name: s.value for s in specs}
    names = [s.name for s in free]
    if cov_method not in ("jacobian", "hac", "spectral", "cluster"):
        raise ParameterError(f"cov_method {cov_method!r}; expected 'jacobian', 'hac', 'spectral' or 'cluster'")

    fun = _Objective(residual, base, names, trial)
    values_of = fun.values

    units = {s.name: s.unit for s in specs if s.unit}
    if not free:
        return _held(fun(np.array([])), base, units, cov_method)

    x0, lb, ub, span = _start(free)
    if isinstance(x_scale, Mapping):
        x_scale = np.array([float(x_scale.get(n, 1.0)) for n in names])
    r0 = fun(x0)
    n, k = r0.size, len(free)
    if n < k:
        raise FitError(f"{where}{n} residuals for {k} free parameters; expected at least as many residuals",
                       trial=trial)
    extra = {} if jac_sparsity is None else {"jac_sparsity": jac_sparsity}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        sol = optimize.least_squares(fun, x0, bounds=(lb, ub), x_scale=x_scale, loss=loss, method=method, **extra,
                                     max_nfev=max_nfev, ftol=ftol, xtol=xtol, gtol=gtol, diff_step=diff_step)
    r = np.asarray(sol.fun, dtype=float)
    jac = sol.jac.toarray() if hasattr(sol.jac, "toarray") else np.asarray(sol.jac, dtype=float)
    notes = [str(sol.message)]

    cov, sd, eff_dof = _covariance(jac, r, cov_method, hac_lags, clusters, absolute_sigma, n_eff, notes)
    tq = float(stats.t.ppf(0.975, eff_dof)) if eff_dof > 0 else math.inf

    vals = values_of(sol.x)
    stderr = {s.name: 0.0 for s in specs} | {name: float(e) for name, e in zip(names, sd)}
    ci = {name: (v, v) for name, v in vals.items()} | {
        name: (float(v - tq * e), float(v + tq * e)) for name, v, e in zip(names, sol.x, sd)}
    tol = 1e-6 * span
    at_bound = [nm for nm, v, lo, hi, tl in zip(names, sol.x, lb, ub, tol) if v - lo <= tl or hi - v <= tl]
    if at_bound:
        notes.append(f"at a bound: {', '.join(at_bound)}")
    success = bool(sol.success) and bool(np.all(np.isfinite(sd)))  # a singular Jacobian gives NaN
    if raise_on_failure and not success:
        raise FitError(f"{where}fit did not converge: {'; '.join(notes)}", trial=trial)
    return FitResult(vals, stderr, ci, cov, names, r, n, k, success, "; ".join(notes), units, cov_method,
                     at_bound, int(sol.nfev), jac)
