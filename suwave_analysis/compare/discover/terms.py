"""Discovery of a missing term that no catalogue effect explains: sparse regression of the residual.

When no catalogue effect explains a residual, the residual itself says what it depends on. We regress
it on a *library* of candidate terms (functions of the model's states and inputs: polynomials,
``|v| v``, ``sign(omega)``, products with the immersed length or wetted area, the thrust, derivatives
of signals = lags, sinusoids at the residual's spectral peaks = resonances) with sequentially
thresholded least squares (STLSQ, Brunton et al. 2016, the default optimiser of PySINDy), choose the
sparsity by blocked cross-validation, keep only the terms that survive *stability selection*
(Meinshausen & Bühlmann 2010: the fraction of block-bootstrap half-samples in which a term is selected),
and name the winner by the state or signal it depends on, in physical words.

Two ways to build the library (both give columns in the measured channel's units, aligned with the
residual):

* **direct** (:func:`signal_library`): for impact and thrust the measured channel *is* a force or an
  acceleration, so a missing force appears in it directly; the columns are functions of the model's
  signals at the measurement times (``ComparisonProblem.signals``).
* **sensitivity** (:func:`sensitivity_columns`): for takeoff the measured channels are marker
  positions, the integral of the forces; each term is added to the model as a generalised force
  ``c * phi(states)`` and its column is the change of the residual per unit ``c`` (a linearisation
  of the measurement map). The regression is then exact to first order in the missing force.

The module is pure numpy (no scikit-learn).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...errors import FitError
from ...data import median_step
from ...kinds.registry import get_kind

__all__ = [
    "Term", "Discovered", "DiscoveryResult", "stlsq", "stlsq_gram", "choose_threshold", "stability_selection",
    "discover_terms", "signal_library", "spectral_peaks", "sensitivity_columns",
]


@dataclass(frozen=True)
class Term:
    """One library term.

    Attributes
    ----------
    name : str
        Formula-like name, ``"|v|*v"``, ``"d/dt T"``, ``"sin(2 pi 37.0 Hz t)"``.
    depends_on : str
        The state or signal the term depends on (``"v"``, ``"qB_dot"``, ``"T"``, ``"resonance"``).
    words : str
        The physical reading of a non-zero coefficient, e.g. ``"a torque opposing the hinge rate"``.
    unit : str
        Unit of the coefficient (measured unit per term unit), for reports.
    group : str, optional
        Terms of one group (e.g. the sine and cosine of one frequency) are reported together.
    """

    name: str
    depends_on: str
    words: str
    unit: str = ""
    group: str = ""


@dataclass(frozen=True)
class Discovered:
    """A term that survived the sparse regression and stability selection."""

    term: str
    depends_on: str
    words: str
    coefficient: float
    unit: str
    stability: float
    rmse: float
    explained: float
    #: the term as an effect (takeoff: a ``LibraryForce`` with coefficient ``"<name>.c"``), or None when
    #: the term is a direct regressor only (impact, thrust); the diagnosis refits it as a ladder rung
    effect: Any = field(default=None, compare=False, repr=False)
    rmse_refit: float = float("nan")          #: rmse of the refitted model with the term (measured unit)
    delta_bic: float = float("nan")           #: its BIC change against the rung below (n_eff)
    coefficient_refit: float = float("nan")   #: the refitted coefficient
    coefficient_stderr: float = float("nan")  #: its n_eff-corrected standard error
    significant: bool | None = None           #: the ladder's rule (None: not refitted)
    rmse_alone: float = float("nan")          #: rmse of base + this term alone (no catalogue effects)
    delta_bic_alone: float = float("nan")     #: BIC of base + this term minus that of the ladder's model

    def to_dict(self) -> dict[str, Any]:
        """The discovered term as a JSON-ready dict."""
        return {"term": self.term, "depends_on": self.depends_on, "description": self.words,
                "coefficient": self.coefficient, "unit": self.unit, "stability": self.stability,
                "rmse": self.rmse, "explained_fraction": self.explained, "rmse_refit": self.rmse_refit,
                "delta_bic": self.delta_bic, "coefficient_refit": self.coefficient_refit,
                "coefficient_stderr": self.coefficient_stderr, "significant": self.significant,
                "rmse_alone": self.rmse_alone, "delta_bic_alone": self.delta_bic_alone}


@dataclass
class DiscoveryResult:
    """All selected terms (best first), the chosen threshold and the rmse before/after."""

    terms: list[Discovered] = field(default_factory=list)
    threshold: float = float("nan")
    rmse_before: float = float("nan")
    rmse_after: float = float("nan")
    library: list[str] = field(default_factory=list)
    #: library terms that alone explain nearly as much as the first term (collinear with it: the
    #: linear regression cannot tell them apart; the diagnosis's nonlinear refit can), best first
    alternatives: list[Discovered] = field(default_factory=list)

    def to_list(self) -> list[dict[str, Any]]:
        """Every selected term as a JSON-ready dict."""
        return [t.to_dict() for t in self.terms]


# ------------------------------------------------------------------------------------ regression core
def stlsq(X: np.ndarray, y: np.ndarray, threshold: float, *, alpha: float = 1e-3,
          max_iter: int = 20) -> np.ndarray:
    """Sequentially thresholded least squares on column-normalised ``X``.

    Parameters
    ----------
    X : ndarray, shape (n, p)
        Library, each column already scaled to unit rms (the threshold is then in residual units per
        unit-rms term).
    y : ndarray, shape (n,)
        Target.
    threshold : float
        Coefficients with ``|c| < threshold`` are set to zero and the rest refitted.
    alpha : float
        Ridge regularisation relative to ``n`` (keeps collinear libraries well posed).
    max_iter : int  Most thresholding iterations.

    Returns
    -------
    ndarray, shape (p,)
        Sparse coefficients.
    """
    X = np.asarray(X, float)
    return stlsq_gram(X.T @ X, X.T @ np.asarray(y, float), X.shape[0], threshold, alpha=alpha, max_iter=max_iter)


def stlsq_gram(G: np.ndarray, b: np.ndarray, n: int, threshold: float, *, alpha: float = 1e-3,
               max_iter: int = 20) -> np.ndarray:
    """:func:`stlsq` from the normal equations ``G = X^T X``, ``b = X^T y`` of ``n`` rows (the same
    answer; sub-samples made of blocks add their blocks' Gram matrices instead of re-multiplying)."""
    p = G.shape[0]
    active = np.ones(p, bool)
    coef = np.zeros(p)
    for _ in range(max_iter):
        if not active.any():
            return np.zeros(p)
        Ga = G[np.ix_(active, active)] + alpha * n * np.eye(int(active.sum()))
        ca = np.linalg.solve(Ga, b[active])
        coef = np.zeros(p)
        coef[active] = ca
        new = active & (np.abs(coef) >= threshold)
        if np.array_equal(new, active):
            break
        active = new
    coef[~active] = 0.0
    return coef


def _chunk_grams(X: np.ndarray, y: np.ndarray, chunks: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Per chunk of rows: X^T X, X^T y, y^T y and the row count."""
    G = np.stack([X[c].T @ X[c] for c in chunks])
    b = np.stack([X[c].T @ y[c] for c in chunks])
    yy = np.array([float(y[c] @ y[c]) for c in chunks])
    n = np.array([len(c) for c in chunks], float)
    return G, b, yy, n


def _blocks(n: int, folds: int, per_fold: int = 6) -> list[np.ndarray]:
    """Fold index sets made of ``per_fold`` short contiguous blocks each, interleaved over the record
    (so a fold is neither one end of the record, which would test extrapolation, nor isolated samples,
    which would leak through the correlation of neighbours)."""
    nb = folds * per_fold
    edges = np.linspace(0, n, nb + 1).astype(int)
    chunks = [np.arange(edges[i], edges[i + 1]) for i in range(nb)]
    return [np.concatenate(chunks[j::folds]) for j in range(folds)]


def choose_threshold(X: np.ndarray, y: np.ndarray, thresholds: np.ndarray, *, folds: int = 5,
                     one_se: bool = True) -> tuple[float, np.ndarray]:
    """Pick the STLSQ threshold by blocked K-fold cross-validation.

    Short contiguous blocks (not random rows) are held out, because neighbouring samples of an
    oversampled record are correlated and random folds would reward over-fitting; the blocks of a
    fold are interleaved over the record so that no fold asks for extrapolation. With ``one_se`` the largest
    threshold (sparsest model) whose CV error is within one standard error of the best is chosen.
    The fits and errors are computed from each fold's normal equations (one pass over the data).

    Returns
    -------
    threshold : float
    cv_error : ndarray
        Mean held-out mean-square error per threshold.
    """
    n = len(y)
    Gf, bf, yyf, nf = _chunk_grams(X, y, _blocks(n, folds))
    G, b = Gf.sum(axis=0), bf.sum(axis=0)
    errs = np.zeros((len(thresholds), folds))
    for j in range(folds):
        for i, thr in enumerate(thresholds):
            c = stlsq_gram(G - Gf[j], b - bf[j], int(n - nf[j]), thr)
            errs[i, j] = max(yyf[j] - 2.0 * float(c @ bf[j]) + float(c @ Gf[j] @ c), 0.0) / max(nf[j], 1.0)
    mean = errs.mean(axis=1)
    best = int(np.argmin(mean))
    if not one_se:
        return float(thresholds[best]), mean
    se = errs[best].std(ddof=1) / np.sqrt(folds) if folds > 1 else 0.0
    ok = np.nonzero(mean <= mean[best] + se)[0]
    pick = ok[np.argmax(thresholds[ok])]
    return float(thresholds[pick]), mean


def stability_selection(X: np.ndarray, y: np.ndarray, threshold: float, *, n_resamples: int = 40,
                        block: int | None = None, seed: int = 0,
                        groups: Sequence[str] | None = None) -> np.ndarray:
    """Fraction of block-bootstrap half-samples in which each term is selected by STLSQ.

    Parameters
    ----------
    block : int, optional
        Block length in samples (default ``n // 20``): the half-samples are unions of contiguous
        blocks so that correlated neighbours stay together.
    groups : sequence of str, optional
        Group label per column (``""`` for none): the columns of one group (the sine and cosine,
        steady and decaying, of one resonance) count as selected when any of them is, so that
        collinear variants of one physical term do not split its stability.
    X : ndarray, shape (n, p)  The library columns.
    y : ndarray, shape (n,)  The residual to explain.
    threshold : float  The sparsity threshold of each STLSQ fit.
    n_resamples : int  Block-bootstrap resamples.
    seed : int  Seed of the resampling.

    Returns
    -------
    ndarray, shape (p,)
        Per column, the fraction of resamples that select it.
    """
    n, p = X.shape
    block = max(1, block or n // 20)
    starts = np.arange(0, n, block)
    Gb, bb, _, nb = _chunk_grams(X, y, [np.arange(s, min(n, s + block)) for s in starts])
    rng = np.random.default_rng(seed)
    hits = np.zeros(p)
    labels = list(groups) if groups is not None else [""] * p
    members = {g: [i for i, lab in enumerate(labels) if lab == g] for g in {g for g in labels if g}}
    for _ in range(n_resamples):
        chosen = rng.choice(len(starts), size=max(1, len(starts) // 2), replace=False)
        sel = stlsq_gram(Gb[chosen].sum(axis=0), bb[chosen].sum(axis=0), int(nb[chosen].sum()), threshold) != 0
        for idx in members.values():
            if sel[idx].any():
                sel[idx] = True
        hits += sel
    return hits / n_resamples


def _merge_identical(X: np.ndarray, scale: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Columns (unit rms) the data cannot tell apart (v and |v| while v > 0): the first (simplest) one stays."""
    gram = np.abs(X.T @ X) / X.shape[0]
    dup = np.zeros(len(names), bool)
    for j in range(1, len(names)):
        dup[j] = bool(np.any(gram[j, :j][~dup[:j]] > 1.0 - 1e-6))
    return X[:, ~dup], scale[~dup], [k for k, d in zip(names, dup) if not d]


def discover_terms(residual: np.ndarray, columns: Mapping[str, np.ndarray], terms: Mapping[str, Term], *,
                   stability_min: float = 0.7, min_explained: float = 0.02, folds: int = 5,
                   n_resamples: int = 40, seed: int = 0, max_terms: int = 3,
                   fitted: np.ndarray | None = None) -> DiscoveryResult:
    """Sparse regression of a residual on a library; the selected, stable terms, best first.

    Parameters
    ----------
    residual : ndarray, shape (n,)
        Measured minus predicted, in the measured unit (or noise-weighted), NaN allowed (dropped).
    columns : mapping of str to ndarray, shape (n,)
        Library columns aligned with ``residual`` (same unit convention: the change of the measured
        quantity per unit coefficient).
    terms : mapping of str to Term
        The meaning of each column.
    stability_min : float  Minimum selection frequency to keep a term.
    min_explained : float  Minimum fraction of the residual's mean square a kept term must explain on its own.
    max_terms : int  At most this many terms are reported.
    fitted : ndarray, shape (n, k), optional
        Jacobian of the residual with respect to the parameters the model already fits (the
        baseline's, aligned with ``residual``). Every library column is projected onto their
        orthogonal complement first: what a term adds beyond what the fitted parameters (C_B, C_V, a
        bias, a time offset...) would absorb when it is refitted with them (the score-test view of
        the regression). Columns that the fitted parameters absorb entirely are dropped.
    folds : int  Contiguous blocks of the cross-validation that chooses the threshold.
    n_resamples : int  Block-bootstrap resamples of the stability selection.
    seed : int  Seed of the resampling (the result is deterministic from it).

    Returns
    -------
    DiscoveryResult
    """
    names = [k for k in columns if k in terms]
    if not names:
        raise FitError("discovery: the term library is empty")
    y = np.asarray(residual, float)
    X = np.column_stack([np.asarray(columns[k], float) for k in names])
    ok = np.isfinite(y) & np.all(np.isfinite(X), axis=1)
    y, X = y[ok], X[ok]
    if y.size < 10:
        raise FitError(f"discovery: only {y.size} usable residual samples, expected at least 10")
    raw_scale = np.sqrt(np.mean(X ** 2, axis=0))
    if fitted is not None and np.size(fitted):
        J = np.asarray(fitted, float)[ok]
        J = J[:, np.linalg.norm(J, axis=0) > 0]
        if J.size:  # orthonormal basis of the fitted directions (rank-revealing: SVD)
            U, S, _ = np.linalg.svd(J / np.linalg.norm(J, axis=0), full_matrices=False)
            U = U[:, S > 1e-8 * S[0]]
            X = X - U @ (U.T @ X)
    scale = np.sqrt(np.mean(X ** 2, axis=0))
    usable = scale > 1e-6 * np.maximum(raw_scale, 1e-300)
    X = X[:, usable] / scale[usable]
    names = [k for k, u in zip(names, usable) if u]
    scale = scale[usable]
    X, scale, names = _merge_identical(X, scale, names)
    y_rms = float(np.sqrt(np.mean(y ** 2)))
    res = DiscoveryResult(rmse_before=y_rms, library=list(names))
    if y_rms == 0.0 or not names:
        res.rmse_after = y_rms
        return res
    # thresholds relative to the residual's rms: a term must carry at least ~1 % of it
    thresholds = y_rms * np.geomspace(0.01, 1.0, 15)
    # the CV minimum (not the one-standard-error rule, which empties the model of any term carrying
    # less than ~a third of a noisy residual): stability selection is what controls false terms
    thr, _ = choose_threshold(X, y, thresholds, folds=folds, one_se=False)
    freq = stability_selection(X, y, thr, n_resamples=n_resamples, seed=seed,
                               groups=[terms[k].group for k in names])
    keep = [i for i in range(len(names)) if freq[i] >= stability_min]
    if not keep:
        res.threshold, res.rmse_after = thr, y_rms
        return res
    # order the kept terms greedily (forward selection): first the one that explains most alone, then
    # the one that adds most, ...; collinear library terms then do not split the credit between them
    total = float(np.mean(y ** 2))
    order_k: list[int] = []
    contrib: dict[int, float] = {}
    remaining = list(range(len(keep)))
    resid_ms = total
    while remaining:
        best_j, best_ms = None, resid_ms
        for j in remaining:
            cols_j = [keep[i] for i in order_k + [j]]
            c, *_ = np.linalg.lstsq(X[:, cols_j], y, rcond=None)
            ms = float(np.mean((y - X[:, cols_j] @ c) ** 2))
            if best_j is None or ms < best_ms:
                best_j, best_ms = j, ms
        contrib[best_j] = (resid_ms - best_ms) / total
        resid_ms = best_ms
        order_k.append(best_j)
        remaining.remove(best_j)
    # the reported terms: those that add at least min_explained, refitted jointly
    final = [j for j in order_k if contrib[j] >= min_explained][:max_terms]
    res.threshold = thr
    if not final:
        res.rmse_after = y_rms
        return res
    Xk = X[:, [keep[j] for j in final]]
    ck_f, *_ = np.linalg.lstsq(Xk, y, rcond=None)
    res.rmse_after = float(np.sqrt(np.mean((y - Xk @ ck_f) ** 2)))
    ck = {j: float(c) for j, c in zip(final, ck_f)}
    seen_groups: set[str] = set()
    for n_in, j in enumerate(final, start=1):
        i = keep[j]
        info = terms[names[i]]
        if info.group and info.group in seen_groups:
            continue
        if info.group:
            seen_groups.add(info.group)
        # the term's rmse: the residual left by the terms up to and including it (forward order)
        Xi = Xk[:, :n_in]
        ci, *_ = np.linalg.lstsq(Xi, y, rcond=None)
        res.terms.append(Discovered(
            term=info.name, depends_on=info.depends_on, words=info.words,
            coefficient=float(ck[j] / scale[i]), unit=info.unit, stability=float(freq[i]),
            rmse=float(np.sqrt(np.mean((y - Xi @ ci) ** 2))), explained=float(contrib[j]),
        ))
        if len(res.terms) >= max_terms:
            break
    res.alternatives = _alternatives(X, y, names, terms, scale, res.terms[0], {t.term for t in res.terms})
    return res


def _alternatives(X: np.ndarray, y: np.ndarray, names: Sequence[str], terms: Mapping[str, Term],
                  scale: np.ndarray, top: Discovered, taken: set[str], *,
                  ratio: float = 0.8, n_max: int = 3) -> list[Discovered]:
    """Library terms that alone explain at least ``ratio`` of what the first term explains alone."""
    total = float(np.dot(y, y))
    alone = {}
    for i, k in enumerate(names):
        c = X[:, i]
        cc = float(np.dot(c, c))
        if cc > 0:
            alone[k] = (float(np.dot(c, y)) ** 2 / cc / total, float(np.dot(c, y)) / cc / scale[i])
    top_key = next((k for k in names if terms[k].name == top.term), None)
    if top_key is None or top_key not in alone:
        return []
    out = []
    for k, (r2, coef) in sorted(alone.items(), key=lambda kv: -kv[1][0]):
        info = terms[k]
        if k == top_key or info.name in taken or (info.group and info.group == terms[top_key].group):
            continue
        if r2 < ratio * alone[top_key][0] or len(out) >= n_max:
            break
        out.append(Discovered(term=info.name, depends_on=info.depends_on, words=info.words, coefficient=coef,
                              unit=info.unit, stability=float("nan"),
                              rmse=float(np.sqrt(max(total * (1.0 - r2), 0.0) / len(y))), explained=r2))
    return out


# ------------------------------------------------------------------------------------ libraries
def spectral_peaks(t_s: np.ndarray, y: np.ndarray, *, n_peaks: int = 2, f_min_hz: float = 2.0,
                   prominence: float = 6.0) -> list[float]:
    """Frequencies [Hz] of the strongest narrow peaks of a residual's periodogram.

    A peak counts when its power exceeds ``prominence`` times the median power of the spectrum
    (a white residual has an exponential periodogram, so 6x the median is exceeded by chance in
    ~1.6 % of bins; the strongest bins of a resonance are orders of magnitude above).
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < 32:
        return []
    dt = median_step(t)
    if not dt > 0:
        return []
    n = t.size
    win = np.hanning(n)
    spec = np.abs(np.fft.rfft((y - y.mean()) * win)) ** 2
    freqs = np.fft.rfftfreq(n, dt)
    band = freqs >= f_min_hz
    if band.sum() < 8:
        return []
    med = float(np.median(spec[band]))
    out: list[float] = []
    s = spec.copy()
    s[~band] = 0.0
    for _ in range(n_peaks):
        i = int(np.argmax(s))
        if s[i] <= prominence * med:
            break
        # parabolic interpolation of the peak on log power
        if 0 < i < len(s) - 1 and s[i - 1] > 0 and s[i + 1] > 0:
            a, b, c = np.log(s[i - 1]), np.log(s[i]), np.log(s[i + 1])
            den = a - 2 * b + c
            shift = 0.5 * (a - c) / den if den != 0 else 0.0
        else:
            shift = 0.0
        out.append(float(freqs[i] + shift * (freqs[1] - freqs[0])))
        lo, hi = max(0, i - 4), min(len(s), i + 5)
        s[lo:hi] = 0.0
    return out


@dataclass(frozen=True)
class _Spec:
    depends_on: str
    words: str


_RESONANCE = _Spec("resonance", "a resonance at {f:.1f} Hz (structure or mount)")


def signal_library(kind: str, t_s: np.ndarray, signals: Mapping[str, np.ndarray], *,
                   residual: np.ndarray | None = None, n_peaks: int = 2,
                   keys: Sequence[str] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Term]]:
    """Library columns for direct discovery on a force-like measured channel (the declared basis).

    Parameters
    ----------
    kind : str
        A kind whose :class:`~suwave_analysis.kinds.registry.TrialKind` declares a ``library``
        (impact, thrust): its terms and their columns.
    t_s : ndarray
        Times [s] from the trial's reference event (entry, command): the drift terms grow from it.
    signals : mapping
        Model signals at ``t_s``, as the kind's library reads them (impact: ``x`` [m], ``v`` [m/s],
        ``pred``, ``a_dec``; thrust: ``T`` [N]).
    residual : ndarray, optional
        When given, sinusoid pairs at its spectral peaks are added (steady disturbances).
    keys : sequence of str, optional
        Only these columns (a refit needs one).
    n_peaks : int  Spectral peaks of the residual turned into mode terms.

    Returns
    -------
    columns, terms : dict, dict
    """
    t = np.asarray(t_s, float)
    lib = get_kind(kind).library
    if lib is None:
        raise FitError(f"discovery: no direct signal library for model {kind!r}; expected a kind whose measured "
                       "channel is a force (its TrialKind declares a library)")
    cols = lib.columns(t, signals, keys)
    terms = {k: Term(k, lib.terms[k].depends_on, lib.terms[k].words, lib.terms[k].unit) for k in cols}
    if residual is not None:
        for f in spectral_peaks(t, residual, n_peaks=n_peaks):
            g = f"res{f:.1f}"
            words = f"a steady periodic disturbance at {f:.1f} Hz (hum, vibration)"
            cols[f"sin_{g}"] = np.sin(2 * np.pi * f * t)
            cols[f"cos_{g}"] = np.cos(2 * np.pi * f * t)
            terms[f"sin_{g}"] = Term(f"sin(2 pi {f:.1f} Hz t)", f"resonance {f:.1f} Hz", words, "", g)
            terms[f"cos_{g}"] = Term(f"cos(2 pi {f:.1f} Hz t)", f"resonance {f:.1f} Hz", words, "", g)
    return cols, terms


def sensitivity_columns(residual_of: Callable[[float], np.ndarray], steps: Sequence[float]) -> np.ndarray:
    """Column of a sensitivity library: the change of the residual per unit coefficient.

    ``residual_of(c)`` returns the residual (measured minus predicted) with the term's coefficient set
    to ``c``; the column is the central difference ``-(r(+h) - r(-h)) / 2h`` averaged over ``steps``
    (so that a residual equal to ``c * column`` means the term with coefficient ``c`` is missing).
    """
    cols = []
    for h in steps:
        cols.append(-(residual_of(+h) - residual_of(-h)) / (2.0 * h))
    return np.mean(cols, axis=0)
