"""The paper fit procedures by trial kind: what ``validate``'s model gates fit and how they read the result.

A kind with a paper procedure (docs/model.md §1.3 thrust, §3.3 impact) has a module ``fit/<kind>.py`` that
defines ``PROCEDURE``, a :class:`Procedure`; the module's name is the kind's name, as in ``kinds/``. Nothing
else lists the fitted kinds: :func:`fitted_kinds` finds the modules without importing them.

>>> fitted_kinds()
('impact', 'thrust')
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from typing import Any, Callable

from ..kinds.registry import kind_names

__all__ = ["Procedure", "fitted_kinds", "procedure"]


@dataclass(frozen=True)
class Procedure:
    """A kind's paper fit procedure, as the model gates read it.

    Attributes
    ----------
    run : callable
        ``run(trials) -> report`` with ``to_dict()`` (``fit_thrust``, ``fit_impact``).
    per_file : bool
        Its estimates are scoped per file (``"<file>#<k>"``, held to the ``"pooled"`` baseline for a file the
        baseline does not have) rather than once for the campaign (``"campaign"``).
    error : str
        The name of its error record held to the ``fit_error`` limit (per file, or the campaign's).
    limit_key : str
        The ``fit_error`` setting of the rules that limits it.
    message : str
        The finding's text, formatted with ``value`` and ``limit``.
    unit : str
        The error's unit.
    """

    run: Callable[[list[Any]], Any]
    per_file: bool
    error: str
    limit_key: str
    message: str
    unit: str


def fitted_kinds() -> tuple[str, ...]:
    """The registered kinds that have a paper fit procedure (a module ``fit/<kind>.py``)."""
    return tuple(k for k in kind_names() if importlib.util.find_spec(f"{__package__}.{k}") is not None)


def procedure(kind: str) -> Procedure | None:
    """The paper fit procedure of ``kind`` (None when the kind has none)."""
    if kind not in fitted_kinds():
        return None
    proc = getattr(importlib.import_module(f"{__package__}.{kind}"), "PROCEDURE", None)
    return proc if isinstance(proc, Procedure) else None
