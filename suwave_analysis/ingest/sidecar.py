"""The sidecar / campaign TOML schema of docs/model.md §6.

A sidecar ``<stem>.toml`` sits beside a measurement file; ``campaign.toml`` at a campaign root gives
defaults for every trial below it. Both use the keys of :data:`SCHEMA`. :func:`validate` checks a parsed
document and returns it with numbers as floats; an unknown key or a wrong type is a
:class:`~suwave_analysis.errors.SchemaError` naming the file, the key, what was found and what was
expected.

>>> validate({"kind": "impact", "mass_kg": 1}, "drop.toml")["mass_kg"]
1.0
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping

from ..errors import SchemaError
from ..markers import DEFAULT_MARKERS  # docs/model.md §6, re-exported for sidecar readers
from .tomlfile import read_toml
from ..units import read_quantity

__all__ = ["SCHEMA", "KINDS", "DEFAULTS", "DEFAULT_MARKERS", "validate", "load_toml", "describe"]

KINDS = ("takeoff", "impact", "thrust", "righting")

#: docs/model.md defaults for keys that have one (everything else is absent unless given)
DEFAULTS: Mapping[str, Any] = MappingProxyType({
    "motor_angle_deg": -5.12,
    "water_level_mm": 0.0,
    "decel_axis": "+x",
    "mass_kg": 0.584,
    "subject": "SUWAVE",
    "notes": "",
})


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError
    out = float(value)
    if not math.isfinite(out):
        raise ValueError
    return out


def _string(value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError
    return value


def _choice(*options: str) -> Callable[[Any], str]:
    def check(value: Any) -> str:
        if not isinstance(value, str):
            raise TypeError
        if value not in options:
            raise ValueError
        return value

    check.expected = " or ".join(repr(o) for o in options)  # type: ignore[attr-defined]
    return check


def _axis(value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError
    if not re.fullmatch(r"[+-][xyz]", value.strip().lower()):
        raise ValueError
    return value.strip().lower()


_axis.expected = "a signed axis such as '+x' or '-z'"  # type: ignore[attr-defined]


def _positive(value: Any) -> float:
    out = _number(value)
    if out <= 0:
        raise ValueError
    return out


_positive.expected = "a positive number"  # type: ignore[attr-defined]


def _paths(value: Any) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, (list, tuple)) or not items or not all(isinstance(v, str) and v.strip() for v in items):
        raise TypeError
    return tuple(v.strip() for v in items)


_paths.expected = "a file name or a list of file names"  # type: ignore[attr-defined]
_number.expected = "a number"  # type: ignore[attr-defined]
_string.expected = "a string"  # type: ignore[attr-defined]

#: key -> (checker, one-line doc). Tables (vehicle, markers, hidden_effect) are checked separately.
SCHEMA: dict[str, tuple[Callable[[Any], Any], str]] = {
    "kind": (_choice(*KINDS), "trial kind; else the parent directory's name decides"),
    "notes": (_string, "free text shown in reports"),
    "format": (_string, "ingester name, to force a format instead of detecting it"),
    "motor_angle_deg": (_number, "motor angle qC [deg] (default -5.12)"),
    "t_command_s": (_number, "time of the full-throttle step in the file's clock [s]"),
    "t_command_stderr_s": (_positive, "uncertainty of t_command_s [s]: the comparison fits the command time within "
                                      "± 3 of it (set from a companion's clock offset)"),
    "throttle_cut_s": (_positive, "righting: throttle cut t_c of the pulse, from the command [s] (default 0.30)"),
    "water_level_mm": (_number, "height of the water surface in the capture volume [mm] (default 0)"),
    "subject": (_string, "Vicon subject of the vehicle's markers (default 'SUWAVE')"),
    "wing_topic": (_string, "MCAP PoseStamped topic of the wing"),
    "body_topic": (_string, "MCAP PoseStamped topic of the centre body"),
    "decel_axis": (_axis, "sensor axis reading positive while the wing decelerates (default '+x')"),
    "impact_velocity_mps": (_positive, "measured water-entry speed [m/s]"),
    "drop_height_m": (_positive, "drop height [m]"),
    "mass_kg": (_positive, "vehicle mass [kg] (default 0.584)"),
    "e_m": (_positive, "wing thickness e [m]"),
    "phi_deg": (_number, "nose half-angle phi from the dive axis [deg]"),
    "nose": (_choice("wedge", "cone", "sphere"), "nose geometry ('sphere': a hemisphere on a cylinder)"),
    "cone_half_angle_deg": (_positive, "half-angle of a conical nose [deg]"),
    "nose_radius_m": (_positive, "radius of a sphere nose (and of the cylinder behind it) [m]"),
    "sample_rate_hz": (_positive, "sample rate for files with no time column [Hz]"),
    "accel_range_g": (_positive, "accelerometer full scale [g] (clipping check)"),
    "thrust_capacity_N": (_positive, "load-cell capacity [N] (clipping check)"),
    "clock_offset_s": (_number, "added to every time stamp of the file: its clock on the session's reference "
                                "clock [s] (from suwave_analysis.signals.clock)"),
    "companions": (_paths, "other recordings of the same trial on their own clocks (an autopilot log, a drop "
                           "logger), relative to the trial file's directory: compare/diagnose align them "
                           "(docs/flight_logs.md, Clocks)"),
    "clock_marker": (_string, "Vicon marker (or pose topic) whose |p'' + g| is matched against a companion's "
                              "accelerometer: the one nearest the autopilot (default: the marker seen longest)"),
    "segment": (_string, "flight logs: the segments to analyse, e.g. 'impact2', 'impact1-4,thrust', 'all'"),
}
TABLE_KEYS = {
    "vehicle": "model-parameter overrides by docs/model.md symbol: SI numbers or strings with a unit, checked "
               "against the parameter's dimension (T_ss = 8.3, L_WS = \"340 mm\")",
    "markers": "marker positions in body frames: [markers.NAME] body = 'W'|'B', u_mm, v_mm, z_mm (radius_mm optional)",
    "hidden_effect": "truth written by the synthetic generator (never read by the analysis)",
    "channels": "flight logs: analysed channel sources, e.g. accel_x = 'IMU[0].AccX', accel_axes = 'x,-y,-z'",
}
#: extra keys a campaign.toml may carry
CAMPAIGN_KEYS = {"name": (_string, "campaign name"), "description": (_string, "campaign description")}
_MARKER_KEYS = {"body": _choice("W", "B"), "u_mm": _number, "v_mm": _number, "z_mm": _number,
                "radius_mm": _positive}  # radius: optional, for validate's under-water test (docs/validate.md)


def _expected(check: Callable[[Any], Any]) -> str:
    return getattr(check, "expected", "a valid value")


def _found(value: Any) -> str:
    text = repr(value)
    return f"{text[:60]} ({type(value).__name__})"


def validate(doc: Mapping[str, Any], path: str | Path, *, campaign: bool = False) -> dict[str, Any]:
    """Check a sidecar (or campaign) document against the schema.

    Parameters
    ----------
    doc : mapping
        Parsed TOML (or command-line overrides).
    path : str or Path
        Where it came from (for messages).
    campaign : bool
        Also allow the campaign-only keys ``name`` and ``description``.

    Returns
    -------
    dict
        The document with numbers as floats, axes normalised, markers as plain dicts.

    Raises
    ------
    SchemaError
        Unknown key or wrong type, naming the file, key, found and expected.
    """
    out: dict[str, Any] = {}
    schema = dict(SCHEMA, **CAMPAIGN_KEYS) if campaign else SCHEMA
    for key, value in doc.items():
        if key in schema:
            check = schema[key][0]
            try:
                out[key] = check(value)
            except (TypeError, ValueError):
                raise SchemaError(path, f"key {key!r}", found=_found(value), expected=_expected(check)) from None
        elif key == "vehicle":
            out[key] = _vehicle(value, path)
        elif key == "markers":
            out[key] = _markers(value, path)
        elif key == "channels":
            from .channels import validate_channels

            out[key] = validate_channels(value, str(path))
        elif key == "hidden_effect":
            if not isinstance(value, Mapping):
                raise SchemaError(path, "key 'hidden_effect'", found=_found(value), expected="a table")
            out[key] = dict(value)
        else:
            known = sorted(set(schema) | set(TABLE_KEYS))
            raise SchemaError(path, f"key {key!r}", problem="unknown key",
                              expected=f"one of {', '.join(known)}")
    return out


def _vehicle(value: Any, path: str | Path) -> dict[str, float]:
    """``[vehicle]``: parameter = a number (SI) or a string with a unit (``"340 mm"``, ``"-5.12deg"``).

    A string becomes a :class:`~suwave_analysis.units.Quantity`; its dimension is checked against the
    parameter's when the value is applied to a model (``L_WS = "20deg"`` is refused there, naming both units).
    """
    if not isinstance(value, Mapping):
        raise SchemaError(path, "key 'vehicle'", found=_found(value), expected="a table of parameter = number")
    out = {}
    for name, v in value.items():
        try:
            out[str(name)] = read_quantity(v) if isinstance(v, str) else _number(v)
        except (TypeError, ValueError):
            raise SchemaError(path, f"key 'vehicle.{name}'", found=_found(v),
                              expected="a number (SI units) or a string with a unit, e.g. \"340 mm\"") from None
        if not math.isfinite(out[str(name)]):
            raise SchemaError(path, f"key 'vehicle.{name}'", found=_found(v), expected="a finite value")
    return out


def _markers(value: Any, path: str | Path) -> dict[str, dict[str, Any]]:
    if not isinstance(value, Mapping):
        raise SchemaError(path, "key 'markers'", found=_found(value), expected="a table of [markers.NAME] tables")
    out: dict[str, dict[str, Any]] = {}
    for name, spec in value.items():
        if not isinstance(spec, Mapping):
            raise SchemaError(path, f"key 'markers.{name}'", found=_found(spec),
                              expected="a table with body, u_mm, v_mm, z_mm")
        entry: dict[str, Any] = {}
        for k, v in spec.items():
            if k not in _MARKER_KEYS:
                raise SchemaError(path, f"key 'markers.{name}.{k}'", problem="unknown key",
                                  expected="one of body, u_mm, v_mm, z_mm, radius_mm")
            try:
                entry[k] = _MARKER_KEYS[k](v)
            except (TypeError, ValueError):
                raise SchemaError(path, f"key 'markers.{name}.{k}'", found=_found(v),
                                  expected=_expected(_MARKER_KEYS[k])) from None
        out[str(name)] = entry
    return out


def load_toml(path: str | Path, *, campaign: bool = False) -> dict[str, Any]:
    """Read and validate a sidecar or campaign TOML file (opened read-only).

    Raises
    ------
    SchemaError
        The TOML does not parse (line and column given) or breaks the schema.
    """
    path = Path(path)
    doc = read_toml(path, "sidecar")
    return validate(doc, path, campaign=campaign)


def describe() -> list[tuple[str, str]]:
    """``(key, doc)`` for every sidecar key, for help texts and docs."""
    rows = [(k, doc) for k, (_, doc) in SCHEMA.items()]
    rows += list(TABLE_KEYS.items())
    return rows
