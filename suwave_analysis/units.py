"""SI units, physical constants and the one place where units are converted.

Internal values are SI: m, kg, s, N, rad, Pa. Files carry other units (mm, deg, gf, kgf, g, ms, µs);
:func:`to_si` converts them once, at ingest. :func:`parse_quantity` reads command-line values such as
``"-5.12deg"`` or ``"340mm"``. :func:`read_quantity` reads a value given to a model parameter
(``--set qC=-5.12deg``, a sidecar's ``[vehicle] L_WS = "340 mm"``) as a :class:`Quantity`, which
:meth:`Quantity.to` converts to the parameter's SI unit after checking the dimension: ``qC=0.05m`` is
refused. Units in the table below are read without pint; any other unit (and every dimension check whose
spellings differ) is read by pint, imported only then (its import costs about a second).

>>> to_si(250.0, "mm")
(0.25, 'm')
>>> round(parse_quantity("-5.12deg"), 6)
-0.089361
>>> round(read_quantity("-5.12deg").to("rad", name="qC"), 6)
-0.089361
>>> read_quantity("0.05m").to("rad", name="qC")
Traceback (most recent call last):
...
suwave_analysis.units.UnitError: parameter 'qC': found the unit 'm' (a length); expected 'rad' (an angle)
"""

from __future__ import annotations

import math
import re

import numpy as np

from .errors import SuwaveError

__all__ = ["G", "RHO_WATER", "RHO_AIR", "UnitError", "to_si", "si_unit", "parse_quantity", "normalise_unit",
           "Quantity", "read_quantity"]

G = 9.81  #: gravitational acceleration [m/s^2], as docs/model.md uses it
RHO_WATER = 1000.0  #: water density [kg/m^3]
RHO_AIR = 1.225  #: air density [kg/m^3]
GF_N = 9.80665e-3  #: one gram-force in newtons (standard gravity, as the stand's firmware uses)


class UnitError(SuwaveError, ValueError):
    """A unit string that is not known, or a value that cannot be read with it."""


# unit -> (factor to SI, SI unit). Offsets are never needed (no temperatures in °F here; °C stays °C).
_TABLE: dict[str, tuple[float, str]] = {
    # length
    "m": (1.0, "m"), "mm": (1e-3, "m"), "cm": (1e-2, "m"), "km": (1e3, "m"), "in": (0.0254, "m"),
    # time
    "s": (1.0, "s"), "ms": (1e-3, "s"), "us": (1e-6, "s"), "ns": (1e-9, "s"), "min": (60.0, "s"),
    # angle
    "rad": (1.0, "rad"), "deg": (math.pi / 180.0, "rad"), "mrad": (1e-3, "rad"), "cdeg": (math.pi / 18000.0, "rad"),
    # angular rate
    "rad/s": (1.0, "rad/s"), "deg/s": (math.pi / 180.0, "rad/s"), "mrad/s": (1e-3, "rad/s"),
    "rpm": (2.0 * math.pi / 60.0, "rad/s"), "cdeg/s": (math.pi / 18000.0, "rad/s"),
    # velocity, acceleration
    "m/s": (1.0, "m/s"), "mm/s": (1e-3, "m/s"), "cm/s": (1e-2, "m/s"), "km/h": (1 / 3.6, "m/s"),
    "m/s^2": (1.0, "m/s^2"), "mm/s^2": (1e-3, "m/s^2"), "g": (9.80665, "m/s^2"), "mg": (9.80665e-3, "m/s^2"),
    "cm/s^2": (1e-2, "m/s^2"),
    # force, torque, pressure
    "N": (1.0, "N"), "kN": (1e3, "N"), "gf": (GF_N, "N"), "kgf": (GF_N * 1e3, "N"), "lbf": (4.4482216152605, "N"),
    "ozf": (0.27801385095378, "N"),
    "N*m": (1.0, "N*m"), "N*mm": (1e-3, "N*m"), "kgf*m": (GF_N * 1e3, "N*m"),
    "Pa": (1.0, "Pa"), "kPa": (1e3, "Pa"), "MPa": (1e6, "Pa"), "hPa": (100.0, "Pa"), "mbar": (100.0, "Pa"),
    "bar": (1e5, "Pa"),
    # mass, area, volume, density
    "kg": (1.0, "kg"), "g_mass": (1e-3, "kg"), "m^2": (1.0, "m^2"), "mm^2": (1e-6, "m^2"), "cm^2": (1e-4, "m^2"),
    "m^3": (1.0, "m^3"), "kg/m^3": (1.0, "kg/m^3"), "kg/m": (1.0, "kg/m"), "kg*m^2": (1.0, "kg*m^2"),
    "N/m": (1.0, "N/m"), "N*s/m": (1.0, "N*s/m"),
    # electrical and others
    "V": (1.0, "V"), "mV": (1e-3, "V"), "A": (1.0, "A"), "mA": (1e-3, "A"), "cA": (1e-2, "A"),
    "W": (1.0, "W"), "Ohm": (1.0, "Ohm"), "Hz": (1.0, "Hz"), "kHz": (1e3, "Hz"),
    "gauss": (1e-4, "T"), "mgauss": (1e-7, "T"), "T": (1.0, "T"), "uT": (1e-6, "T"),
    "degC": (1.0, "degC"), "%": (1.0, "%"), "1": (1.0, "1"), "": (1.0, "1"),
    "N/W": (1.0, "N/W"), "A*h": (3600.0, "C"), "mA*h": (3.6, "C"),
}

