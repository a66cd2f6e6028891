"""The effect API: a physical (or sensor) effect that a model lacks, composed with ``model + effect``.

An effect owns parameters, namespaced ``"<effect>.<name>"``, and implements any of these hooks
(each receives ``p``, the effect's own values by *short* name, e.g. ``p["A_W"]``):

``adjust(values) -> values``
    Change the model's parameter values before a simulation (``dead_time``: t0 -> t0 + Δt).
``forces(state, p)``
    Generalised forces. Takeoff: a length-4 (or 5, with slosh) vector on (x, y, qW, qB[, s]);
    ``state`` is a :class:`~suwave_analysis.models.takeoff.TakeoffState` with positions, velocities
    and the helpers ``point_force`` and ``point_mass``. Impact: a force [N] along the dive axis
    (positive into the water); ``state`` has ``t, x, v, params``.
``mass(state, p)``
    Extra mass-matrix terms: takeoff a 4x4 (or 5x5) matrix, impact an extra mass [kg].
``bias(state, p)``
    Takeoff only: extra velocity-dependent inertial terms moved to the right side (use with ``mass``).
``measure(result, p) -> result``
    A SENSOR effect: transform what is measured (bias, low-pass, marker offset, time offset). It
    returns a new result object (use ``result.replace(...)``) and never changes the dynamics.

``jit`` (a class attribute: a plain function, compiled with numba on first use)
    The fast-path form of ``forces``/``mass``: ``jit(t, z, aux, p, P, latched, Q, M)`` adds generalised
    forces to ``Q`` (5) and mass-matrix terms to ``M`` (5x5) in place. ``z`` is the state, ``aux`` the
    kernel's derived signals, ``p`` the model's parameter vector, ``P`` this effect's values in
    ``PARAMS`` order (see :data:`~suwave_analysis.models._kernels.EFFECT_SIG`). Write it with scalar
    math only (numba nopython). The reference path calls the same function uncompiled.

Effects that the compiled kernels implement set :attr:`Effect.kernel` (a slot name), effects with a
``jit`` hook are compiled on first use (cached on disk); both run on the fast path. Any other effect
with a Python dynamics hook runs on the reference (scipy) path, which gives the same answer more
slowly.

Registering a built-in is one line: ``@register_effect("takeoff")`` above the class. Users load
their own with :func:`load_effect` (``"path/to/file.py:ClassName"``, a catalogue name, a
``module:Class`` import path, or an entry point of the group ``suwave_analysis.effects``).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping

from ...errors import ModelError, ParameterError
from ..params import Parameter, Parameters

__all__ = ["Effect", "register_effect", "catalogue", "load_effect", "load_builtins", "applies", "ENTRY_POINT_GROUP",
           "BUILTIN_MODULES", "EXTENDS"]

ENTRY_POINT_GROUP = "suwave_analysis.effects"

#: model kind -> {effect name: class}
_REGISTRY: dict[str, dict[str, type["Effect"]]] = {"takeoff": {}, "impact": {}, "thrust": {}, "righting": {}}
#: a model kind whose model extends another's: the righting model is the takeoff model plus wing forces
#: (docs/model.md §8.1), so every takeoff effect applies to it as well
EXTENDS: dict[str, str] = {"righting": "takeoff"}


def applies(effect: Any, model_kind: str) -> bool:
    """True when an effect (class or instance) applies to a model of ``model_kind``."""
    kinds = getattr(effect, "kinds", ())
    return model_kind in kinds or EXTENDS.get(model_kind) in kinds


class Effect:
    """Base class of every effect.

    Class attributes
    ----------------
    name : str
        Namespace of the parameters and the catalogue name (``"wing_aero"``).
    kinds : tuple of str
        Model kinds it applies to.
    sensor : bool
        True for measurement effects (only :meth:`measure`).
    PARAMS : tuple of Parameter
        The parameters with *short* names; :meth:`params` namespaces them.
    kernel : str or None
        Slot of a built-in effect in the compiled kernel (fast path), None otherwise.
    equation : str
        The equation, one line, for reports and ``docs``.
    """

    name: ClassVar[str] = ""
    kinds: ClassVar[tuple[str, ...]] = ()
    sensor: ClassVar[bool] = False
    PARAMS: ClassVar[tuple[Parameter, ...]] = ()
    kernel: ClassVar[str | None] = None
    jit: ClassVar[Callable[..., None] | None] = None
    equation: ClassVar[str] = ""

    def __init__(self, **values: float) -> None:
        if not self.name or not self.name.isidentifier():
            raise ModelError(f"{type(self).__name__}: an effect needs a name that is an identifier, "
                             f"found {self.name!r}")
        self._defaults = {p.name: p for p in self.PARAMS}
        unknown = [k for k in values if k not in self._defaults]
        if unknown:
            raise ParameterError(f"effect {self.name!r} has no parameter(s) {', '.join(unknown)}; "
                                 f"known: {', '.join(self._defaults)}")
        for k, v in values.items():
            self._defaults[k] = self._defaults[k].with_value(v)

    # ------------------------------------------------------------------ parameters
    def params(self) -> Parameters:
        """The effect's parameters, namespaced ``"<name>.<short>"``."""
        out = Parameters()
        for p in self._defaults.values():
            out.add(Parameter(f"{self.name}.{p.name}", p.value, p.unit, p.lower, p.upper, p.vary,
                              p.doc, p.source or "effect"))
        return out

    def local(self, values: Mapping[str, float]) -> dict[str, float]:
        """This effect's values by short name, taken from a model's full value mapping."""
        prefix = self.name + "."
        return {k[len(prefix):]: v for k, v in values.items() if k.startswith(prefix)}

    # ------------------------------------------------------------------ hooks (defaults: no effect)
    def adjust(self, values: dict[str, float]) -> dict[str, float]:
        """Return the model's parameter values to simulate with (default: unchanged)."""
        return values

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        """Generalised forces (see the module docstring); None for none."""
        return None

    def mass(self, state: Any, p: Mapping[str, float]) -> Any:
        """Extra mass-matrix terms; None for none."""
        return None

    def bias(self, state: Any, p: Mapping[str, float]) -> Any:
        """Extra velocity-dependent terms on the right-hand side (takeoff); None for none."""
        return None

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        """Transform a simulation result into what a sensor reads (default: unchanged)."""
        return result

    def vector(self, values: Mapping[str, float]):
        """This effect's values (from a model's full mapping) in ``PARAMS`` order, as a float array."""
        import numpy as np

        return np.array([values[f"{self.name}.{p.name}"] for p in self.PARAMS], dtype=float)

    # ------------------------------------------------------------------ introspection
    @classmethod
    def has_dynamics(cls) -> bool:
        """True when the effect changes the equations of motion through a Python hook (not ``jit``)."""
        return any(getattr(cls, h) is not getattr(Effect, h) for h in ("forces", "mass", "bias"))

    @classmethod
    def compiled(cls) -> Any:
        """The numba-compiled ``jit`` hook (compiled once per class, cached on disk when possible)."""
        fn = cls.__dict__.get("_compiled_jit")
        if fn is None:
            if cls.jit is None:
                raise ModelError(f"effect {cls.name!r} has no jit hook")
            from numba import njit

            from .._kernels import EFFECT_SIG

            py = cls.__dict__.get("jit", cls.jit)
            py = getattr(py, "__func__", py)
            try:
                fn = njit(EFFECT_SIG, cache=True)(py)
            except Exception:
                try:  # e.g. a hook defined where numba cannot cache: compile without the disk cache
                    fn = njit(EFFECT_SIG, cache=False)(py)
                except Exception as exc:
                    raise ModelError(f"effect {cls.name!r}: its jit hook does not compile with numba "
                                     f"({type(exc).__name__}: {str(exc).splitlines()[0]})") from exc
            cls._compiled_jit = fn
        return fn

    @classmethod
    def jit_python(cls) -> Callable[..., None]:
        """The ``jit`` hook as plain Python (what the reference path calls)."""
        py = cls.jit
        return getattr(py, "__func__", py)

    @classmethod
    def describe(cls) -> dict[str, Any]:
        """Name, kinds, doc line, equation and parameters, for catalogues and reports."""
        doc = (cls.__doc__ or "").strip().splitlines()
        return {"name": cls.name, "kinds": list(cls.kinds), "sensor": cls.sensor,
                "doc": doc[0] if doc else "", "equation": cls.equation,
                "compiled": cls.kernel is not None or cls.jit is not None,
                "params": {f"{cls.name}.{p.name}": p.to_dict() for p in cls.PARAMS}}

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other._defaults == self._defaults  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self), self.name))


