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


# Imported eagerly: the submodule ``compare.diagnose`` has the function's name, and whoever imports the
# submodule first would otherwise leave the package attribute bound to the module, not the function.
from .diagnose import DiagnosisReport, diagnose  # noqa: E402