_ALIASES = {
    "µs": "us", "μs": "us", "usec": "us", "microseconds": "us", "sec": "s", "seconds": "s", "msec": "ms",
    "milliseconds": "ms", "degrees": "deg", "degree": "deg", "°": "deg", "radians": "rad",
    "°/s": "deg/s", "dps": "deg/s", "deg/sec": "deg/s", "rad/sec": "rad/s", "m/s²": "m/s^2", "m/s2": "m/s^2",
    "mps2": "m/s^2", "mps": "m/s", "m/sec": "m/s", "m/s/s": "m/s^2", "newton": "N", "newtons": "N",
    "n·m": "N*m", "N·m": "N*m", "Nm": "N*m", "N.m": "N*m", "N m": "N*m", "g's": "g", "gs": "g",
    "°C": "degC", "C": "degC", "ohm": "Ohm", "Ω": "Ohm", "millimetres": "mm", "millimeters": "mm",
    "metres": "m", "meters": "m", "rev/min": "rpm", "RPM": "rpm", "m^-3kg": "kg/m^3", "kg m^2": "kg*m^2",
    "mAh": "mA*h", "Ah": "A*h", "N/m^2": "Pa",
}


_EXAMPLES = "m, mm, s, ms, deg, rad, N, gf, kg, m/s, m/s^2, g, Pa, Hz (docs/models.md, 'Units', lists them)"


def normalise_unit(unit: str) -> str:
    """Return the table key for a unit spelling (``'µs'`` -> ``'us'``); raise :class:`UnitError` if unknown."""
    u = unit.strip()
    if u in _TABLE:
        return u
    if u in _ALIASES:
        return _ALIASES[u]
    low = u.lower()
    for cand in (low, low.replace(" ", ""), u.replace(" ", "")):
        if cand in _TABLE:
            return cand
        if cand in _ALIASES:
            return _ALIASES[cand]
    raise UnitError(f"unknown unit {unit!r}; expected a unit such as {_EXAMPLES}", unit=unit)


def si_unit(unit: str) -> str:
    """The SI unit that values in ``unit`` convert to (``'gf'`` -> ``'N'``)."""
    return _TABLE[normalise_unit(unit)][1]


def to_si(values, unit: str):
    """Convert ``values`` given in ``unit`` to SI.

    Parameters
    ----------
    values : float or array_like
        Values in ``unit``.
    unit : str
        Unit spelling (``'mm'``, ``'deg'``, ``'gf'``, ``'µs'``, ``'m/s^2'``, ...).

    Returns
    -------
    values_si : float or ndarray
        Converted values (a new array; the input is never modified).
    si : str
        The SI unit.
    """
    factor, si = _TABLE[normalise_unit(unit)]
    if np.isscalar(values):
        return float(values) * factor, si
    return np.asarray(values, dtype=float) * factor, si


_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s].*)?$")


def parse_quantity(text: str, default_unit: str | None = None) -> float:
    """Read ``'340mm'``, ``'-5.12deg'``, ``'8.5'`` or ``'8.5 N'`` and return the SI value.

    A bare number is taken as SI (or in ``default_unit`` when given).
    """
    m = _QUANTITY.match(str(text))
    if not m:
        raise UnitError(f"cannot read quantity {text!r}; expected a number with an optional unit, e.g. '340mm'",
                        text=text)
    number, unit = float(m.group(1)), (m.group(2) or "").strip()
    if not unit:
        return number if default_unit is None else to_si(number, default_unit)[0]
    return to_si(number, unit)[0]


# ---------------------------------------------------------------------------------------------------------
# values given to model parameters: a number with a unit, checked against the parameter's dimension

