"""The model base: parameters + effects composed with ``+``, and the simulation-result base.

A model is a base physics (``kind`` = ``"takeoff"``, ``"impact"`` or ``"thrust"``) plus an ordered
tuple of :class:`~suwave_analysis.models.effects.base.Effect` s. ``model + effect`` returns a *new*
model; the parameters of the effects are namespaced (``"wing_aero.A_W"``) and a clash raises
:class:`~suwave_analysis.errors.ParameterError`. Models are immutable and hold no state between
simulations, so one model object may be shared by threads and processes.
"""

from __future__ import annotations

import copy
import math
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np
import pandas as pd

from ..errors import ModelError, ParameterError
from .params import Parameters

__all__ = ["Model", "SimulationResult", "ParamsLike"]

ParamsLike = "Parameters | Mapping[str, float] | None"


class Model:
    """Base of every model: a base parameter set, effects, and value resolution.

    Subclasses define :attr:`kind`, :meth:`base_params` and ``simulate``.
    """

    kind: ClassVar[str] = ""

    def __init__(self, effects: Sequence[Any] = ()) -> None:
        self._effects: tuple = ()
        for eff in effects:
            self._effects = self._with(eff)._effects

    # ------------------------------------------------------------------ composition
    @property
    def effects(self) -> tuple:
        """The effects, in the order they were added."""
        return self._effects

    def base_params(self) -> Parameters:  # pragma: no cover - abstract
        """The base model's parameters (docs/model.md), before effects; defined by each model."""
        raise NotImplementedError

    def params(self) -> Parameters:
        """Base parameters followed by each effect's namespaced parameters (a fresh copy)."""
        out = self.base_params()
        for eff in self._effects:
            out = out.merged(eff.params())
        return out

    def _with(self, effect: Any) -> "Model":
        from .effects.base import Effect

        if isinstance(effect, type) and issubclass(effect, Effect):
            effect = effect()
        if not isinstance(effect, Effect):
            raise ModelError(f"cannot add {type(effect).__name__} to a {self.kind} model; expected an Effect")
        from .effects.base import applies

        if not applies(effect, self.kind):
            raise ModelError(f"effect {effect.name!r} applies to {', '.join(effect.kinds) or 'no'} models, "
                             f"not to a {self.kind} model")
        if any(e.name == effect.name for e in self._effects):
            raise ParameterError(f"effect {effect.name!r} is already in the model: its parameters "
                                 f"'{effect.name}.*' would clash", name=effect.name)
        new = copy.copy(self)
        new._effects = self._effects + (effect,)
        new.params()  # raises ParameterError on any name clash
        return new

    def __add__(self, other: Any) -> "Model":
        if isinstance(other, Model):
            if other.kind != self.kind:
                raise ModelError(f"cannot add a {other.kind} model to a {self.kind} model")
            out = self
            for eff in other.effects:
                out = out._with(eff)
            return out
        if isinstance(other, (list, tuple)):
            out = self
            for eff in other:
                out = out._with(eff)
            return out
        return self._with(other)

    # ------------------------------------------------------------------ fast-path plumbing
    def _jit_effects(self) -> list:
        """Effects with a compiled ``jit`` hook (not a kernel slot)."""
        return [e for e in self._effects if e.kernel is None and e.jit is not None]

    def _python_effects(self) -> list:
        """Effects whose dynamics hooks are plain Python (they force the reference path)."""
        return [e for e in self._effects if e.kernel is None and e.jit is None and e.has_dynamics()]

    def fast_path_possible(self) -> bool:
        """True when every effect runs compiled (kernel slots, jit hooks, parameter/sensor effects)."""
        from ._kernels import MAX_JIT

        return not self._python_effects() and len(self._jit_effects()) <= MAX_JIT

    def _jit_args(self, values: Mapping[str, float]) -> tuple:
        """(hooks tuple or None, parameter rows, count) for the compiled integrator."""
        jits = self._jit_effects()
        fns = tuple(type(e).compiled() for e in jits) if jits else None
        width = max([1] + [len(e.PARAMS) for e in jits])
        eP = np.zeros((max(1, len(jits)), width))
        for k, e in enumerate(jits):
            eP[k, : len(e.PARAMS)] = e.vector(values)
        return fns, eP, len(jits)

    def _jit_python(self, values: Mapping[str, float]) -> list:
        """[(plain-Python hook, its parameter vector)] for the reference path."""
        return [(type(e).jit_python(), e.vector(values)) for e in self._jit_effects()]

    def _choose(self, method: str) -> str:
        if method == "auto":
            return "fast" if self.fast_path_possible() else "reference"
        if method == "fast" and not self.fast_path_possible():
            names = [e.name for e in self._python_effects()] or [e.name for e in self._jit_effects()]
            raise ModelError(f"effects {names} cannot run on the fast path (Python dynamics hooks, or more "
                             f"compiled hooks than the kernel takes); use method='reference'")
        if method not in ("fast", "reference"):
            raise ModelError(f"method {method!r}: expected 'auto', 'fast' or 'reference'")
        return method

    def effect_names(self) -> list[str]:
        """Names of the effects added to this model, in order."""
        return [e.name for e in self._effects]

    def __repr__(self) -> str:
        extra = " + ".join(self.effect_names())
        return f"{type(self).__name__}()" + (f" + {extra}" if extra else "")

    # ------------------------------------------------------------------ values
    def resolve(self, params: Any = None) -> dict[str, float]:
        """All parameter values (SI) for one simulation.

        Parameters
        ----------
        params : Parameters or mapping or None
            A full :class:`Parameters` set, or a mapping of overrides by name (others keep their
            defaults), or None for the defaults. Unknown names and out-of-bounds values raise
            :class:`ParameterError`.

        Returns
        -------
        dict
            ``{name: value}`` after every effect's :meth:`~Effect.adjust` hook.
        """
        base = self.params()
        if params is None:
            values = base.valuesdict()
        elif isinstance(params, Parameters):
            unknown = [n for n in params if n not in base]
            if unknown:
                raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} for {self!r}", names=unknown)
            values = base.valuesdict()
            values.update(params.valuesdict())
        elif isinstance(params, Mapping):
            values = base.valuesdict_with(dict(params))  # Quantity values: dimension checked
        else:
            raise ParameterError(f"params must be Parameters, a mapping or None, found {type(params).__name__}")
        for name, val in values.items():
            if not math.isfinite(val):
                raise ParameterError(f"parameter {name!r}: found {val}, expected a finite number", name=name)
        for eff in self._effects:
            values = eff.adjust(dict(values))
        return values


class SimulationResult:
    """Base of the labelled simulation results.

    Subclasses keep their signals as attributes and list them in :attr:`_signals` (attribute name ->
    column name with unit); :meth:`to_pandas` returns them as a DataFrame indexed by ``t_s``.
    """

    _signals: ClassVar[dict[str, str]] = {}
    t_s: np.ndarray

    def columns(self) -> dict[str, np.ndarray]:
        """``{column name: array}`` of every time signal."""
        return {col: np.asarray(getattr(self, attr)) for attr, col in self._signals.items()}

    def to_pandas(self) -> pd.DataFrame:
        """Time signals as a DataFrame indexed by ``t_s`` [s]; column names carry their unit."""
        df = pd.DataFrame(self.columns(), index=pd.Index(np.asarray(self.t_s), name="t_s"))
        return df

    def summary(self) -> dict[str, Any]:  # pragma: no cover - overridden
        """The scalar outcomes of the run (SI), as the CLI prints them; defined by each result."""
        return {}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the :meth:`summary`."""
        return self.summary()
