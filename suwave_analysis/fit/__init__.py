"""Fitting: a least-squares engine with trustworthy uncertainty, and the thrust and impact fits.

* :func:`least_squares_fit` / :class:`FitResult` (``fit.engine``): bounded nonlinear least squares over
  named parameters; covariance from the Jacobian (or a Newey–West sandwich for correlated residuals),
  t-intervals, AIC/AICc/BIC; ``FitResult.params`` are the typed
  :class:`~suwave_analysis.models.params.Parameter` s with their estimate (stderr, ci95, at_bound).
* :func:`bootstrap` (``fit.bootstrap``): moving-block residual bootstrap of a time-series fit and a
  trial-level bootstrap of pooled fits.
* ``fit.thrust.fit_thrust`` (docs/model.md §1.3) and ``fit.impact.fit_impact`` (§3.3) are imported on use:
  ``from suwave_analysis.fit.thrust import fit_thrust``.
"""

from __future__ import annotations

from .bootstrap import BootstrapResult, block_bootstrap, bootstrap, trial_bootstrap
from .engine import FitResult, as_parameters, least_squares_fit

__all__ = ["FitResult", "least_squares_fit", "as_parameters", "bootstrap", "block_bootstrap",
           "trial_bootstrap", "BootstrapResult"]
