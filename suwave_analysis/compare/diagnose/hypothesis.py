"""One hypothesis fitted: the least-squares refit of a model (plus effects) with effective-sample-size statistics.

The engine of ``compare.diagnose`` fits every hypothesis with :func:`fit_hypothesis`; the sample
size in its criteria and standard errors is the effective one (:func:`effective_sample_size`), so
that an oversampled record's correlated residual does not reward extra parameters.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from scipy import stats

from ...errors import FitError, SuwaveError
from ...models.params import Parameter, Parameters

__all__ = ["Thresholds", "HypothesisFit", "effective_sample_size", "fit_hypothesis", "problem_params"]


# ------------------------------------------------------------------------------------ statistics
def _series_neff(r: np.ndarray, max_lag: int | None = None) -> float:
    """Effective size of one series from its autocorrelation (Geyer's initial positive sequence)."""
    r = r[np.isfinite(r)]
    n = r.size
    if n < 8:
        return float(n)
    x = r - r.mean()
    var = float(np.dot(x, x)) / n
    if var == 0.0:
        return float(n)
    max_lag = min(n - 2, max_lag or n // 2)
    m = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(x, m)
    acov = np.fft.irfft(f * np.conj(f), m)[: max_lag + 1] / n
    rho = acov / var
    # pair sums Gamma_k = rho_{2k} + rho_{2k+1} must stay positive; truncate at the first that is not
    tau = -1.0
    for k in range(0, max_lag // 2):
        g = rho[2 * k] + rho[2 * k + 1]
        if g <= 0:
            break
        tau += 2.0 * g
    tau = max(tau, 1.0 / n)
    return float(min(n, max(1.0, n / tau)))


def effective_sample_size(residual: np.ndarray, segments: Sequence[slice] | None = None) -> float:
    """Effective number of independent samples of a residual made of one or more series.

    Parameters
    ----------
    residual : ndarray
        Stacked residual (NaN samples ignored).
    segments : sequence of slice, optional
        The continuous series (trial x channel) in the stack; default: the whole residual is one.

    Returns
    -------
    float
        ``sum n_i / tau_i`` with ``tau_i = 1 + 2 sum rho_k`` the integrated autocorrelation time.
    """
    r = np.asarray(residual, float)
    segs = segments or [slice(0, r.size)]
    return float(sum(_series_neff(r[s]) for s in segs))


@dataclass(frozen=True)
class Thresholds:
    """Decision thresholds of a verdict (defaults calibrated on the acceptance matrix, see docs)."""

    delta_bic: float = -10.0          #: a candidate must lower BIC (n_eff) by more than this
    baseline_excess: float = 1.1      #: baseline rmse must exceed this multiple of the noise floor
    min_gain: float = 0.05            #: drop of residual mean square, in noise variances per sample
    min_z: float = 3.0                #: |strength - null| / stderr_eff at least this
    explained_ratio: float = 1.2      #: "explained" when rmse after <= this multiple of the noise
    tie_bic: float = 6.0              #: candidates closer than this are reported as not separable
    tie_fraction: float = 0.02        #: ... or closer than this fraction of the best delta BIC
    ladder_delta_bic: float = -10.0   #: a ladder step must pay at least this
    partly_ratio: float = 1.3         #: "partly explained" when the best model leaves more than this
    unexplained_ratio: float = 1.5    #: "unexplained residual" when nothing pays and the baseline is above this


# ------------------------------------------------------------------------------------ fitting
@dataclass
class HypothesisFit:
    """The fit of one hypothesis (baseline or baseline + effects)."""

    label: str
    values: dict[str, float]
    free: list[str]
    stderr: dict[str, float]
    residual: np.ndarray
    rss: float
    n: int
    n_eff: float
    success: bool
    message: str
    nfev: int
    seconds: float
    scale: float = 1.0
    jac: np.ndarray | None = None
    units: dict[str, str] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def k(self) -> int:
        """Number of free parameters."""
        return len(self.free)

    @property
    def params(self) -> Parameters:
        """The free parameters, typed: value, unit, bounds, the ``n_eff``-corrected stderr and the 95 %
        interval ``value ± t₀.₉₇₅(n_eff − k)·stderr`` (NaN when not identifiable), source
        ``"diagnosis refit (<label>)"``."""
        dof = self.n_eff - self.k
        tq = float(stats.t.ppf(0.975, dof)) if dof > 0 else math.inf
        out = Parameters()
        for k in self.free:
            v, se = float(self.values[k]), float(self.stderr.get(k, math.nan))
            lo, hi = self.bounds.get(k, (-math.inf, math.inf))
            half = tq * se if math.isfinite(se) else math.nan
            tol = 1e-6 * (hi - lo) if math.isfinite(hi - lo) else 0.0
            out.add(Parameter(k, v, self.units.get(k, ""), lo, hi, source=f"diagnosis refit ({self.label})",
                              stderr=se, ci95=(v - half, v + half), at_bound=v - lo <= tol or hi - v <= tol))
        return out

    @property
    def rms(self) -> float:
        """Weighted residual rms (1.0 = the noise floor)."""
        return math.sqrt(self.rss / self.n) if self.n else float("nan")

    @property
    def rmse(self) -> float:
        """Residual rms in the measured channel's SI unit."""
        return self.rms * self.scale

    def bic(self, n_eff: float | None = None) -> float:
        """Bayesian information criterion, on ``n_eff`` effective samples (default: the fit's own)."""
        ne = self.n_eff if n_eff is None else n_eff
        return ne * math.log(self.rss / self.n) + self.k * math.log(ne)

    def aicc(self, n_eff: float | None = None) -> float:
        """Small-sample corrected Akaike criterion, on ``n_eff`` effective samples (default: the fit's own)."""
        ne = self.n_eff if n_eff is None else n_eff
        k = self.k
        corr = 2.0 * k * (k + 1) / (ne - k - 1) if ne - k - 1 > 0 else float("inf")
        return ne * math.log(self.rss / self.n) + 2.0 * k + corr


def _param_fields(p: Any) -> tuple[float, float, float, bool]:
    if isinstance(p, (int, float)):
        return float(p), -np.inf, np.inf, True
    return (float(p.value), float(getattr(p, "lower", -np.inf)), float(getattr(p, "upper", np.inf)),
            bool(getattr(p, "vary", True)))


def _problem_units(problem: Any) -> dict[str, str]:
    params = problem.params() if callable(getattr(problem, "params", None)) else problem.params
    return {name: str(getattr(p, "unit", "")) for name, p in params.items()}


def problem_params(problem: Any) -> dict[str, tuple[float, float, float, bool]]:
    """A problem's parameters as ``name -> (value, lower, upper, vary)`` (from ``problem.params``, a
    mapping of :class:`~suwave_analysis.models.params.Parameter` or of plain numbers: free, unbounded)."""
    params = problem.params() if callable(getattr(problem, "params", None)) else problem.params
    return {name: _param_fields(p) for name, p in params.items()}


def _residual_scale(problem: Any) -> float:
    s = getattr(problem, "residual_scale", None)
    if s is None:
        s = getattr(problem, "noise_rms", None)
    try:
        s = float(np.nanmean(np.asarray(s, float))) if s is not None else 1.0
    except (TypeError, ValueError):
        s = 1.0
    return s if math.isfinite(s) and s > 0 else 1.0


def fit_hypothesis(problem: Any, label: str, *, start: Mapping[str, float] | None = None,
                   free: Sequence[str] | None = None, max_nfev: int = 200, tol: float = 1e-8) -> HypothesisFit:
    """Least-squares fit of a problem's free parameters, with n_eff-corrected standard errors.

    Parameters
    ----------
    problem : object
        ``params`` and ``residual(values)`` (see the module docstring).
    label : str
        Name of the hypothesis, for reports.
    start : mapping, optional
        Warm start (values of any parameters; others start at their defaults). Values outside the
        bounds are moved just inside them.
    free : sequence of str, optional
        Names to vary (default: those with ``vary=True``).
    tol : float
        ``ftol`` and ``xtol`` of the solver (candidate refits use 1e-6: their RSS matters to a few
        digits only, and each iteration costs simulations).
    max_nfev : int
        Most residual evaluations of the fit.

    Returns
    -------
    HypothesisFit
        The fitted values, residual sum of squares, criteria and standard errors.
    """
    t0 = time.perf_counter()
    spec = problem_params(problem)
    values = {k: v[0] for k, v in spec.items()}
    for k, v in (start or {}).items():
        if k in values:
            values[k] = float(v)
    names = [k for k in (free if free is not None else [k for k, v in spec.items() if v[3]]) if k in spec]
    lo = np.array([spec[k][1] for k in names], float)
    hi = np.array([spec[k][2] for k in names], float)
    x0 = np.array([values[k] for k in names], float)
    span = np.where(np.isfinite(hi - lo), hi - lo, np.maximum(np.abs(x0), 1.0))
    x0 = np.clip(x0, lo + 1e-9 * span, hi - 1e-9 * span)

    def full(x: np.ndarray) -> dict[str, float]:
        d = dict(values)
        d.update(zip(names, map(float, x)))
        return d

    def fun(x: np.ndarray) -> np.ndarray:
        r = np.asarray(problem.residual(full(x)), float)
        return np.where(np.isfinite(r), r, 0.0)

    segments = getattr(problem, "segments", None)
    scale = _residual_scale(problem)
    sparsity = _sparsity(problem, names)
    try:
        if names:
            opts: dict[str, Any] = {"jac_sparsity": sparsity} if sparsity is not None else {}
            sol = least_squares(fun, x0, bounds=(lo, hi), x_scale="jac", max_nfev=max_nfev, method="trf",
                                ftol=tol, xtol=tol, **opts)
            jac = sol.jac.toarray() if hasattr(sol.jac, "toarray") else np.asarray(sol.jac)
            x, ok, msg, nfev = sol.x, bool(sol.success), str(sol.message), int(sol.nfev)
            r = sol.fun
        else:
            x, jac, ok, msg, nfev = x0, np.zeros((0, 0)), True, "nothing to fit", 1
            r = fun(x0)
    except SuwaveError:
        raise
    except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
        raise FitError(f"{label}: fit failed: {exc}") from exc
    raw = np.asarray(problem.residual(full(x)), float)
    n = int(np.isfinite(raw).sum())
    sigma = getattr(problem, "residual_sigma", None)
    if sigma is not None and np.shape(sigma) == raw.shape and n:
        ok_r = np.isfinite(raw) & np.isfinite(np.asarray(sigma, float))  # rows in the reported unit
        if ok_r.any():
            rmse_si = float(np.sqrt(np.mean((raw[ok_r] * np.asarray(sigma)[ok_r]) ** 2)))
            rms_w = float(np.sqrt(np.mean(raw[ok_r] ** 2)))
            scale = rmse_si / rms_w if rms_w > 0 else scale
    rss = float(np.sum(r ** 2))
    n_eff = effective_sample_size(np.where(np.isfinite(raw), raw, np.nan), segments)
    stderr: dict[str, float] = {}
    if names and n > len(names):
        stderr = _stderr(jac, rss / (n - len(names)), max(1.0, n / max(n_eff, 1.0)), names)
    return HypothesisFit(label=label, values=full(x), free=list(names), stderr=stderr, residual=raw,
                         rss=max(rss, 1e-300), n=n, n_eff=n_eff, success=ok, message=msg, nfev=nfev,
                         seconds=time.perf_counter() - t0, scale=scale, jac=jac if names else None,
                         units={k: u for k, u in _problem_units(problem).items() if k in names},
                         bounds={k: (float(spec[k][1]), float(spec[k][2])) for k in names})


def _stderr(jac: np.ndarray, s2: float, inflate: float, names: Sequence[str]) -> dict[str, float]:
    """Standard errors from ``s2 (J^T J)^-1`` inflated by ``n / n_eff``; inf for unidentifiable parameters.

    The Jacobian's columns are normalised first; a parameter with a sizeable component along a
    singular direction (relative singular value < 1e-7: two parameters that do the same thing, such as
    a dead time and the onset ``t0``) gets an infinite standard error instead of pinv's small one.
    """
    try:
        norms = np.linalg.norm(jac, axis=0)
        safe = np.where(norms > 0, norms, 1.0)
        J = jac / safe
        _, sv, vt = np.linalg.svd(J, full_matrices=False)
        if sv.size == 0 or sv[0] == 0:
            return {k: float("inf") for k in names}
        good = sv > 1e-7 * sv[0]
        cov_n = (vt[good].T / sv[good] ** 2) @ vt[good]
        bad = np.zeros(len(names), bool)
        for row in vt[~good]:
            bad |= np.abs(row) > 0.1
        bad |= norms == 0
        var = np.diag(cov_n) / safe ** 2 * s2 * inflate
        return {k: (float("inf") if bad[i] else float(np.sqrt(max(var[i], 0.0)))) for i, k in enumerate(names)}
    except np.linalg.LinAlgError:
        return {k: float("nan") for k in names}


def _sparsity(problem: Any, names: Sequence[str]) -> Any:
    """Jacobian sparsity from ``problem.param_rows(name)`` (rows a parameter moves), or None."""
    rows_of = getattr(problem, "param_rows", None)
    if rows_of is None or not names:
        return None
    n = int(getattr(problem, "residual_sigma", np.zeros(0)).size) or None
    if n is None:
        return None
    from scipy.sparse import csr_matrix

    rows = [rows_of(k) for k in names]
    if all(r is None for r in rows):
        return None
    # the pattern from index arrays (a LIL matrix filled slice by slice cost more than some fits)
    ii: list[np.ndarray] = []
    jj: list[np.ndarray] = []
    for j, rr in enumerate(rows):
        for a, b in ([(0, n)] if rr is None else rr):
            ii.append(np.arange(a, b))
            jj.append(np.full(b - a, j))
    i_all = np.concatenate(ii) if ii else np.zeros(0, int)
    j_all = np.concatenate(jj) if jj else np.zeros(0, int)
    mat = csr_matrix((np.ones(i_all.size, dtype=np.int8), (i_all, j_all)), shape=(n, len(names)))
    mat.sum_duplicates()
    mat.data[:] = 1
    return mat
