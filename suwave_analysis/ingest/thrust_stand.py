"""Static thrust-stand exports: Tyto Robotics / RCbenchmark CSVs and the plain ``t_s,command,thrust_N`` layout.

One table ``"thrust"`` with, when present (all SI):

==========================================  ======================  ==========
file column                                 column                  unit
==========================================  ======================  ==========
``Thrust (gf|kgf|N)``, ``thrust_N``         ``thrust``              N
``ESC signal (µs)``, ``esc_us``             ``esc``                 s (pulse width)
``command``, ``throttle``                   ``command``             1
``Torque (N·m)``                            ``torque``              N*m
``Voltage (V)`` / ``Current (A)``           ``voltage`` / ``current``  V / A
``Motor Electrical Speed (RPM)``, ``rpm``   ``speed``               rad/s (electrical, as logged)
``Motor Optical Speed (RPM)``               ``speed_optical``       rad/s
``AccX (g)`` ...                            ``acc_x`` ...           m/s^2
others (power, efficiencies, vibration)     lower-case snake name   SI
==========================================  ======================  ==========

Text columns (``App message``) go to ``meta["app_messages"]``; columns that are empty in every row
(``Servo 1..3``) are dropped and listed in ``meta["empty_columns"]``.

Robustness: UTF-8 with or without BOM, cp1252 (Excel re-saves), CR-only / CRLF / LF line ends, comma or
semicolon delimiters, trailing commas. Time stamps are kept as written but **rows are sorted by time**
(stable) when they are out of order, with a ``"non_monotonic"`` defect naming the first line out of
order; repeated time stamps are kept and reported as ``"duplicate_time"``. A table with no time
column (a processed thrust map) is indexed by sample number (``t_s`` = 0, 1, 2, ...;
``meta["time_axis"] == "sample_index"``) with a ``"no_time"`` defect.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError
from ..units import UnitError, normalise_unit, to_si
from ._csv import detect_delimiter, head_text, read_text, split_line, split_name_unit, to_float
from .timing import clipping_defect
from .registry import register

__all__ = ["ThrustStandIngester", "read_thrust_csv", "COLUMN_MAP"]

#: normalised name (lower case, no unit) -> output column
COLUMN_MAP = {
    "time": "t", "t": "t", "t_s": "t",
    "esc signal": "esc", "esc": "esc", "esc_signal": "esc", "pwm": "esc",
    "command": "command", "throttle": "command", "cmd": "command",
    "thrust": "thrust", "torque": "torque", "voltage": "voltage", "current": "current",
    "motor electrical speed": "speed", "rpm": "speed", "speed": "speed", "motor speed": "speed",
    "motor optical speed": "speed_optical",
    "accx": "acc_x", "accy": "acc_y", "accz": "acc_z",
    "electrical power": "power_electrical", "mechanical power": "power_mechanical",
    "motor efficiency": "motor_efficiency", "propeller mech. efficiency": "propeller_efficiency",
    "overall efficiency": "overall_efficiency", "vibration": "vibration",
}
_DEFAULT_UNITS = {"t": "s", "thrust": "N", "command": "1", "esc": "us", "speed": "rpm", "torque": "N*m",
                  "voltage": "V", "current": "A"}
_TEXT_COLUMNS = {"app message", "message", "comment", "notes"}


def _unit_factor(unit: str, path: Path, where: str) -> tuple[float, str]:
    """Factor to SI and SI unit, including ratios such as ``gf/W``."""
    try:
        return to_si(1.0, normalise_unit(unit))
    except UnitError:
        pass
    if "/" in unit:
        num, _, den = unit.partition("/")
        try:
            fn, sn = to_si(1.0, normalise_unit(num))
            fd, sd = to_si(1.0, normalise_unit(den))
            return fn / fd, f"{sn}/{sd}"
        except UnitError:
            pass
    raise FormatError(path, where, found=f"unit {unit!r}", expected="a known unit (gf, kgf, N, µs, V, A, RPM, ...)")


def _classify(header: list[str], path: Path, line: int) -> list[tuple[str, str, float, str]]:
    """``(role, name, factor, si_unit)`` per header cell; role numeric | text | pad."""
    out = []
    used: set[str] = set()
    for j, cell in enumerate(header):
        if not cell:
            out.append(("pad", f"_pad{j}", 1.0, ""))
            continue
        name, unit = split_name_unit(cell)
        low = re.sub(r"\s+", " ", name.strip().lower())
        if low in _TEXT_COLUMNS:
            out.append(("text", low.replace(" ", "_"), 1.0, ""))
            continue
        m = re.fullmatch(r"servo (\d+)", low)
        key = COLUMN_MAP.get(low) or (f"servo_{m.group(1)}" if m else re.sub(r"[^\w]+", "_", low).strip("_"))
        if key.startswith("servo_") and unit is None:
            unit = "us"
        unit = unit or _DEFAULT_UNITS.get(key, "1")
        factor, si = _unit_factor(unit, path, f"line {line}, column {cell!r}")
        base, k = key, 2
        while key in used:
            key = f"{base}_{k}"
            k += 1
        used.add(key)
        out.append(("numeric", key, factor, si))
    return out


def read_thrust_csv(path: Path, *, thrust_capacity_N: float | None = None, fmt: str = "thrust_stand") -> Recording:
    """Read a thrust-stand CSV into table ``"thrust"`` (see the module docstring).

    Parameters
    ----------
    path : Path  The file (opened read-only).
    thrust_capacity_N : float, optional
        Load-cell capacity [N]; samples at 99.9 % of it or beyond are a ``"clipping"`` defect.
    fmt : str  The format name recorded in the :class:`Recording`.

    Returns
    -------
    Recording  Table ``thrust`` (SI) with the file's metadata and defects.
    """
    path = Path(path)
    text = read_text(path)
    lines = text.lines
    i = 0
    while i < len(lines) and not lines[i].strip(",;\t \ufeff"):
        i += 1
    if i >= len(lines):
        raise FormatError(path, "line 1", found="only blank lines", expected="a header row")
    header_line = i + 1
    head = lines[i].lstrip("\ufeff")
    delim = detect_delimiter(head)
    header = split_line(head, delim)
    if all(_numeric(c) for c in header if c):
        raise FormatError(path, f"line {header_line}", found=f"numbers {head[:40]!r}",
                          expected="a header row such as 'Time (s),ESC signal (µs),Thrust (gf)' or 't_s,command,thrust_N'")
    roles = _classify(header, path, header_line)
    names = [r[1] for r in roles]
    if "thrust" not in names:
        raise FormatError(path, f"line {header_line}", found=f"columns {', '.join(h for h in header if h)[:80]}",
                          expected="a thrust column (Thrust (gf|kgf|N) or thrust_N)")
    decimal_comma = delim == ";" and any(re.fullmatch(r"-?\d+,\d+", c) for line in lines[i + 1:i + 6]
                                         for c in split_line(line, delim))
    ncol = len(header)
    last_required = max(j for j, r in enumerate(roles) if r[0] == "numeric")
    rows: list[list[float]] = []
    line_no: list[int] = []
    messages: list[dict[str, Any]] = []
    for k in range(i + 1, len(lines)):
        line = lines[k]
        if not line.strip(delim + " \t"):
            continue
        cells = split_line(line, delim)
        if len(cells) <= last_required:
            raise FormatError(path, f"line {k + 1}", found=f"{len(cells)} cells",
                              expected=f"{ncol} cells as in the header (truncated row?)")
        if len(cells) > ncol and any(cells[ncol:]):
            raise FormatError(path, f"line {k + 1}", found=f"{len(cells)} cells",
                              expected=f"at most {ncol} cells as in the header")
        row = []
        for j, (role, name, _, _) in enumerate(roles):
            cell = cells[j] if j < len(cells) else ""
            if role == "numeric":
                try:
                    row.append(to_float(cell, decimal_comma))
                except ValueError:
                    raise FormatError(path, f"line {k + 1}, column {header[j]!r}", found=repr(cell[:40]),
                                      expected="a number") from None
            elif role == "text" and cell:
                messages.append({"line": k + 1, "message": cell})
        rows.append(row)
        line_no.append(k + 1)
    if not rows:
        raise FormatError(path, f"line {header_line + 1}", found="no data rows", expected="samples after the header")
    numeric = [r for r in roles if r[0] == "numeric"]
    data = np.array(rows, dtype=float)
    cols = {r[1]: data[:, j] * r[2] if r[2] != 1.0 else data[:, j] for j, r in enumerate(numeric)}
    units = {r[1]: r[3] for r in numeric}
    defects: list[Defect] = []
    meta: dict[str, Any] = {}
    if "t" in cols:
        t = cols.pop("t")
        units.pop("t")
        bad = ~np.isfinite(t)
        if bad.any():
            j = int(np.argmax(bad))
            raise FormatError(path, f"line {line_no[j]}, column {header[names.index('t')]!r}",
                              found="an empty time cell", expected="a time in every row")
        dt = np.diff(t)
        if (dt < 0).any():
            j = int(np.argmax(dt < 0)) + 1
            n_back = int((dt < 0).sum())
            defects.append(Defect("non_monotonic", f"{n_back} row(s) out of time order (first: t = {t[j]:.6g} s "
                                  f"after {t[j - 1]:.6g} s); rows sorted by time", channel="thrust",
                                  location=f"line {line_no[j]}", t_start_s=float(t[j]), count=n_back))
            order = np.argsort(t, kind="stable")
            t = t[order]
            cols = {k2: v[order] for k2, v in cols.items()}
            line_no = [line_no[o] for o in order]
        dup = np.diff(t) == 0
        if dup.any():
            j = int(np.argmax(dup)) + 1
            defects.append(Defect("duplicate_time", f"{int(dup.sum())} repeated time stamp(s), first t = {t[j]:.6g} s;"
                                  " rows kept", channel="thrust", location=f"line {line_no[j]}",
                                  t_start_s=float(t[j]), count=int(dup.sum())))
        meta["time_axis"] = "time"
    else:
        t = np.arange(len(rows), dtype=float)
        meta["time_axis"] = "sample_index"
        defects.append(Defect("no_time", "no time column: t_s is the sample number (0, 1, 2, ...), not seconds",
                              channel="thrust", count=len(rows)))
    empty = [k2 for k2, v in cols.items() if np.isnan(v).all()]
    for k2 in empty:
        cols.pop(k2)
        units.pop(k2)
    if thrust_capacity_N is not None:
        d = clipping_defect(cols["thrust"], t, "thrust/thrust", float(thrust_capacity_N), "N")
        if d is not None:
            defects.append(d)
    meta.update(empty_columns=empty, app_messages=messages[:100],
                source_units={r[1]: split_name_unit(h)[1] for r, h in zip(roles, header) if r[0] == "numeric"})
    table = Table("thrust", t, cols, units, meta)
    rec_meta = {"encoding": text.encoding, "bom": text.bom, "delimiter": delim,
                "newline": {"\r\n": "CRLF", "\r": "CR", "\n": "LF"}[text.newline], "header_line": header_line,
                "rows": len(rows)}
    return Recording(path=path, format=fmt, tables={"thrust": table}, sha256=sha256_file(path), meta=rec_meta,
                     defects=tuple(defects), kind="thrust")


def _numeric(cell: str) -> bool:
    try:
        return not math.isnan(float(cell.replace(",", ".")))
    except ValueError:
        return False


class ThrustStandIngester:
    """Tyto Robotics / RCbenchmark thrust-stand CSV and the plain ``t_s,command,thrust_N`` layout."""

    name = "thrust_stand"
    extensions = (".csv", ".txt")

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is a thrust-stand CSV."""
        lines = head_text(head)
        if not lines:
            return 0.0
        for line in lines[:20]:
            s = line.strip().lstrip("\ufeff")
            if not s.strip(",;\t "):
                continue
            if s.startswith("#"):
                return 0.0
            cells = [split_name_unit(c)[0].strip().lower() for c in split_line(s, detect_delimiter(s))]
            if "thrust" in cells:
                return 0.9 if ("esc signal" in cells or "time" in cells or "command" in cells
                               or "t" in cells) else 0.7
            return 0.0
        return 0.0

    def read(self, path: Path, *, thrust_capacity_N: float | None = None) -> Recording:
        """Read a thrust-stand CSV (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_thrust_csv(path, thrust_capacity_N=thrust_capacity_N, fmt=self.name)


register(ThrustStandIngester())