class Quantity(float):
    """A parameter value as written (``'20deg'``): a float (the SI reading) that keeps its number and unit.

    The float value is the table's SI reading of the unit (or pint's, for units not in the table); use
    :meth:`to` to get the value in a parameter's unit, which checks the dimension first. A unit-less
    value (``'8.5'``) is SI and fits any parameter.
    """

    number: float
    unit: str

    def __new__(cls, number: float, unit: str = "") -> "Quantity":
        number, unit = float(number), unit.strip()
        if not unit:
            si = number
        elif (key := _table_key(unit)) is not None:
            si = number * _TABLE[key][0]
        else:
            si = float(_pint_quantity(number, unit).to_base_units().magnitude)
        self = super().__new__(cls, si)
        self.number, self.unit = number, unit
        return self

    def __reduce__(self):  # pickles for batch workers (the default would call __new__ with the SI value)
        return (Quantity, (self.number, self.unit))

    def __repr__(self) -> str:
        return f"{self.number!r} {self.unit}".rstrip() if self.unit else repr(self.number)

    def to(self, expected: str, name: str = "value") -> float:
        """This value in ``expected`` (a parameter's SI unit, e.g. ``'rad'``, ``'N*m*s/rad'``, ``'1'``).

        Raises
        ------
        UnitError
            The unit's dimension is not that of ``expected`` (one line naming ``name``, both units and
            both dimensions).
        """
        if not self.unit:
            return float(self.number)
        key = _table_key(self.unit)
        if key is not None and _TABLE[key][1] == expected.strip():
            return self.number * _TABLE[key][0]  # the common case, without pint
        want = _pint_quantity(1.0, expected, what="the expected unit")
        readings = [_pint_quantity(self.number, _TABLE[key][1]) * _TABLE[key][0]] if key is not None else []
        with_pint = _pint_quantity(self.number, self.unit, missing_ok=key is not None, raw=key is not None)
        if with_pint is not None:  # pint's reading of the same spelling ('g' is a gram there)
            readings.append(with_pint)
        for q in readings:
            if _dimension(q) == _dimension(want):
                return float(q.to(want.units).magnitude)
        what = "option" if name.startswith("-") else "parameter"
        raise UnitError(f"{what} {name!r}: found the unit {self.unit!r} ({_describe(readings[0])}); expected "
                        f"{expected!r} ({_describe(want)})", name=name, unit=self.unit, expected=expected)


def read_quantity(text: str | float) -> Quantity:
    """Read ``'-5.12deg'``, ``'340 mm'`` or ``'8.5'`` as a :class:`Quantity` (a number is taken as SI).

    An unknown unit raises :class:`UnitError` (one line); the dimension is checked later, by
    :meth:`Quantity.to`, against the parameter the value is given to.
    """
    if isinstance(text, Quantity):
        return text
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return Quantity(float(text))
    m = _QUANTITY.match(str(text))
    if not m:
        raise UnitError(f"cannot read quantity {text!r}; expected a number with an optional unit, e.g. '340mm'",
                        text=text)
    return Quantity(float(m.group(1)), (m.group(2) or "").strip())


def _table_key(unit: str) -> str | None:
    try:
        return normalise_unit(unit)
    except UnitError:
        return None


_PINT_SPELLING = {"g": "standard_gravity", "mg": "milligravity", "g_mass": "g", "us": "µs", "cdeg": "centidegree",
                  "1": "dimensionless",
                  "cA": "centiampere", "degC": "degC", "%": "percent"}


def _registry():
    """pint's registry (imported on first use: the import and the definitions cost about a second)."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry(cache_folder=None)  # the table's 'g' is pint's standard_gravity, not its gram
    return _UREG


_UREG = None


def _pint_quantity(number: float, unit: str, what: str = "unit", missing_ok: bool = False, raw: bool = False):
    """pint's reading of ``unit`` (the table's meaning of a table spelling unless ``raw``)."""
    ureg = _registry()
    key = None if raw else _table_key(unit)
    spelling = _PINT_SPELLING.get(key, key) if key is not None else unit
    try:
        return ureg.Quantity(number, spelling)
    except Exception:  # pint raises several types (UndefinedUnitError, DefinitionSyntaxError, ...)
        if missing_ok:
            return None
        raise UnitError(f"unknown {what} {unit!r}; expected a unit such as {_EXAMPLES}", unit=unit) from None


def _dimension(q) -> tuple:
    """pint's dimensionality plus the exponent of the radian (pint treats angles as dimensionless)."""
    root = q.to_root_units()
    rad = dict(root.units._units).get("radian", 0)
    return (tuple(sorted(dict(q.dimensionality).items())), rad)


_NAMES = {((("[length]", 1),), 0): "a length", ((("[time]", 1),), 0): "a time", ((("[mass]", 1),), 0): "a mass",
          ((), 1): "an angle", ((), 0): "dimensionless", ((("[time]", -1),), 1): "an angular rate",
          ((("[length]", 1), ("[mass]", 1), ("[time]", -2)), 0): "a force",
          ((("[length]", 1), ("[time]", -1)), 0): "a speed", ((("[length]", 1), ("[time]", -2)), 0): "an acceleration",
          ((("[length]", 2),), 0): "an area", ((("[time]", -1),), 0): "a frequency",
          ((("[temperature]", 1),), 0): "a temperature"}


def _describe(q) -> str:
    dim = _dimension(q)
    if dim in _NAMES:
        return _NAMES[dim]
    text = str(q.dimensionality) if dim[0] else ""
    if dim[1]:
        text = f"{text} * angle^{dim[1]}" if text else f"angle^{dim[1]}"
    return f"dimension {text}"
