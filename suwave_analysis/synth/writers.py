"""Writers of the file formats the ingesters read, byte-faithful to the tools that produce them.

Every writer takes SI values (m, s, N, m/s^2) and converts them to the file's units itself, exactly once.
Layouts follow the real exports in ``real_logs/`` (see PROVENANCE.md there):

* :func:`write_vicon_nexus` -- Vicon Nexus CSV: an optional ``Devices`` section (Sub Frames) and a
  ``Trajectories`` section (``Trajectories`` / rate / ``,,SUBJ:M1,,,SUBJ:M2`` / ``Frame,Sub Frame,X,Y,Z`` /
  ``,,mm,mm,mm`` / data), CRLF line ends, header rows padded with commas to the full width, six significant
  digits, empty cells for occluded markers.
* :func:`write_accel_csv` -- the drop-accelerometer CSV of docs/model.md §6 (``#`` metadata lines, one header row
  with units, values in g).
* :func:`write_thrust_rcbenchmark` -- a Tyto Robotics / RCbenchmark 1580 export (UTF-8 BOM, LF, the 21
  named columns and a trailing comma, JavaScript number formatting); :func:`write_thrust_plain` -- the plain
  ``t_s,command,thrust_N`` layout.
* :func:`write_toml`, :func:`write_sidecar`, :func:`write_campaign_toml` -- sidecars and campaign files.
* ROS 2 MCAP recordings are written by :mod:`suwave_analysis.synth.writers_mcap`.

>>> js_number(0.1 + 0.2), js_number(1e-7), js_number(1000.0), js_number(-2.5e21)
('0.30000000000000004', '1e-7', '1000', '-2.5e+21')
>>> nexus_number(44.16280049), nexus_number(float("nan"))
('44.1628', '')
"""

from __future__ import annotations

import json
import math
import re
from decimal import Decimal
from os import PathLike
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..units import GF_N

__all__ = [
    "js_number",
    "nexus_number",
    "write_vicon_nexus",
    "write_accel_csv",
    "write_thrust_rcbenchmark",
    "write_thrust_plain",
    "toml_dumps",
    "write_toml",
    "write_sidecar",
    "write_campaign_toml",
    "RCB_COLUMNS",
]

G0 = 9.80665  #: standard gravity [m/s^2]: what accelerometers and load cells call "1 g" / "1 gf"


# --------------------------------------------------------------------------------------------------------------
# number formatting
# --------------------------------------------------------------------------------------------------------------
def js_number(x: float) -> str:
    """Format a float as JavaScript's ``Number.prototype.toString`` does (what the RCbenchmark app writes).

    Shortest round-trip digits (as Python's ``repr``); integers without ``.0``; positional notation for
    1e-7 < |x| < 1e21, exponent notation (``1e-7``, ``2.5e+21``) outside.
    """
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    if x == 0.0:
        return "0"
    sign = "-" if x < 0 else ""
    sign_, digits_t, exp = Decimal(repr(abs(x))).as_tuple()
    digits = "".join(map(str, digits_t)).rstrip("0") or "0"
    # value = 0.digits * 10**n  (n = position of the decimal point relative to the first digit)
    n = len(digits_t) + int(exp)
    k = len(digits)
    if k <= n <= 21:
        body = digits + "0" * (n - k)
    elif 0 < n <= 21:
        body = digits[:n] + "." + digits[n:]
    elif -6 < n <= 0:
        body = "0." + "0" * (-n) + digits
    else:
        e = n - 1
        mant = digits[0] + ("." + digits[1:] if k > 1 else "")
        body = f"{mant}e{'+' if e >= 0 else '-'}{abs(e)}"
    return sign + body


def nexus_number(x: float) -> str:
    """Format a value as Vicon Nexus writes it: six significant digits, empty for a gap (NaN)."""
    if not math.isfinite(x):
        return ""
    s = f"{x:.6g}"
    return "0" if s in ("-0", "0") else s


