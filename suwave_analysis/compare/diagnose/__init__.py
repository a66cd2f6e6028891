"""Diagnosis: which physical effect (or discovered term) a model is missing.

* :func:`diagnose` (``core``): the engine; :class:`DiagnosisReport` and ``CandidateResult`` (``report``): its results.
* ``hypothesis``: one candidate refitted and tested; ``ladder``: nested models ranked; ``catalogue``:
  the candidate effects of a kind; ``discovered``: rungs of discovered terms; ``adapters``: the comparison
  problems the engine works on.

The engine (and the compiled models it refits) is imported on first use: importing this package, or
``suwave_analysis.compare``, is cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:  # pragma: no cover - for type checkers only
    from .core import DiagnosisReport

__all__ = ["DiagnosisReport", "diagnose"]


def diagnose(trials: Sequence[Any], model: str = "takeoff", **options: Any) -> "DiagnosisReport":
    """Diagnose which physical effect ``model`` is missing on ``trials``.

    Parameters
    ----------
    trials : sequence of Trial
        From :func:`suwave_analysis.ingest.campaign.load_trials`.
    model : str
        The trial kind's model (``"takeoff"``, ``"impact"``, ``"thrust"``, ...).
    **options
        ``effects``, ``fit``, ``candidates``, ``thresholds``, ``ladder_depth``, ``workers``: see
        :func:`suwave_analysis.compare.diagnose.core.diagnose` (the engine, imported on this first call).

    Returns
    -------
    DiagnosisReport
    """
    from .core import diagnose as run

    return run(trials, model, **options)


def __getattr__(name: str) -> Any:
    if name == "DiagnosisReport":
        from .core import DiagnosisReport

        return DiagnosisReport
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