def register_effect(*kinds: str) -> Callable[[type[Effect]], type[Effect]]:
    """Class decorator: add an effect to :func:`catalogue` for the given model kinds.

    >>> @register_effect("thrust")      # doctest: +SKIP
    ... class MyLag(Effect): ...
    """
    for k in kinds:
        if k not in _REGISTRY:
            raise ModelError(f"unknown model kind {k!r}; expected one of {', '.join(_REGISTRY)}")

    def deco(cls: type[Effect]) -> type[Effect]:
        if not cls.name:
            raise ModelError(f"{cls.__name__}: set the class attribute 'name' before registering")
        if not cls.kinds:
            cls.kinds = tuple(kinds)
        for k in kinds:
            prev = _REGISTRY[k].get(cls.name)
            if prev is not None and prev is not cls and prev.__qualname__ != cls.__qualname__:
                raise ModelError(f"effect name {cls.name!r} is registered twice for {k} "
                                 f"({prev.__module__}.{prev.__qualname__} and {cls.__module__}.{cls.__qualname__})")
            _REGISTRY[k][cls.name] = cls
        return cls

    return deco


def _entry_points() -> list[Any]:
    from importlib.metadata import entry_points

    try:
        return list(entry_points(group=ENTRY_POINT_GROUP))
    except Exception:  # pragma: no cover - broken metadata of some installed distribution
        return []


