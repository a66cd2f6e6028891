"""Diagnosis: which physical effect (or discovered term) a model is missing.

* :func:`diagnose` / :class:`DiagnosisReport` (``core``): the engine and its report.
* ``hypothesis``: one candidate refitted and tested; ``ladder``: nested models ranked; ``catalogue``:
  the candidate effects of a kind; ``discovered``: rungs of discovered terms; ``adapters``: the comparison
  problems the engine works on.
"""

from __future__ import annotations

from .core import DiagnosisReport, diagnose

__all__ = ["DiagnosisReport", "diagnose"]
