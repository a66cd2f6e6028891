"""Fitting: a least-squares engine with trustworthy uncertainty, and the thrust and impact fits.

* :func:`least_squares_fit` / :class:`FitResult` (``fit.engine``): bounded nonlinear least squares over
  named parameters; covariance from the Jacobian (or a Newey–West sandwich for correlated residuals),
  t-intervals, AIC/AICc/BIC.
* :func:`bootstrap` (``fit.bootstrap``): moving-block residual bootstrap of a time-series fit and a
  trial-level bootstrap of pooled fits.
* ``fit.thrust.fit_thrust`` (docs/model.md §1.3) and ``fit.impact.fit_impact`` (§3.3) are imported on use:
  ``from suwave_analysis.fit.thrust import fit_thrust``.
"""

from __future__ import annotations

from .bootstrap import BootstrapResult, block_bootstrap, bootstrap, trial_bootstrap
from .engine import FitResult, ParamSpec, least_squares_fit, param_specs

__all__ = ["FitResult", "ParamSpec", "least_squares_fit", "param_specs", "bootstrap", "block_bootstrap",
           "trial_bootstrap", "BootstrapResult"]
