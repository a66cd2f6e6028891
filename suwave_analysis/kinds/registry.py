"""The registry of trial kinds: the one place that knows which kinds exist.

A kind is a module of this package that defines ``KIND``, a :class:`TrialKind`; the module's name is the
kind's name. Nothing else in the package lists kinds: the CLI's choices, the pipeline's step kinds, the
validate rules, the synthetic campaigns and the report all ask :func:`kind_names` or :func:`get_kind`.
Adding a kind (a righting trial, a flight segment) is adding one module here plus its model
(docs/kinds.md, "Adding a kind").

>>> kind_names()
('impact', 'righting', 'takeoff', 'thrust')
>>> get_kind("impact").model.kind
'impact'
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable, Mapping, Sequence

from ..errors import UnknownKindError

__all__ = ["DataLayout", "TrialKind", "kind_names", "report_order", "get_kind", "kind_of", "make_model",
           "declared"]

#: modules of this package that are infrastructure, not kinds
_INFRASTRUCTURE = frozenset({"base", "basis", "registry", "trials", "config", "clocks"})


@dataclass(frozen=True)
class DataLayout:
    """How a kind's recording is laid out: what ``validate``'s data checks read of it (docs/validate.md).

    Attributes
    ----------
    tables : callable
        ``tables(recording) -> [Table, ...]``: the tables a trial is analysed from.
    required : callable
        ``required(table, numeric_columns) -> [column, ...]``: the columns of an analysed table that must hold
        finite numbers (the ``schema`` check); empty when the table is not checked.
    gaps_by_design : bool
        The data are marker tracks: occlusions are gaps by design (NaN allowed), and markers seen before the
        command must be seen steadily then (the ``gaps`` check's ``min_visible_before_command``).
    rows_are_lines : bool
        One table row per line of the file, so findings name the line of a row.
    settings : callable, optional
        ``settings(trial, config, tables) -> problem or None``: what a complete sidecar needs beyond the
        schema (the ``sidecar`` check); ``trial`` is None when the trial could not be built.
    """

    tables: Callable[[Any], list[Any]]
    required: Callable[[Any, Mapping[str, Any]], list[str]]
    gaps_by_design: bool = False
    rows_are_lines: bool = False
    settings: Callable[[Any, Mapping[str, Any], list[Any]], str | None] | None = None


@dataclass(frozen=True)
class TrialKind:
    """What is decided once for one kind of trial.

    Attributes
    ----------
    name : str
        The kind (``"impact"``); the module's name, the sidecar's ``kind`` value, the CLI's ``--model``.
    model : type
        The model class (its ``kind`` class attribute is ``name``); called with keyword arguments.
    measurements : callable
        ``measurements(trial, model, options) -> [Measurement, ...]``: the trial seen through its sensor
        (one per trial, or per drop table).
    config_params : mapping
        Sidecar key -> (model parameter, conversion to SI): ``{"phi_deg": ("phi", math.radians)}``.
    fitted : tuple of str
        Model parameters fitted by default (``suwave compare``/``diagnose`` without ``--fit``).
    results : tuple of str
        Names of the kind's fit results (the JSON keys users script against: ``T_ss_N``, ``C_B``, ...).
    measures_force : bool
        The measured channel is itself a force or an acceleration (thrust, impact), so a missing force
        shows in it directly; otherwise (marker positions) only through the motion it changes.
    analytic : bool
        The base model is closed-form (no integration): every candidate effect is cheap to refit.
    order : int
        Place in reports (sections, tables, the steps of ``results.json``): lower first.
    library : DirectLibrary, optional
        For a kind that ``measures_force``: the candidate terms of direct discovery (``compare.discover``).
    data : DataLayout, optional
        How its recordings are laid out, for ``validate``'s kind-specific data checks (``range``, ``schema``
        apply to the kinds that declare it).
    pooled_trials_key : str, optional
        The key of a pooled fit result that holds the per-trial results (thrust: ``"logs"``), which the
        results catalogue and the report's summary leave out (the per-trial steps have them).
    sweep : tuple, optional
        ``(parameter, low, high)`` in SI: the parameter whose acceptable range the diagnosis report draws
        (the takeoff's qC, docs/model.md Figs. 8-9).
    colour : str
        Its colour in figures of several kinds (a matplotlib colour).
    doc : str
        One line: what a trial of this kind is.
    """

    name: str
    model: type
    measurements: Callable[..., list[Any]]
    config_params: Mapping[str, tuple[str, Callable[[float], float]]] = field(default_factory=dict)
    fitted: tuple[str, ...] = ()
    results: tuple[str, ...] = ()
    measures_force: bool = False
    analytic: bool = False
    order: int = 100
    library: Any = None
    data: DataLayout | None = None
    pooled_trials_key: str | None = None
    sweep: tuple[str, float, float] | None = None
    colour: str = "tab:gray"
    doc: str = ""

    def __post_init__(self) -> None:
        declared = getattr(self.model, "kind", None)
        if declared != self.name:
            raise UnknownKindError(declared, (self.name,), where=f"kind {self.name!r}: model {self.model.__name__}")


@lru_cache(maxsize=1)
def kind_names() -> tuple[str, ...]:
    """The registered kinds, sorted (found without importing them)."""
    names = [m.name for m in pkgutil.iter_modules(_package_path())
             if not m.name.startswith("_") and m.name not in _INFRASTRUCTURE and not m.ispkg]
    return tuple(sorted(names))


def report_order() -> tuple[str, ...]:
    """The registered kinds in their report order (:attr:`TrialKind.order`, then name)."""
    return tuple(sorted(kind_names(), key=lambda k: (get_kind(k).order, k)))


def declared(attribute: str) -> tuple[str, ...]:
    """The registered kinds that declare ``attribute`` (a :class:`TrialKind` field that is not None/False).

    >>> declared("library")
    ('impact', 'thrust')
    """
    return tuple(k for k in kind_names() if getattr(get_kind(k), attribute))


def _package_path() -> list[str]:
    return list(importlib.import_module(__package__).__path__)


def get_kind(name: Any, where: str | None = None) -> TrialKind:
    """The :class:`TrialKind` called ``name``; :class:`~suwave_analysis.errors.UnknownKindError` otherwise."""
    if not isinstance(name, str) or name not in kind_names():
        raise UnknownKindError(name, kind_names(), where)
    kind = getattr(importlib.import_module(f"{__package__}.{name}"), "KIND", None)
    if not isinstance(kind, TrialKind) or kind.name != name:
        raise UnknownKindError(name, kind_names(), where=f"module kinds.{name} defines no KIND for it")
    return kind


def kind_of(model: Any) -> TrialKind:
    """The kind a model object declares (its ``kind`` attribute); never guessed from its class name."""
    return get_kind(getattr(model, "kind", None), where=f"model {type(model).__name__}")


def make_model(model: Any, effects: Sequence[Any] = (), **kwargs: Any) -> Any:
    """The one model factory: a kind name or a model object, plus effects.

    Parameters
    ----------
    model : str or Model
        A registered kind (``"takeoff"``) or a model object (kept; its kind is checked).
    effects : sequence
        Catalogue names, ``"file.py:Class"`` specs or Effect objects, added in order.
    **kwargs
        Passed to the model class when ``model`` is a name (``geometry="cone"`` for impact).

    Returns
    -------
    Model
        The kind's model (or the given one) with the effects added.
    """
    if isinstance(model, str):
        base = get_kind(model).model(**kwargs)
    elif hasattr(model, "params") and hasattr(model, "simulate"):
        kind_of(model)
        base = model
    else:
        raise UnknownKindError(model, kind_names(), where="make_model: not a kind name or a model object")
    if not effects:
        return base
    from ..models.effects import load_effect

    out = base
    for spec in effects:
        out = out + (load_effect(spec, base.kind) if isinstance(spec, str) else spec)
    return out
