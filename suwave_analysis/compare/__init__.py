"""Compare models with measurements, find where they fail, and diagnose what they miss.

* :class:`ComparisonProblem` (``compare.problem``): trials + a model (+ effects) as one noise-weighted
  least-squares problem with per-trial nuisance parameters; ``residual``, ``fit``, ``predict``,
  ``signals``.
* :func:`compare` (``compare.report``): the ``suwave compare`` report (per trial and channel RMSE, fit %,
  event errors, noise floor, nuisance estimates, findings per phase and window, residual tests).
* ``compare.metrics``, ``compare.locate``, ``compare.residuals``: the pieces.
* ``compare.diagnose`` (engine, hypotheses, ladder, catalogue) and ``compare.discover`` (sparse regression of
  the residual): the sub-packages.
* :func:`diagnose` (``compare.diagnose``): which physical effect the model is missing.

Heavy parts are imported on first use.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ComparisonProblem", "ComparisonReport", "compare", "diagnose", "DiagnosisReport"]

_LAZY = {
    "DiagnosisReport": ("diagnose.core", "DiagnosisReport"),
    "ComparisonProblem": ("problem", "ComparisonProblem"),
    "ComparisonReport": ("report", "ComparisonReport"),
    "compare": ("report", "compare"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        mod, attr = _LAZY[name]
        value = getattr(importlib.import_module(f"{__name__}.{mod}"), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# The sub-package ``compare.diagnose`` has the function's name: whoever imports the sub-package first would
# leave the package attribute bound to the module, not the function. So the (light) sub-package is imported
# here, and its function binds the name; the engine behind it is imported on first use.
from .diagnose import diagnose  # noqa: E402
