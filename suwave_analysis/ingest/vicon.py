"""Vicon Nexus and Vicon Tracker CSV exports.

A Nexus export holds one or more sections, separated by blank lines, each laid out as::

    Trajectories                      <- section title (Trajectories, Devices, Model Outputs, Segments, Joints)
    100                               <- rate [Hz]
    ,,SUWAVE:W1,,,SUWAVE:W2,,,        <- names, each over the columns that follow it
    Frame,Sub Frame,X,Y,Z,X,Y,Z       <- components
    ,,mm,mm,mm,mm,mm,mm               <- units
    1,0,12.5,-3.1,250.0,...           <- data; empty cells are gaps

Tables: ``"trajectories"``, ``"devices"``, ``"model_outputs"``, ``"segments"``, ``"joints"``; columns
``"<name>.<component>"`` with X/Y/Z/RX.../TZ lower-cased (``"SUWAVE:W1.x"``) in SI (mm -> m, deg -> rad).
Axes are Vicon's raw lab axes. Time is ``t_s = ((Frame - 1) * n_sub + Sub Frame) / rate`` so that every
section of one file shares a clock (frame 1 is t = 0); ``n_sub`` is the number of sub frames per frame.
Frames that go backwards or repeat are a :class:`~suwave_analysis.errors.FormatError`. Every gap of a
marker (a frame with any of X, Y, Z empty) becomes a :class:`~suwave_analysis.data.Defect` of kind
``"gap"`` with its time span; ``table.meta["gaps"]`` lists them per marker.

A Vicon Tracker export uses the same layout with one ``Objects`` section (``Global Angle <Obj>:<Obj>``,
``RX..TZ`` in rad and mm) and becomes table ``"objects"`` with columns ``"<Obj>.rx" ... "<Obj>.tz"``.

Comma, semicolon or tab delimiters (decimal commas with semicolons), CRLF/CR/LF, leading blank rows and
trailing padding columns are accepted.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError
from ..units import UnitError, normalise_unit, to_si
from ._csv import detect_delimiter, head_text, parse_numeric_block, parse_numeric_rows, read_text, split_line
from .registry import register

__all__ = ["ViconNexusIngester", "ViconTrackerIngester", "NEXUS_SECTIONS", "read_vicon"]

#: section title -> table name
NEXUS_SECTIONS = {
    "trajectories": "trajectories", "devices": "devices", "model outputs": "model_outputs",
    "segments": "segments", "joints": "joints", "objects": "objects",
}
_LOWER_COMPONENTS = {"x", "y", "z", "rx", "ry", "rz", "tx", "ty", "tz", "x'", "y'", "z'", "x''", "y''", "z''"}
_VICON_UNITS = {"Nmm": "N*mm", "Nm": "N*m", "Nmm/kg": None, "W/kg": None, "Nm/kg": None, "N/kg": None}
_DECIMAL_COMMA = re.compile(r"^-?\d+,\d+(?:[eE][-+]?\d+)?$")


def _first_cell(line: str) -> str:
    return split_line(line, detect_delimiter(line))[0].strip().lower() if line else ""


def _is_blank(line: str) -> bool:
    return not line.strip(",;\t \ufeff")


def _sniff_title(head: bytes) -> str | None:
    lines = head_text(head)
    if not lines:
        return None
    for line in lines[:50]:
        if _is_blank(line):
            continue
        first = _first_cell(line.lstrip("\ufeff"))
        return first if first in NEXUS_SECTIONS else None
    return None


def _column_name(name: str, component: str, section: str) -> str:
    comp = component.strip()
    comp = comp.lower() if comp.lower() in _LOWER_COMPONENTS else comp
    if section == "objects":
        name = name.strip()
        if name.lower().startswith("global angle "):
            name = name[len("global angle "):].strip()
        subj, sep, obj = name.partition(":")
        if sep and subj == obj:
            name = subj
    return f"{name}.{comp}" if name else comp


def _si_unit(unit: str) -> tuple[float, str] | None:
    """Factor and SI unit of a Vicon units-row cell, None when unknown."""
    u = unit.strip()
    if u in _VICON_UNITS:
        u = _VICON_UNITS[u] or ""
        if not u:
            return None
    try:
        key = normalise_unit(u)
    except UnitError:
        return None
    factor, si = to_si(1.0, key)
    return factor, si


def _section_columns(head: list[str], names_row: list[str], units_row: list[str], data: np.ndarray,
                     first_data_col: int, section: str, i_units: int
                     ) -> tuple[list[str], dict[str, np.ndarray], dict[str, str], list[Defect]]:
    """Columns of a section in SI: (owner of each column, columns, units, unit defects)."""
    ncol = len(head)
    # column names: a name applies from its column up to the next name
    owner = [""] * ncol
    current = ""
    for j in range(first_data_col, ncol):
        cell = names_row[j].strip() if j < len(names_row) else ""
        if cell:
            current = cell
        owner[j] = current
    columns: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    defects: list[Defect] = []
    unknown: dict[str, list[str]] = {}
    seen_units: set[str] = set()
    for j in range(first_data_col, ncol):
        comp = head[j].strip() or f"col{j + 1}"
        key = _column_name(owner[j], comp, section)
        if key in columns:
            key = f"{key}#{j + 1}"
        raw_unit = units_row[j].strip() if j < len(units_row) else ""
        conv = _si_unit(raw_unit)
        values = data[:, j]
        if conv is None:
            unknown.setdefault(raw_unit, []).append(key)
            columns[key], units[key] = values, raw_unit
        else:
            factor, si = conv
            columns[key], units[key] = values * factor if factor != 1.0 else values, si
            if section == "trajectories":
                seen_units.add(raw_unit)
    for raw, keys in unknown.items():
        defects.append(Defect("unknown_unit", f"unit {raw!r} of {len(keys)} column(s) not known; values kept "
                              f"unconverted", channel=f"{section}/{keys[0]}", location=f"line {i_units + 1}",
                              count=len(keys)))
    if len(seen_units) > 1:
        defects.append(Defect("mixed_units", f"units row mixes {', '.join(sorted(seen_units))}; each column "
                              "converted to SI from its own unit", channel=section, location=f"line {i_units + 1}"))
    return owner, columns, units, defects


def _parse_section(lines: list[str], start: int, path: Path, delim: str) -> tuple[Table, list[Defect], int]:
    """Parse the section whose title is at ``lines[start]``; returns (table, defects, next line index)."""
    title = split_line(lines[start], delim)[0].strip()
    section = NEXUS_SECTIONS[title.lower()]
    n = len(lines)

    def next_nonblank(i: int, what: str) -> int:
        while i < n and _is_blank(lines[i]):
            i += 1
        if i >= n:
            raise FormatError(path, f"line {i}", found="end of file", expected=f"the {what} row of section {title!r}")
        return i

    i_rate = next_nonblank(start + 1, "rate")
    rate_cell = split_line(lines[i_rate], delim)[0]
    try:
        rate = float(rate_cell.replace(",", "."))
    except ValueError:
        raise FormatError(path, f"line {i_rate + 1}", found=repr(rate_cell[:40]),
                          expected=f"the sample rate [Hz] of section {title!r}") from None
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(path, f"line {i_rate + 1}", found=repr(rate_cell), expected="a positive rate [Hz]")
    i_names = next_nonblank(i_rate + 1, "names")
    names_row = split_line(lines[i_names], delim)
    if names_row and names_row[0].lower() == "frame":  # some exports have no names row
        i_head, names_row = i_names, []
    else:
        i_head = next_nonblank(i_names + 1, "Frame,Sub Frame header")
    head = split_line(lines[i_head], delim)
    if len(head) < 2 or head[0].lower() != "frame":
        raise FormatError(path, f"line {i_head + 1}", found=repr(lines[i_head][:60]),
                          expected=f"the header row 'Frame,Sub Frame,...' of section {title!r}")
    while head and head[-1] == "":
        head.pop()  # trailing padding columns
    has_sub = head[1].lower().replace(" ", "") == "subframe"
    first_data_col = 2 if has_sub else 1
    i_units = i_head + 1
    units_row = split_line(lines[i_units], delim) if i_units < n else []
    if not units_row or units_row[0] not in ("",) or any(_looks_number(c) for c in units_row[first_data_col:]):
        raise FormatError(path, f"line {i_units + 1}", found=repr(lines[i_units][:60]) if i_units < n else "end of file",
                          expected=f"the units row (',,mm,mm,mm,...') of section {title!r}")
    # data block: until a blank line or the next section title
    i_data = i_units + 1
    stop = i_data
    while stop < n and not _is_blank(lines[stop]) and _first_cell(lines[stop]) not in NEXUS_SECTIONS:
        stop += 1
    decimal_comma = delim == ";" and any(
        _DECIMAL_COMMA.match(c) for line in lines[i_data:min(stop, i_data + 5)] for c in split_line(line, delim))
    if decimal_comma:
        data, line_no = parse_numeric_rows(lines, i_data, stop, head, delim, path, decimal_comma=True)
    else:
        data, line_no = parse_numeric_block(lines, i_data, stop, head, delim, path)
    if data.shape[0] == 0:
        raise FormatError(path, f"line {i_data + 1}", found="no data rows", expected=f"frames of section {title!r}")
    frames = data[:, 0]
    sub = data[:, 1] if has_sub else np.zeros_like(frames)
    bad = ~np.isfinite(frames) | ~np.isfinite(sub)
    if bad.any():
        k = int(np.argmax(bad))
        raise FormatError(path, f"line {line_no[k]}", found="an empty Frame or Sub Frame cell",
                          expected="frame numbers in every data row")
    n_sub = int(sub.max()) + 1 if sub.size else 1
    t = ((frames - 1.0) * n_sub + sub) / rate
    dt = np.diff(t)
    if (dt <= 0).any():
        k = int(np.argmax(dt <= 0)) + 1
        raise FormatError(path, f"line {line_no[k]}", found=f"frame {frames[k]:g} sub frame {sub[k]:g} "
                          f"after frame {frames[k - 1]:g} sub frame {sub[k - 1]:g}",
                          expected="frames in increasing order (no repeats)")
    owner, columns, units, defects = _section_columns(head, names_row, units_row, data, first_data_col, section,
                                                      i_units)
    meta: dict[str, Any] = {"section": title, "rate_hz": rate, "sub_frames": n_sub, "first_frame": int(frames[0]),
                            "line": start + 1, "empty_cells": int(np.isnan(data[:, first_data_col:]).sum())}
    groups = [o for o in dict.fromkeys(owner[first_data_col:]) if o]
    if section in ("trajectories", "objects"):
        label = "markers" if section == "trajectories" else "objects"
        meta[label] = [_column_name(g, "x", section)[:-2] for g in groups]
        gaps: dict[str, list[list[float]]] = {}
        for g in meta[label]:
            cols = [columns[c] for c in columns if c.rpartition(".")[0] == g]
            if not cols:
                continue
            missing = np.any(np.isnan(np.vstack(cols)), axis=0)
            spans = _spans(missing)
            if spans:
                gaps[g] = []
            for a, b in spans:
                gaps[g].append([float(t[a]), float(t[b - 1]), b - a])
                defects.append(Defect("gap", f"{g}: {b - a} frame(s) missing, t = {t[a]:.3f}..{t[b - 1]:.3f} s",
                                      channel=f"{section}/{g}", t_start_s=float(t[a]), t_end_s=float(t[b - 1]),
                                      location=f"lines {line_no[a]}-{line_no[b - 1]}", count=b - a))
        meta["gaps"] = gaps
    else:
        meta["devices" if section == "devices" else "names"] = groups
    return Table(section, t, columns, units, meta), defects, stop


def _looks_number(cell: str) -> bool:
    try:
        float(cell.replace(",", "."))
        return True
    except ValueError:
        return False


def _spans(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index spans where ``mask`` is True."""
    if not mask.any():
        return []
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def read_vicon(path: Path, fmt: str) -> Recording:
    """Read every section of a Vicon CSV export (see the module docstring)."""
    path = Path(path)
    text = read_text(path)
    lines = text.lines
    i = 0
    while i < len(lines) and _is_blank(lines[i]):
        i += 1
    if i >= len(lines):
        raise FormatError(path, "line 1", found="only blank lines", expected="a Vicon section title")
    lines[i] = lines[i].lstrip("\ufeff")
    delim = detect_delimiter(lines[i])
    if delim == "," and lines[i].count(",") == 0:  # a bare title: take the delimiter from the header row
        for line in lines[i:i + 10]:
            if line.lower().startswith("frame"):
                delim = detect_delimiter(line)
                break
    tables: dict[str, Table] = {}
    defects: list[Defect] = []
    while i < len(lines):
        if _is_blank(lines[i]):
            i += 1
            continue
        first = split_line(lines[i], delim)[0].strip().lower()
        if first not in NEXUS_SECTIONS:
            raise FormatError(path, f"line {i + 1}", found=repr(lines[i][:60]),
                              expected=f"a section title ({', '.join(t.title() for t in NEXUS_SECTIONS)}) "
                                       "or a blank line")
        table, defs, i = _parse_section(lines, i, path, delim)
        name = table.name
        k = 2
        while name in tables:
            name = f"{table.name}_{k}"
            k += 1
        if name != table.name:
            table = Table(name, table.t_s, table.columns, table.units, table.meta)
        tables[name] = table
        defects.extend(defs)
    first_rate = next(iter(tables.values())).meta["rate_hz"]
    meta = {"sections": [t.meta["section"] for t in tables.values()], "delimiter": delim,
            "encoding": text.encoding, "rate_hz": first_rate}
    return Recording(path=path, format=fmt, tables=tables, sha256=sha256_file(path), meta=meta,
                     defects=tuple(defects), kind="takeoff" if "trajectories" in tables or "objects" in tables else None)


class ViconNexusIngester:
    """Vicon Nexus CSV export (Trajectories, Devices, Model Outputs, Segments, Joints)."""

    name = "vicon_nexus"
    extensions = (".csv",)

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is a Vicon export."""
        title = _sniff_title(head)
        return 0.95 if title is not None and title != "objects" else 0.0

    def read(self, path: Path) -> Recording:
        """Read a Vicon export (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        rec = read_vicon(path, self.name)
        if "objects" in rec.tables and len(rec.tables) == 1:
            return Recording(path=rec.path, format="vicon_tracker", tables=rec.tables, sha256=rec.sha256,
                             meta=rec.meta, defects=rec.defects, kind=rec.kind)
        return rec


class ViconTrackerIngester:
    """Vicon Tracker CSV export (``Objects`` section, RX..TZ per object)."""

    name = "vicon_tracker"
    extensions = (".csv",)

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is a Vicon export."""
        return 0.95 if _sniff_title(head) == "objects" else 0.0

    def read(self, path: Path) -> Recording:
        """Read a Vicon export (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_vicon(path, self.name)


register(ViconNexusIngester())
register(ViconTrackerIngester())
