"""SI units, physical constants and the one place where units are converted.

Internal values are SI: m, kg, s, N, rad, Pa. Files carry other units (mm, deg, gf, kgf, g, ms, µs);
:func:`to_si` converts them once, at ingest. :func:`parse_quantity` reads command-line values such as
``"-5.12deg"`` or ``"340mm"``.

>>> to_si(250.0, "mm")
(0.25, 'm')
>>> round(parse_quantity("-5.12deg"), 6)
-0.089361
"""

from __future__ import annotations

import math
import re

import numpy as np

from .errors import SuwaveError

__all__ = ["G", "RHO_WATER", "RHO_AIR", "UnitError", "to_si", "si_unit", "parse_quantity", "normalise_unit"]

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
    raise UnitError(f"unknown unit {unit!r}; expected one of {', '.join(sorted(k for k in _TABLE if k))}",
                    unit=unit)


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
