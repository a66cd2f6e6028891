"""Candidates of a diagnosis: the catalogue effects of a model kind, as testable hypotheses.

A :class:`Candidate` says which effect(s) to compose into the model, which of their parameters to free
(few: one or two, so that every refit is cheap and well determined), the value of each freed parameter
at which the effect *vanishes* (the null of the significance test) and where to start the fit.

These come from the effect classes themselves when they declare them (class attributes
``diagnose_free``, ``null_values``, ``diagnose_start``: see ``models/effects``), else from the hints
below for the seed effects of docs/model.md §5, else from the parameters (all ``vary=True`` parameters free,
null 0 when 0 lies within the bounds).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from ...errors import ModelError

__all__ = ["Candidate", "candidates_for", "candidate_from_effect"]


@dataclass(frozen=True)
class Candidate:
    """One hypothesis: "the model is missing this effect".

    Attributes
    ----------
    name : str
        Catalogue name of the effect.
    description : str
        One line of physics.
    make : callable
        ``make() -> sequence of effect instances`` to compose into the model.
    free : tuple of str
        Namespaced parameter names freed in the refit (``"hinge_viscous.c"``).
    null : mapping
        Value of each freed parameter at which the effect vanishes (None: no such value).
    start : mapping
        Start values of the freed parameters.
    category : str
        ``"hydrodynamic"``, ``"aerodynamic"``, ``"mechanical"``, ``"actuator"``, ``"sensor"``.
    multistart : mapping
        Resonance-like parameters (a frequency: the fit sticks near its start) -> ``(low, high)``
        range over which the refit tries :data:`MULTISTART_N` geometrically spread starts, keeping
        the best (declared by ``diagnose_multistart`` on the effect class or the seed hints).
    frequency : tuple of str
        The multistart parameters that are frequencies [Hz] (also started at the residual's peaks).
    """

    name: str
    description: str
    make: Callable[[], Sequence[Any]]
    free: tuple[str, ...]
    null: Mapping[str, float | None] = field(default_factory=dict)
    start: Mapping[str, float] = field(default_factory=dict)
    category: str = ""
    multistart: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    frequency: tuple[str, ...] = ()

    def multistart_values(self, peaks_hz: Sequence[float] = ()) -> list[dict[str, float]]:
        """The extra start points of a resonance-like candidate (empty for the others).

        ``peaks_hz``: spectral peaks of the baseline residual [Hz]; a frequency parameter (unit Hz) is
        also started at each peak inside its range (a ringing mode shows at its own frequency).
        """
        out = []
        for k, (lo, hi) in self.multistart.items():
            for i in range(MULTISTART_N):
                out.append({k: float(lo * (hi / lo) ** ((i + 0.5) / MULTISTART_N))})
            if k in self.frequency:
                out += [{k: float(f)} for f in peaks_hz if lo <= f <= hi]
        return out

    def effects(self) -> tuple[Any, ...]:
        """The candidate's effect objects, freshly made."""
        return tuple(self.make())


#: starts per resonance-like parameter (geometric spread over its declared range)
MULTISTART_N = 3

# seed effects (models engineer's modules): which parameter carries the strength, and its null
_SEED_HINTS: dict[str, dict[str, Any]] = {
    "wing_aero": {"free": ("A_W",), "null": {"A_W": 0.0}, "category": "aerodynamic"},
    "water_inertia": {"free": ("chi",), "null": {"chi": 0.0}, "category": "hydrodynamic"},
    # slosh vanishes as f_s -> infinity (a rigid water column): start stiff, no finite null
    "slosh": {"free": ("f_s", "zeta_s"), "null": {"f_s": None, "zeta_s": None}, "start": {"f_s": 15.0},
              "category": "hydrodynamic", "multistart": {"f_s": (1.0, 30.0)}},
    "added_mass": {"free": ("mu_a",), "null": {"mu_a": 0.0}, "category": "hydrodynamic"},
    "dead_time": {"free": ("dt",), "null": {"dt": 0.0}, "category": "actuator"},
}


def _params_of(effect: Any) -> Mapping[str, Any]:
    p = getattr(effect, "params", None)
    p = p() if callable(p) else p
    if p is None:
        p = getattr(effect, "parameters", {})
    return p


def _short(name: str) -> str:
    return name.split(".", 1)[1] if "." in name else name


def _first_line(text: str | None) -> str:
    for line in (text or "").strip().splitlines():
        if line.strip():
            return line.strip().rstrip(".")
    return ""


def candidate_from_effect(name: str, cls: Any) -> Candidate:
    """Build the candidate of one effect class (see the module docstring for where the hints come from)."""
    try:
        inst = cls()
    except Exception as exc:  # an effect must build with its defaults to be diagnosable
        raise ModelError(f"effect {name!r}: cannot be built with default parameters: {exc}") from exc
    params = _params_of(inst)
    by_short = {_short(k): k for k in params}
    hint = _SEED_HINTS.get(name, {})
    free_short = tuple(getattr(cls, "diagnose_free", None) or hint.get("free") or
                       [_short(k) for k, p in params.items() if getattr(p, "vary", True)])
    free = tuple(by_short.get(s, s) for s in free_short if s in by_short or s in params)
    null_short = dict(getattr(cls, "null_values", None) or hint.get("null") or {})
    null: dict[str, float | None] = {}
    for k in free:
        s = _short(k)
        if s in null_short:
            null[k] = null_short[s]
        else:
            p = params[k]
            lo, hi = float(getattr(p, "lower", -float("inf"))), float(getattr(p, "upper", float("inf")))
            null[k] = 0.0 if lo <= 0.0 <= hi else None
    start_short = dict(getattr(cls, "diagnose_start", None) or hint.get("start") or {})
    start = {by_short[s]: float(v) for s, v in start_short.items() if s in by_short}
    desc = ""
    describe = getattr(inst, "describe", None)
    if callable(describe):
        try:
            d = describe()
            desc = str(d.get("doc", "") if isinstance(d, Mapping) else d).strip().splitlines()[0]
        except Exception:  # describe() is documentation; never let it break a diagnosis
            desc = ""
    desc = desc or _first_line(cls.__doc__) or name
    category = getattr(cls, "category", None) or hint.get("category", "")
    ms_short = dict(getattr(cls, "diagnose_multistart", None) or hint.get("multistart") or {})
    multistart = {}
    for s, rng in ms_short.items():
        if s in by_short:
            p = params[by_short[s]]
            lo = max(float(rng[0]), float(getattr(p, "lower", rng[0])), 1e-12)
            hi = min(float(rng[1]), float(getattr(p, "upper", rng[1])))
            if hi > lo:
                multistart[by_short[s]] = (lo, hi)
    frequency = tuple(k for k in multistart if str(getattr(params[k], "unit", "")) == "Hz")
    return Candidate(name=name, description=desc, make=lambda: (cls(),), free=free, null=null, start=start,
                     category=category, multistart=multistart, frequency=frequency)


def candidates_for(kind: str, *, only: Sequence[str] | None = None, exclude: Sequence[str] = ()) -> list[Candidate]:
    """Every catalogue effect of a model kind as a :class:`Candidate`.

    Parameters
    ----------
    kind : {"takeoff", "impact", "thrust"}
    only : sequence of str, optional
        Keep only these names (unknown names raise :class:`ModelError`).
    exclude : sequence of str
        Leave these out (effects already in the baseline).

    Returns
    -------
    list of Candidate
        One per catalogue effect, in catalogue order.
    """
    from ...models.effects import catalogue

    cat = catalogue(kind)
    if only is not None:
        unknown = [n for n in only if n not in cat]
        if unknown:
            raise ModelError(f"diagnose: unknown {kind} effect(s) {unknown}; catalogue: {sorted(cat)}")
        names = list(only)
    else:
        names = sorted(cat)
    return [candidate_from_effect(n, cat[n]) for n in names if n not in set(exclude)]