def _nexus_device_number(x: float) -> str:
    # the Devices section uses upper-case exponents (e.g. -2.61E-05)
    return nexus_number(x).replace("e", "E")


def _write_bytes(path: str | PathLike[str], data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


# --------------------------------------------------------------------------------------------------------------
# Vicon Nexus
# --------------------------------------------------------------------------------------------------------------
def _nexus_section_header(title: str, rate_hz: float, names_row: Sequence[str], labels: Sequence[str],
                          units: Sequence[str]) -> list[str]:
    width = 2 + len(labels)
    pad = lambda first: first + "," * (width - 1)  # noqa: E731 - header rows padded to the full width
    rate = f"{rate_hz:g}"
    return [
        pad(title),
        pad(rate),
        ",," + ",".join(names_row),
        "Frame,Sub Frame," + ",".join(labels),
        ",," + ",".join(units),
    ]


def write_vicon_nexus(
    path: str | PathLike[str],
    rate_hz: float,
    markers: Mapping[str, np.ndarray],
    *,
    first_frame: int = 1,
    devices: Mapping[str, Mapping[str, tuple[str, np.ndarray]]] | None = None,
    device_rate_hz: float | None = None,
) -> Path:
    """Write a Vicon Nexus CSV export with a ``Trajectories`` section (and optionally ``Devices``).

    Parameters
    ----------
    path : str or PathLike
        Output file (parent directories are created).
    rate_hz : float
        Capture rate [Hz] (row 2 of the section).
    markers : mapping of str to ndarray, shape (n_frames, 3)
        ``"Subject:Marker"`` -> positions [m] in the Vicon lab axes (X, Y, Z); NaN rows or cells are gaps and
        are written as empty cells. Written in mm with six significant digits.
    first_frame : int
        Number of the first frame (Nexus counts from 1 for a full-range export).
    devices : mapping, optional
        ``device name -> {channel label -> (unit, values)}``; values have ``n_frames * sub_frames`` samples
        at ``device_rate_hz``. Written as a ``Devices`` section before ``Trajectories`` with a blank line
        between them, as Nexus does.
    device_rate_hz : float, optional
        Analog rate [Hz]; must be an integer multiple of ``rate_hz`` (the number of Sub Frames).

    Returns
    -------
    Path
        The file written.
    """
    names = list(markers)
    if not names:
        raise ValueError("write_vicon_nexus needs at least one marker")
    arrays = [np.asarray(markers[n], dtype=float) for n in names]
    n_frames = arrays[0].shape[0]
    for n, a in zip(names, arrays):
        if a.shape != (n_frames, 3):
            raise ValueError(f"marker {n!r}: shape {a.shape}, expected ({n_frames}, 3)")
    lines: list[str] = []

    if devices:
        if device_rate_hz is None:
            raise ValueError("device_rate_hz is required with devices")
        sub = device_rate_hz / rate_hz
        if abs(sub - round(sub)) > 1e-9 or round(sub) < 1:
            raise ValueError(f"device_rate_hz {device_rate_hz} is not an integer multiple of rate_hz {rate_hz}")
        sub = int(round(sub))
        names_row: list[str] = []
        labels: list[str] = []
        units: list[str] = []
        cols: list[np.ndarray] = []
        for dev, chans in devices.items():
            for i, (label, (unit, values)) in enumerate(chans.items()):
                names_row.append(dev if i == 0 else "")
                labels.append(label)
                units.append(unit)
                v = np.asarray(values, dtype=float)
                if v.shape != (n_frames * sub,):
                    raise ValueError(f"device {dev!r} channel {label!r}: {v.shape[0]} samples, "
                                     f"expected {n_frames * sub} ({n_frames} frames x {sub} sub frames)")
                cols.append(v)
        lines += _nexus_section_header("Devices", device_rate_hz, names_row, labels, units)
        block = np.column_stack(cols)
        for j in range(n_frames * sub):
            frame, subframe = divmod(j, sub)
            lines.append(f"{frame + first_frame},{subframe}," + ",".join(_nexus_device_number(v) for v in block[j]))
        lines.append("")

    names_row = []
    for n in names:
        names_row += [n, "", ""]
    labels = ["X", "Y", "Z"] * len(names)
    units = ["mm"] * (3 * len(names))
    lines += _nexus_section_header("Trajectories", rate_hz, names_row, labels, units)
    block = np.column_stack(arrays) * 1e3  # m -> mm
    for j in range(n_frames):
        lines.append(f"{j + first_frame},0," + ",".join(nexus_number(v) for v in block[j]))
    return _write_bytes(path, ("\r\n".join(lines) + "\r\n").encode("ascii"))


# --------------------------------------------------------------------------------------------------------------
# accelerometer CSV (docs/model.md §6)
# --------------------------------------------------------------------------------------------------------------
def write_accel_csv(
    path: str | PathLike[str],
    t_s: np.ndarray,
    accel_mps2: np.ndarray,
    *,
    sample_rate_hz: float | None = None,
    metadata: Mapping[str, Any] | None = None,
    gyro_radps: np.ndarray | None = None,
    decimals_g: int = 5,
) -> Path:
    """Write a drop-accelerometer CSV: ``#`` metadata lines, ``t_s,a_x [g],a_y [g],a_z [g]``, values in g.

    Parameters
    ----------
    path : str or PathLike
        Output file.
    t_s : ndarray, shape (n,)
        Sample times [s].
    accel_mps2 : ndarray, shape (n, 3)
        Specific force along the sensor axes [m/s^2] (0 in free fall, +1 g upward at rest).
    sample_rate_hz : float, optional
        Written as the ``sample_rate_hz`` metadata line.
    metadata : mapping, optional
        More ``key: value`` comment lines (device, range, ...).
    gyro_radps : ndarray, shape (n, 3), optional
        Angular rates [rad/s], written as ``g_x [deg/s]`` ... columns.
    decimals_g : int
        Decimals of the g values (5 -> 1e-5 g, finer than a 16-bit ±16 g LSB of 4.9e-4 g).

    Returns
    -------
    Path
        The written file.
    """
    t = np.asarray(t_s, dtype=float)
    a = np.asarray(accel_mps2, dtype=float) / G0
    if a.shape != (t.size, 3):
        raise ValueError(f"accel_mps2 shape {a.shape}, expected ({t.size}, 3)")
    head = ["# suwave_analysis.synth drop accelerometer"]
    if sample_rate_hz is not None:
        head.append(f"# sample_rate_hz: {sample_rate_hz:g}")
    for k, v in (metadata or {}).items():
        head.append(f"# {k}: {v}")
    cols = ["t_s", "a_x [g]", "a_y [g]", "a_z [g]"]
    fmt = f"%.{decimals_g}f"
    blocks = [t[:, None], a]
    fmts = ["%.9f"] + [fmt] * 3  # ns: exact for k / 512 s
    if gyro_radps is not None:
        gy = np.degrees(np.asarray(gyro_radps, dtype=float))
        cols += ["g_x [deg/s]", "g_y [deg/s]", "g_z [deg/s]"]
        blocks.append(gy)
        fmts += ["%.4f"] * 3
    data = np.column_stack(blocks)
    body = _format_rows(data, fmts)
    text = "\n".join(head + [",".join(cols)]) + "\n" + body
    return _write_bytes(path, text.encode("ascii"))


def _format_rows(data: np.ndarray, fmts: Sequence[str], sep: str = ",", eol: str = "\n") -> str:
    row = sep.join(fmts)
    out = [row % tuple(r) for r in data]
    # printf gives "-0.00000" for tiny negatives; normalise so a zero never carries a sign
    return "".join(re.sub(r"(?<![\d.])-(0\.0+)(?![\d])", r"\1", line) + eol for line in out)


# --------------------------------------------------------------------------------------------------------------
# thrust stands
# --------------------------------------------------------------------------------------------------------------
#: the RCbenchmark / Tyto 1580 column layout (the thrust column's unit is chosen by the writer)
RCB_COLUMNS = (
    "Time (s)", "ESC signal (µs)", "Servo 1 (µs)", "Servo 2 (µs)", "Servo 3 (µs)", "AccX (g)", "AccY (g)",
    "AccZ (g)", "Torque (N·m)", "Thrust ({u})", "Voltage (V)", "Current (A)", "Motor Electrical Speed (RPM)",
    "Motor Optical Speed (RPM)", "Electrical Power (W)", "Mechanical Power (W)", "Motor Efficiency (%)",
    "Propeller Mech. Efficiency ({u}/W)", "Overall Efficiency ({u}/W)", "Vibration (g)", "App message",
)
_THRUST_UNITS = {"gf": GF_N, "kgf": GF_N * 1e3, "N": 1.0}


def write_thrust_rcbenchmark(
    path: str | PathLike[str],
    t_s: np.ndarray,
    esc_us: np.ndarray,
    thrust_N: np.ndarray,
    *,
    thrust_unit: str = "gf",
    torque_Nm: np.ndarray | None = None,
    voltage_V: np.ndarray | None = None,
    current_A: np.ndarray | None = None,
    rpm_electrical: np.ndarray | None = None,
    accel_g: np.ndarray | None = None,
    vibration_g: np.ndarray | None = None,
) -> Path:
    """Write a Tyto Robotics / RCbenchmark 1580 CSV export.

    UTF-8 with BOM, LF line ends, the 21 columns of the app and a trailing comma on every row (an empty 22nd
    column), numbers as the app's JavaScript prints them, empty Servo cells and App message.

    Parameters
    ----------
    t_s : ndarray
        Row times [s] (the app's clock; rows come at ~40-100 Hz with jitter).
    esc_us : ndarray
        ESC pulse width [µs] (1000 idle, 2000 full throttle).
    thrust_N : ndarray
        Thrust [N], written in ``thrust_unit`` (``"gf"``, ``"kgf"`` or ``"N"``).
    torque_Nm, voltage_V, current_A, rpm_electrical : ndarray, optional
        Other channels; zeros when absent (as the app writes for a missing sensor). Powers and efficiencies
        are derived from them as the app does.
    accel_g : ndarray, shape (n, 3), optional
        Stand accelerometer [g]; ``vibration_g`` its vibration level [g].
    path : str or PathLike
        The CSV to write.
    thrust_unit : str
        Unit of the thrust column (``gf``, ``kgf``, ``N``, ``lbf``).
    vibration_g : ndarray, optional
        The vibration column [g].

    Returns
    -------
    Path
        The written file.
    """
    if thrust_unit not in _THRUST_UNITS:
        raise ValueError(f"thrust_unit {thrust_unit!r}; expected one of {sorted(_THRUST_UNITS)}")
    t = np.asarray(t_s, dtype=float)
    n = t.size
    z = np.zeros(n)
    thrust = np.asarray(thrust_N, dtype=float) / _THRUST_UNITS[thrust_unit]
    torque = z if torque_Nm is None else np.asarray(torque_Nm, dtype=float)
    volt = z if voltage_V is None else np.asarray(voltage_V, dtype=float)
    curr = z if current_A is None else np.asarray(current_A, dtype=float)
    rpm_e = z if rpm_electrical is None else np.asarray(rpm_electrical, dtype=float)
    acc = np.zeros((n, 3)) if accel_g is None else np.asarray(accel_g, dtype=float)
    vib = z if vibration_g is None else np.asarray(vibration_g, dtype=float)
    p_el = volt * curr
    p_mech = np.abs(torque) * rpm_e * (2 * np.pi / 60.0) / 7.0  # 14-pole motor: mechanical = electrical / 7
    with np.errstate(divide="ignore", invalid="ignore"):
        eff_motor = np.where(p_el > 0, 100.0 * p_mech / p_el, 0.0)
        eff_prop = np.where(p_mech > 0, thrust / p_mech, 0.0)
        eff_all = np.where(p_el > 0, thrust / p_el, 0.0)
    header = ",".join(c.format(u=thrust_unit) for c in RCB_COLUMNS) + ","
    lines = [header]
    for i in range(n):
        cells = [
            js_number(t[i]), js_number(esc_us[i]), "", "", "",
            js_number(acc[i, 0]), js_number(acc[i, 1]), js_number(acc[i, 2]),
            js_number(torque[i]), js_number(thrust[i]), js_number(volt[i]), js_number(curr[i]),
            js_number(rpm_e[i]), "0", js_number(p_el[i]), js_number(p_mech[i]), js_number(eff_motor[i]),
            js_number(eff_prop[i]), js_number(eff_all[i]), js_number(vib[i]), "",
        ]
        lines.append(",".join(cells) + ",")
    return _write_bytes(path, ("\ufeff" + "\n".join(lines) + "\n").encode("utf-8"))


def write_thrust_plain(path: str | PathLike[str], t_s: np.ndarray, command: np.ndarray,
                       thrust_N: np.ndarray) -> Path:
    """Write the plain stand layout ``t_s,command,thrust_N`` (LF, 1e-6 s and 1e-5 N resolution)."""
    data = np.column_stack([np.asarray(t_s, float), np.asarray(command, float), np.asarray(thrust_N, float)])
    text = "t_s,command,thrust_N\n" + _format_rows(data, ["%.6f", "%.4f", "%.5f"])
    return _write_bytes(path, text.encode("ascii"))


# --------------------------------------------------------------------------------------------------------------
# TOML (sidecars, campaign.toml): a small serializer, enough for the sidecar schema
# --------------------------------------------------------------------------------------------------------------
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_str(s: str) -> str:
    # JSON escapes quotes, backslashes and C0 controls as TOML basic strings need; DEL is the one more
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _toml_str(k)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        r = repr(f)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, PathLike):
        return _toml_str(str(v))
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def toml_dumps(doc: Mapping[str, Any]) -> str:
    """Serialise a mapping to TOML: scalars and arrays first, then ``[tables]`` (nested as ``[a.b]``).

    >>> print(toml_dumps({"kind": "impact", "vehicle": {"m": 0.584}, "markers": {"W1": {"u_mm": -30.0}}}))
    kind = "impact"
    <BLANKLINE>
    [vehicle]
    m = 0.584
    <BLANKLINE>
    [markers.W1]
    u_mm = -30.0
    <BLANKLINE>
    """
    out: list[str] = []

    def emit(table: Mapping[str, Any], prefix: tuple[str, ...]) -> None:
        scalars = [(k, v) for k, v in table.items() if not isinstance(v, Mapping) and v is not None]
        tables = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
        if prefix and (scalars or not tables):
            if out:
                out.append("")
            out.append("[" + ".".join(_toml_key(p) for p in prefix) + "]")
        for k, v in scalars:
            out.append(f"{_toml_key(str(k))} = {_toml_value(v)}")
        for k, v in tables:
            emit(v, prefix + (str(k),))

    emit(doc, ())
    return "\n".join(out) + "\n"


def write_toml(path: str | PathLike[str], doc: Mapping[str, Any]) -> Path:
    """Write ``doc`` as a TOML file (UTF-8, LF)."""
    return _write_bytes(path, toml_dumps(doc).encode("utf-8"))


def write_sidecar(data_path: str | PathLike[str], config: Mapping[str, Any]) -> Path:
    """Write the sidecar ``<stem>.toml`` beside ``data_path`` (keys of docs/model.md §6 / apis.md)."""
    data_path = Path(data_path)
    return write_toml(data_path.with_suffix(".toml"), config)


def write_campaign_toml(campaign_dir: str | PathLike[str], config: Mapping[str, Any]) -> Path:
    """Write ``campaign.toml`` (defaults for every trial below ``campaign_dir``)."""
    return write_toml(Path(campaign_dir) / "campaign.toml", config)