#: modules under ``models/effects/`` imported by :func:`catalogue` (one line per module)
BUILTIN_MODULES: list[str] = [
    "wing_aero",
    "water_inertia",
    "slosh",
    "added_mass",
    "dead_time",
    # catalogue growth (diagnose area): one module per model kind and family
    "thrust_extra",
    "impact_extra",
    "takeoff_extra",
    "wing_skin_friction",  # righting model (docs/model.md §7 item 15)
]

_loaded = False


def load_builtins() -> None:
    """Import the built-in effect modules of :data:`BUILTIN_MODULES` once (each registers its classes)."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    for name in BUILTIN_MODULES:
        importlib.import_module(f"{__package__}.{name}")


def catalogue(model_kind: str, *, plugins: bool = True) -> dict[str, type[Effect]]:
    """The effects available for a model kind: built-in ones, then entry-point plug-ins.

    Parameters
    ----------
    model_kind : {"takeoff", "impact", "thrust", "righting"}
        (``"righting"`` also lists every takeoff effect: the righting model extends the takeoff model)
    plugins : bool
        Also load the entry points of the group ``suwave_analysis.effects`` (those whose class
        applies to ``model_kind``).

    Returns
    -------
    dict of str to type
        Effect classes by name.
    """
    if model_kind not in _REGISTRY:
        raise ModelError(f"unknown model kind {model_kind!r}; expected one of {', '.join(_REGISTRY)}")
    load_builtins()
    out = dict(_REGISTRY[model_kind])
    if model_kind in EXTENDS:
        out = {**_REGISTRY[EXTENDS[model_kind]], **out}
    if plugins:
        for ep in _entry_points():
            if ep.name in out:
                continue
            try:
                cls = ep.load()
            except Exception:
                continue  # a broken plug-in must not hide the built-ins; load_effect reports it
            if isinstance(cls, type) and issubclass(cls, Effect) and applies(cls, model_kind):
                out[ep.name] = cls
    return out


def _from_file(path: Path, cls_name: str, spec: str) -> type[Effect]:
    if not path.is_file():
        raise ModelError(f"--effect {spec}: file {path} not found; expected path/to/file.py:ClassName",
                         spec=spec)
    import hashlib

    # a name stable across processes (numba's on-disk cache of a jit hook refers to its module by name)
    digest = hashlib.sha1(str(path.resolve()).encode()).hexdigest()[:12]
    mod_name = f"suwave_user_effect_{path.stem}_{digest}"
    mspec = importlib.util.spec_from_file_location(mod_name, path)
    if mspec is None or mspec.loader is None:
        raise ModelError(f"--effect {spec}: cannot import {path}", spec=spec)
    module = importlib.util.module_from_spec(mspec)
    sys.modules[mod_name] = module
    try:
        mspec.loader.exec_module(module)
    except Exception as exc:
        sys.modules.pop(mod_name, None)
        raise ModelError(f"--effect {spec}: importing {path} failed: {type(exc).__name__}: {exc}",
                         spec=spec) from exc
    return _check_class(getattr(module, cls_name, None), spec, f"{path} has no class {cls_name!r}")


def _check_class(obj: Any, spec: str, missing: str) -> type[Effect]:
    if obj is None:
        raise ModelError(f"--effect {spec}: {missing}", spec=spec)
    if not (isinstance(obj, type) and issubclass(obj, Effect)):
        raise ModelError(f"--effect {spec}: found {obj!r}, expected a subclass of "
                         "suwave_analysis.models.effects.Effect", spec=spec)
    return obj


def load_effect(spec: str, model_kind: str | None = None) -> type[Effect]:
    """Find an effect class from a specification.

    Parameters
    ----------
    spec : str
        ``"wing_aero"`` (catalogue name), ``"path/to/file.py:ClassName"`` (a user's file, not
        installed), ``"package.module:ClassName"`` (an importable module) or the name of an entry
        point in the group ``suwave_analysis.effects``.
    model_kind : str, optional
        Look names up in this kind's catalogue first.

    Returns
    -------
    type
        The Effect subclass (``model + cls`` instantiates it with its default parameters).
    """
    spec = str(spec).strip()
    left, sep, right = spec.rpartition(":")
    if sep and (left.endswith(".py") or "/" in left or "\\" in left):
        return _from_file(Path(left), right, spec)
    load_builtins()
    kinds = ([model_kind] if model_kind else []) + [k for k in _REGISTRY if k != model_kind]
    for k in kinds:
        if spec in _REGISTRY[k]:
            return _REGISTRY[k][spec]
    for ep in _entry_points():
        if ep.name == spec:
            try:
                obj = ep.load()
            except Exception as exc:
                raise ModelError(f"--effect {spec}: loading entry point {ep.value} failed: "
                                 f"{type(exc).__name__}: {exc}", spec=spec) from exc
            return _check_class(obj, spec, "entry point is empty")
    if sep and left:
        try:
            module = importlib.import_module(left)
        except ImportError as exc:
            raise ModelError(f"--effect {spec}: cannot import module {left!r} ({exc})", spec=spec) from exc
        return _check_class(getattr(module, right, None), spec, f"module {left} has no {right!r}")
    known = sorted({n for k in kinds for n in _REGISTRY[k]})
    raise ModelError(f"--effect {spec}: unknown effect; expected one of {', '.join(known)}, "
                     "a path/to/file.py:ClassName, a module:Class or an entry point", spec=spec)
