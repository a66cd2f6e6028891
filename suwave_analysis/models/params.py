"""Model parameters: value, unit, bounds, vary flag, a doc line and where the value comes from.

A fit returns the same records with its estimate filled in (``stderr``, the 95 % interval ``ci95`` and
the ``at_bound`` flag), as lmfit's ``MinimizerResult.params`` does: results keep their parameters typed
until the last formatter (:mod:`suwave_analysis.models.results` writes them into result documents).

Values are SI (angles in rad). Bad bounds and out-of-bounds values raise
:class:`~suwave_analysis.errors.ParameterError`; nothing is ever clipped or swapped.

>>> p = Parameters([Parameter("T_ss", 8.5, "N", 0.0, 50.0, doc="steady thrust")])
>>> p["T_ss"].value
8.5
>>> q = p.copy().set(T_ss=9.0)
>>> (p.valuesdict(), q.valuesdict())
({'T_ss': 8.5}, {'T_ss': 9.0})
>>> p.set(T_ss=-1.0)
Traceback (most recent call last):
...
suwave_analysis.errors.ParameterError: parameter 'T_ss': value -1 N is outside its bounds [0, 50]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable, Iterator, Mapping

from ..errors import ParameterError
from ..units import Quantity

__all__ = ["Parameter", "Parameters"]


def _fmt(x: float) -> str:
    return f"{x:g}"


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Parameter:
    """One model parameter.

    Parameters
    ----------
    name : str
        The docs/model.md symbol (``"T_ss"``, ``"qC"``) or ``"<effect>.<name>"`` for an effect's parameter.
    value : float
        SI value (angles in rad).
    unit : str
        SI unit of ``value`` (``"N"``, ``"rad"``, ``"kg*m^2"``, ``"1"``).
    lower, upper : float
        Bounds (inclusive); ``-inf``/``inf`` when unbounded. ``lower > upper`` raises.
    vary : bool
        Whether a fit may move it.
    doc : str
        One line: what it is.
    source : str
        Where the value comes from (``"Table I"``, ``"paper"``, ``"ASSUMPTION (docs/model.md §2.2)"``, or
        the fit that estimated it).
    stderr : float
        Standard error of a fitted value (NaN when not estimated; 0 for a parameter held fixed in a fit).
    ci95 : tuple of float or None
        The 95 % interval ``(lo, hi)`` of a fitted value (None when not estimated).
    at_bound : bool
        The fit ended on a bound: the value and its interval are not an estimate.
    """

    name: str
    value: float
    unit: str = "1"
    lower: float = -math.inf
    upper: float = math.inf
    vary: bool = True
    doc: str = ""
    source: str = ""
    stderr: float = math.nan
    ci95: tuple[float, float] | None = None
    at_bound: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"parameter name must be a non-empty string, found {self.name!r}")
        for attr in ("value", "lower", "upper"):
            raw = getattr(self, attr)
            try:
                val = float(raw)
            except (TypeError, ValueError):
                raise ParameterError(f"parameter {self.name!r}: {attr} must be a number, found {raw!r}",
                                     name=self.name) from None
            object.__setattr__(self, attr, val)
        object.__setattr__(self, "stderr", float(self.stderr))
        if self.ci95 is not None:
            object.__setattr__(self, "ci95", (float(self.ci95[0]), float(self.ci95[1])))
        if math.isnan(self.value) or math.isnan(self.lower) or math.isnan(self.upper):
            raise ParameterError(f"parameter {self.name!r}: found NaN in value or bounds, expected numbers",
                                 name=self.name)
        if self.lower > self.upper:
            raise ParameterError(
                f"parameter {self.name!r}: bad bounds, lower {_fmt(self.lower)} > upper {_fmt(self.upper)}",
                name=self.name, lower=self.lower, upper=self.upper)
        if not (self.lower <= self.value <= self.upper):
            raise ParameterError(
                f"parameter {self.name!r}: value {_fmt(self.value)} {self.unit} is outside its bounds "
                f"[{_fmt(self.lower)}, {_fmt(self.upper)}]",
                name=self.name, value=self.value, lower=self.lower, upper=self.upper)

    def coerce(self, value: float) -> float:
        """``value`` in this parameter's unit.

        A :class:`~suwave_analysis.units.Quantity` (``--set qC=-5.12deg``, a sidecar's ``"340 mm"``) is
        converted after its dimension is checked against :attr:`unit` (a wrong one raises
        :class:`~suwave_analysis.units.UnitError` naming the parameter and both units); a plain number is SI.
        """
        return value.to(self.unit, name=self.name) if isinstance(value, Quantity) else value

    def with_value(self, value: float) -> "Parameter":
        """A copy with another value (dimension and bounds checked)."""
        return replace(self, value=self.coerce(value))

    def estimated(self, value: float, stderr: float, ci95: tuple[float, float], at_bound: bool = False,
                  source: str | None = None) -> "Parameter":
        """A copy carrying a fit's estimate (value, standard error, 95 % interval, at-bound flag)."""
        return replace(self, value=float(value), stderr=float(stderr), ci95=(float(ci95[0]), float(ci95[1])),
                       at_bound=bool(at_bound), source=self.source if source is None else source)

    @property
    def is_estimate(self) -> bool:
        """Whether a fit estimated this value (it carries a standard error or an interval)."""
        return self.ci95 is not None

    def to_dict(self) -> dict:
        """JSON-friendly form (infinite bounds and a missing estimate become None)."""
        out = {"value": self.value, "unit": self.unit,
               "lower": self.lower if math.isfinite(self.lower) else None,
               "upper": self.upper if math.isfinite(self.upper) else None,
               "vary": self.vary, "doc": self.doc, "source": self.source}
        if self.is_estimate:
            out |= {"stderr": self.stderr if math.isfinite(self.stderr) else None,
                    "ci95": [_finite(c) for c in self.ci95 or ()], "at_bound": self.at_bound}
        return out


class Parameters(Mapping[str, Parameter]):
    """Ordered mapping ``name -> Parameter``; a duplicate name raises.

    The mapping is mutable through :meth:`set`, :meth:`update_values`, :meth:`add` and
    :meth:`replace` only, each of which validates.
    """

    def __init__(self, params: Iterable[Parameter] = ()) -> None:
        self._p: dict[str, Parameter] = {}
        for p in params:
            self.add(p)

    # Mapping protocol
    def __getitem__(self, name: str) -> Parameter:
        try:
            return self._p[name]
        except KeyError:
            raise ParameterError(f"unknown parameter {name!r}; known: {', '.join(self._p)}", name=name) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._p)

    def __len__(self) -> int:
        return len(self._p)

    def __contains__(self, name: object) -> bool:
        return name in self._p

    def __repr__(self) -> str:
        body = ", ".join(f"{n}={p.value:g} {p.unit}" for n, p in self._p.items())
        return f"Parameters({body})"

    # building
    def add(self, p: Parameter) -> "Parameters":
        """Add a parameter; a name already present raises :class:`ParameterError` (a clash)."""
        if p.name in self._p:
            raise ParameterError(f"parameter name clash: {p.name!r} is defined twice", name=p.name)
        self._p[p.name] = p
        return self

    def replace(self, p: Parameter) -> "Parameters":
        """Replace an existing parameter (same name) by ``p``."""
        self[p.name]  # raises when unknown
        self._p[p.name] = p
        return self

    def merged(self, other: "Parameters") -> "Parameters":
        """A new set with the parameters of both; a shared name raises :class:`ParameterError`."""
        out = self.copy()
        for p in other.values():
            out.add(p)
        return out

    def copy(self) -> "Parameters":
        """An independent copy (Parameter records are immutable, so a shallow copy is enough)."""
        out = Parameters()
        out._p = dict(self._p)
        return out

    # values
    def set(self, **values: float) -> "Parameters":
        """Set values by name (``p.set(T_ss=8.3, tau=0.11)``); returns self. Unknown names raise."""
        return self.update_values(values)

    def update_values(self, values: Mapping[str, float]) -> "Parameters":
        """Set values from a mapping; unknown names or out-of-bounds values raise. Returns self."""
        new = {name: self[name].with_value(v) for name, v in values.items()}
        self._p.update(new)
        return self

    def valuesdict_with(self, values: Mapping[str, float]) -> dict[str, float]:
        """:meth:`valuesdict` with ``values`` set, checked as :meth:`update_values` checks them.

        The same values and the same errors (unknown names, units, bounds) as
        ``self.copy().update_values(values).valuesdict()``, without building new records: a plain float
        inside its bounds is taken as it is, anything else (a :class:`~suwave_analysis.units.Quantity`, an
        int, a value out of bounds) goes through :meth:`Parameter.with_value`. The simulations' hot path
        (``Model.resolve``, thousands of calls per diagnosis).

        Parameters
        ----------
        values : mapping of str to float
            Values by parameter name (a :class:`~suwave_analysis.units.Quantity` has its unit checked).

        Returns
        -------
        dict of str to float
            Every parameter's value, ``values`` applied; this set is unchanged.
        """
        out = self.valuesdict()
        for name, v in values.items():
            p = self[name]  # raises when unknown
            plain = isinstance(v, float) and not isinstance(v, Quantity)  # a Quantity has its dimension checked
            out[name] = float(v) if plain and p.lower <= v <= p.upper else p.with_value(v).value
        return out

    def set_vary(self, **vary: bool) -> "Parameters":
        """Set vary flags by name; returns self."""
        for name, flag in vary.items():
            self._p[name] = replace(self[name], vary=bool(flag))
        return self

    def valuesdict(self) -> dict[str, float]:
        """``{name: value}`` in order."""
        return {n: p.value for n, p in self._p.items()}

    def free(self) -> list[str]:
        """Names of the parameters with ``vary=True``."""
        return [n for n, p in self._p.items() if p.vary]

    def to_dict(self) -> dict[str, dict]:
        """``{name: Parameter.to_dict()}`` for JSON."""
        return {n: p.to_dict() for n, p in self._p.items()}

    def table(self):
        """A pandas DataFrame, one row per parameter (value, unit, stderr, interval, bounds, flags, doc, source)."""
        import pandas as pd

        rows = [{"name": n, "value": p.value, "unit": p.unit, "stderr": p.stderr,
                 "ci95_lo": p.ci95[0] if p.ci95 else math.nan, "ci95_hi": p.ci95[1] if p.ci95 else math.nan,
                 "lower": p.lower, "upper": p.upper, "at_bound": p.at_bound, "vary": p.vary, "doc": p.doc,
                 "source": p.source} for n, p in self._p.items()]
        return pd.DataFrame(rows).set_index("name")
