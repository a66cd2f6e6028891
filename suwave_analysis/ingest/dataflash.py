"""ArduPilot DataFlash logs: binary ``.bin`` and text ``.log``.

Binary logs are decoded by the columnar decoder of :mod:`._dataflash_columnar` (values identical to
pymavlink's ``DFReader``, an order of magnitude faster); logs it cannot handle (a message type
redefined mid-log) and text logs go through pymavlink itself, message by message.

Tables
------
One table per message type (``"ATT"``, ``"PARM"``, ...); types with an instance field (``#`` in their
``FMTU`` unit ids, e.g. ``IMU.I``) give one table per instance: ``"IMU[0]"``, ``"IMU[1]"``.
``Recording.messages`` counts records per type name, as pymavlink does (``"IMU": 2692``).

Time
----
``t_s = TimeUS / 1e6`` (boot-relative seconds; old logs: ``TimeMS / 1e3``); the ``TimeUS``/``TimeMS``
column itself is not repeated. In old GPS records ``TimeMS`` is the GPS time of week; their boot time is
their own ``T`` field [ms] (:data:`LEGACY_TIME_FIELDS`), kept as a column too. Records without a time field
(``FMT``, ``UNIT``, old ``PARM``, ``CAM``) take the time of the record before them in the file (the first
time stamp for those at the very start).

Units
-----
From ``FMTU``/``UNIT``/``MULT``: value x multiplier (when the format char has none of its own), then to
SI with :data:`ARDUPILOT_UNITS` (deg -> rad, deg/s -> rad/s, Gauss -> T, us -> s, rpm -> rad/s, ...);
latitude/longitude stay in degrees (unit ``"deg"``). Columns whose unit the log does not declare (old
logs without ``FMTU``) get the units of :data:`LEGACY_FORMATS` when their message has one of the old
formats listed there (keyed by message name and FMT format string: the ArduCopter 3.1-3.3 ``CURR`` logs
battery volts and amps x 100 and the board Vcc in mV as integers, ``NTUN`` logs cm, ``CTUN`` climb rates
cm/s), else those of :data:`LEGACY_UNITS` (ATT/AHR2 angles, IMU, GPS, POS, BARO, RCOU/RCIN, NKF1, MAG,
CURR/BAT of later formats), and otherwise keep the logged value with the unit ``"?"``; text columns have
unit ``""``. Numbers keep their logged numpy type when no conversion applies (float32,
int16, ...); converted ones are float64.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import re
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError
from ..units import UnitError, to_si
from . import _dataflash_columnar as col
from ._flight_common import check_newline_conversion, check_not_empty, collapse_defects, column_from_values, spans
from .registry import register

__all__ = ["ARDUPILOT_UNITS", "LEGACY_UNITS", "LEGACY_FORMATS", "LEGACY_TIME_FIELDS", "DataFlashIngester",
           "read_dataflash", "decode", "decode_pymavlink", "build_recording", "log_defects", "record_times", "is_text_log"]

_D = math.pi / 180.0
#: ArduPilot UNIT label -> (factor to SI, SI unit)
ARDUPILOT_UNITS: dict[str, tuple[float, str]] = {
    "": (1.0, "1"), "instance": (1.0, "1"), "UNKNOWN": (1.0, "?"), "satellites": (1.0, "1"),
    "A": (1.0, "A"), "Ah": (3600.0, "C"), "mAh": (3.6, "C"), "A.s": (1.0, "C"), "deg": (_D, "rad"),
    "degheading": (_D, "rad"), "deg/s": (_D, "rad/s"), "deg/s/s": (_D, "rad/s^2"),
    "deglatitude": (1.0, "deg"), "deglongitude": (1.0, "deg"), "rad": (1.0, "rad"), "rad/s": (1.0, "rad/s"),
    "rad/s/s": (1.0, "rad/s^2"), "m": (1.0, "m"), "m/s": (1.0, "m/s"), "m/s/s": (1.0, "m/s^2"),
    "Gauss": (1e-4, "T"), "mGauss": (1e-7, "T"), "W.s": (1.0, "J"), "W.h": (3600.0, "J"), "Watt": (1.0, "W"),
    "W": (1.0, "W"), "l": (1e-3, "m^3"), "l/s": (1e-3, "m^3/s"), "degC": (1.0, "degC"), "%": (1.0, "%"),
    "s": (1.0, "s"), "us": (1e-6, "s"), "ms": (1e-3, "s"), "N.m": (1.0, "N*m"), "N": (1.0, "N"),
    "rpm": (2.0 * math.pi / 60.0, "rad/s"), "ppm": (1e-6, "1"), "V": (1.0, "V"), "Pa": (1.0, "Pa"),
    "Ohm": (1.0, "Ohm"), "Hz": (1.0, "Hz"), "B": (1.0, "B"), "B/s": (1.0, "B/s"), "kg": (1.0, "kg"),
    "g": (1e-3, "kg"), "m/s/s/s": (1.0, "m/s^3"),
}
#: units of common fields in logs without FMTU (ArduPilot before 3.9); the type name's digits are ignored
LEGACY_UNITS: dict[str, dict[str, str]] = {
    "ATT": {k: "deg" for k in ("DesRoll", "Roll", "DesPitch", "Pitch", "DesYaw", "Yaw")},
    "AHR": {"Roll": "deg", "Pitch": "deg", "Yaw": "deg", "Alt": "m", "Lat": "deglatitude", "Lng": "deglongitude"},
    "IMU": {"GyrX": "rad/s", "GyrY": "rad/s", "GyrZ": "rad/s", "AccX": "m/s/s", "AccY": "m/s/s",
            "AccZ": "m/s/s", "Temp": "degC", "T": "degC"},
    "GPS": {"Lat": "deglatitude", "Lng": "deglongitude", "Alt": "m", "RelAlt": "m", "Spd": "m/s",
            "GCrs": "degheading", "VZ": "m/s", "TimeMS": "ms", "T": "ms"},
    "POS": {"Lat": "deglatitude", "Lng": "deglongitude", "Alt": "m", "RelHomeAlt": "m", "RelOriginAlt": "m"},
    "BARO": {"Alt": "m", "Press": "Pa", "Temp": "degC", "CRt": "m/s"},
    "RCOU": {f"{p}{i}": "us" for p in ("C", "Ch") for i in range(1, 17)},
    "RCIN": {f"{p}{i}": "us" for p in ("C", "Ch") for i in range(1, 17)},
    "NKF": {"Roll": "deg", "Pitch": "deg", "Yaw": "deg", "VN": "m/s", "VE": "m/s", "VD": "m/s", "PN": "m",
            "PE": "m", "PD": "m", "dPD": "m/s"},
    "MAG": {"MagX": "mGauss", "MagY": "mGauss", "MagZ": "mGauss"},
    "CURR": {"Volt": "V", "Curr": "A", "CurrTot": "mAh", "Volt2": "V"},
    "BAT": {"Volt": "V", "VoltR": "V", "Curr": "A", "CurrTot": "mAh", "Temp": "degC"},
}
_CURR_CENTI = {"Volt": ("V", 0.01), "Curr": ("A", 0.01), "Vcc": ("V", 1e-3), "CurrTot": ("mAh", 1.0),
               "Volt2": ("V", 0.01)}
_NTUN_CM = {**{k: ("m", 0.01) for k in ("DPosX", "DPosY", "PosX", "PosY")},
            **{k: ("m/s", 0.01) for k in ("DVelX", "DVelY", "VelX", "VelY")},
            **{k: ("m/s/s", 0.01) for k in ("DAccX", "DAccY")}}
#: message formats from before FMTU/MULT (ArduCopter 3.1-3.3) whose fields are scaled or not in SI, keyed
#: by (message, FMT format string), so that a later format of the same name is not touched:
#: field -> (unit label, multiplier), as FMTU/MULT would declare them. Sources: ArduCopter 3.1 ``Log.pde``
#: (``battery_voltage = voltage() * 100``, ``current_amps = current_amps() * 100``, ``board_voltage`` in mV),
#: 3.2/3.3 ``LogFile``/``DataFlash`` structures (the same fields; ``Volt2`` x 100); inertial navigation in cm.
LEGACY_FORMATS: dict[tuple[str, str], dict[str, tuple[str, float]]] = {
    ("CURR", "hIhhhf"): _CURR_CENTI,        # 3.1: ThrOut,ThrInt,Volt,Curr,Vcc,CurrTot
    ("CURR", "IhIhhhf"): _CURR_CENTI,       # 3.2: TimeMS,ThrOut,ThrInt,Volt,Curr,Vcc,CurrTot
    ("CURR", "IhhhHfh"): _CURR_CENTI,       # 3.3-dev: TimeMS,Throttle,Volt,Curr,Vcc,CurrTot,Volt2
    ("CURR", "QhhhHfh"): _CURR_CENTI,       # 3.3: TimeUS,Throttle,Volt,Curr,Vcc,CurrTot,Volt2
    ("NTUN", "Iffffffffff"): _NTUN_CM,      # 3.1-3.3: TimeMS,DPosX,DPosY,PosX,PosY,DVelX,DVelY,VelX,VelY,DAccX,DAccY
    ("CTUN", "Ihhfffecchh"): {"DCRt": ("m/s", 0.01), "CRt": ("m/s", 0.01)},  # 3.2: climb rates int16 cm/s
    ("CTUN", "Ihhhffecchh"): {"DCRt": ("m/s", 0.01), "CRt": ("m/s", 0.01)},  # 3.3-dev
}
#: GPS records of old logs: ``TimeMS`` is the GPS time of week, the boot time is this field [ms]
LEGACY_TIME_FIELDS: dict[str, tuple[str, float]] = {"GPS": ("T", 1e-3), "GPS2": ("T", 1e-3)}
_OWN_MULT = set("cCeEL")  # format chars that carry their own multiplier (pymavlink ignores MULT then)
_TIME_COLS = ("TimeUS", "TimeMS")


def _si(label: str) -> tuple[float, str]:
    if label in ARDUPILOT_UNITS:
        return ARDUPILOT_UNITS[label]
    try:
        return to_si(1.0, label)
    except (UnitError, KeyError):
        return 1.0, label or "?"


def decode(buf: bytes, only: Callable[[str], bool] | None = None) -> col.DataFlashColumns:
    """Columnar decode of a binary log held in memory (see :func:`._dataflash_columnar.decode_columns`)."""
    return col.decode_columns(buf, only)


def decode_pymavlink(path: Path, text: bool = False) -> col.DataFlashColumns:
    """The same record structure as :func:`decode`, built message by message through pymavlink."""
    from pymavlink import DFReader

    quiet = io.StringIO()  # pymavlink prints its warnings; they become Defects or are irrelevant here
    with contextlib.redirect_stderr(quiet), contextlib.redirect_stdout(quiet):
        reader = DFReader.DFReader_text(str(path)) if text else DFReader.DFReader_binary(str(path))
    per: dict[str, dict[str, list]] = {}
    offs: dict[str, list[int]] = {}
    out = col.DataFlashColumns(size=path.stat().st_size)
    k = 0
    last_off = 0
    with contextlib.redirect_stderr(quiet), contextlib.redirect_stdout(quiet):
        while True:
            m = reader.recv_msg()
            if m is None:
                break
            name = m.get_type()
            fmt = m.fmt
            if name not in out.types:
                out.types[name] = col.DFType(int(fmt.type), name, int(fmt.len), fmt.format, tuple(fmt.columns))
                per[name] = {c: [] for c in fmt.columns}
                offs[name] = []
            cols = per[name]
            for c in cols:
                v = getattr(m, c, None)
                cols[c].append(list(v) if hasattr(v, "tolist") and not isinstance(v, (str, bytes)) else v)
            offs[name].append(k)
            k += 1
            last_off = getattr(reader, "offset", last_off)
        reader.close()
    for name, cols in per.items():
        out.columns[name] = {c: column_from_values(v)[0] for c, v in cols.items()}
        out.offsets[name] = np.asarray(offs[name], dtype=np.int64)
    out.order = np.arange(k, dtype=np.int64)
    if not text and out.size - last_off >= 3 and k:
        out.truncated_at = int(last_off)
    if text:
        _text_losses(path, out)
    # pymavlink reports what it skipped only on stderr: keep it (its index pass repeats the lines)
    for off, nbytes in sorted({(int(o), int(b)) for b, o in _SKIPPED.findall(quiet.getvalue())}):
        out.skipped.append((off, nbytes))
    col.apply_units(out)
    return out


def _text_losses(path: Path, out: col.DataFlashColumns) -> None:
    """Lines of a text log that pymavlink read no message from (per type) and a cut last line."""
    raw = path.read_bytes()
    start = raw.find(b"FMT,")
    lines = raw[max(start, 0):].splitlines()
    per: dict[str, int] = {}
    first_line: dict[str, int] = {}
    base = raw[:max(start, 0)].count(b"\n") + 1
    for i, line in enumerate(lines):
        token = line.split(b",", 1)[0].strip().decode("latin-1")
        if line.strip():
            per[token] = per.get(token, 0) + 1
            first_line.setdefault(token, base + i)
    counts = out.counts
    for token, n in per.items():
        got = counts.get(token, 0)
        if n > got:
            out.text_losses.append((token, n - got, first_line[token]))
    if raw and not raw.endswith(b"\n"):
        out.truncated_at = len(raw) - len(lines[-1]) if lines else 0


_SKIPPED = re.compile(r"Skipped (\d+) bad bytes in log at offset (\d+)")


def record_times(dec: col.DataFlashColumns, t_before: float | None = None) -> dict[str, np.ndarray]:
    """``t_s`` per type, forward-filled in file order for types without a time column.

    Parameters
    ----------
    dec : DataFlashColumns
        The decoded log (its ``columns`` and byte ``offsets`` per type).
    t_before : float, optional
        Time of the record before the buffer [s]: records before the first time stamp take it (default: the
        first time stamp of the buffer, or 0 when there is none).

    Returns
    -------
    dict
        Type name -> time of each record [s] (``TimeUS``/``TimeMS``/legacy GPS time, else forward-filled).
    """
    stamps = {}
    for name, cols in dec.columns.items():
        if "TimeUS" in cols:
            stamps[name] = np.asarray(cols["TimeUS"], dtype=float) / 1e6
        elif "TimeMS" in cols and not ({"Week", "GWk"} & set(cols)):
            stamps[name] = np.asarray(cols["TimeMS"], dtype=float) / 1e3
        elif name in LEGACY_TIME_FIELDS and LEGACY_TIME_FIELDS[name][0] in cols:  # old GPS: its own boot time
            field, factor = LEGACY_TIME_FIELDS[name]
            stamps[name] = np.asarray(cols[field], dtype=float) * factor
    if len(stamps) == len(dec.columns):
        return stamps
    names = list(dec.offsets)
    all_off = np.concatenate([dec.offsets[n] for n in names]) if names else np.zeros(0, np.int64)
    all_t = np.concatenate([stamps.get(n, np.full(dec.offsets[n].size, np.nan)) for n in names]) if names else \
        np.zeros(0)
    order = np.argsort(all_off, kind="stable")
    t_sorted = all_t[order]
    good = np.isfinite(t_sorted)
    if good.any():
        idx = np.where(good, np.arange(t_sorted.size), -1)
        idx = np.maximum.accumulate(idx)
        first = t_sorted[np.argmax(good)] if t_before is None else t_before
        filled = np.where(idx >= 0, t_sorted[np.maximum(idx, 0)], first)
    else:
        filled = np.full(t_sorted.size, 0.0 if t_before is None else t_before)
    t_back = np.empty_like(filled)
    t_back[order] = filled
    out, pos = {}, 0
    for n in names:
        m = dec.offsets[n].size
        out[n] = stamps.get(n, t_back[pos:pos + m])
        pos += m
    return out


def _column_si(dec: col.DataFlashColumns, name: str) -> dict[str, tuple[float, str]]:
    d = dec.types[name]
    uids, mids = dec.units.get(name), dec.mults.get(name)
    out = {}
    index = {c: i for i, c in enumerate(d.columns)}
    old_format = LEGACY_FORMATS.get((name, d.format), {}) if uids is None else {}
    for c, ch in dec.col_formats.get(name, dict(zip(d.columns, d.format))).items():
        i = index.get(c, -1)
        if ch in "nNZ":
            out[c] = (1.0, "")
            continue
        if uids is None or i < 0:
            if c in old_format:
                label, mult = old_format[c]
                factor, unit = _si(label)
                out[c] = (factor * mult, unit)
                continue
            legacy = LEGACY_UNITS.get(name.rstrip("0123456789"), {}).get(c) if uids is None else None
            out[c] = _si(legacy) if legacy else (1.0, "?")
            continue
        label = dec.unit_lookup.get(uids[i], "") if i < len(uids) else ""
        mult = None
        if ch not in _OWN_MULT and mids is not None and i < len(mids):
            mult = dec.mult_lookup.get(mids[i])
        factor, unit = _si(label)
        if mult not in (None, 0.0):
            factor *= mult
        out[c] = (factor, unit)
    return out


def build_recording(path: Path, dec: col.DataFlashColumns, *, fmt_name: str, decoder: str,
                    sha256: str | None = None, t_before: float | None = None) -> Recording:
    """Tables in SI units, counts, spans and defects from a decoded log (or a piece of one: ``t_before``
    is the time of the record before it, for its leading records without a time field)."""
    if not dec.offsets or not any(o.size for o in dec.offsets.values()):
        raise FormatError(path, "byte 0", found="no DataFlash records",
                          expected="records with 0xA3 0x95 headers defined by FMT records")
    times = record_times(dec, t_before)
    params = {}
    if "PARM" in dec.columns and {"Name", "Value"} <= set(dec.columns["PARM"]):
        params = dict(zip(dec.columns["PARM"]["Name"].tolist(), dec.columns["PARM"]["Value"].tolist()))
    texts = [str(s) for s in dec.columns.get("MSG", {}).get("Message", np.zeros(0)).tolist()[:20]]
    tables: dict[str, Table] = {}
    for name in list(dec.columns):
        cols = dec.columns.pop(name)  # the raw columns go as their table is made (peak memory)
        d = dec.types[name]
        si = _column_si(dec, name)
        t = times[name]
        tcol = "TimeUS" if "TimeUS" in cols else (
            "TimeMS" if "TimeMS" in cols and not ({"Week", "GWk"} & set(cols)) else None)
        conv: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for c, v in cols.items():
            if c == tcol:
                continue
            factor, unit = si.get(c, (1.0, "?"))
            if v.dtype.kind in "iuf" and factor != 1.0:
                v = v.astype(float) * factor
            conv[c], units[c] = v, unit
        inst = col.instance_field(dec, name)
        meta = {"type_id": d.type_id, "format": d.format, "message": name}
        if inst is not None and inst in conv:
            keys = conv[inst]
            uniq, first = np.unique(keys, return_index=True)
            for u in uniq[np.argsort(first)]:
                sel = keys == u
                tname = f"{name}[{u.item() if hasattr(u, 'item') else u}]"
                tables[tname] = Table(tname, t[sel], {c: v[sel] for c, v in conv.items()}, units,
                                      {**meta, "instance_field": inst, "instance": u.item()})
        else:
            tables[name] = Table(name, t, conv, units, meta)
    backward = {}
    for tname, tab in tables.items():
        nback = int(np.count_nonzero(np.diff(tab.t_s) < 0))
        if nback:
            backward[tname] = (nback, float(tab.t_s[int(np.argmax(np.diff(tab.t_s) < 0))]))
    meta: dict[str, Any] = {
        "decoder": decoder, "params": params, "spans": spans(tables),
        "skipped_bytes": int(sum(n for _, n in dec.skipped)),
    }
    if texts:
        meta["messages_text"] = texts
    return Recording(path=path, format=fmt_name, tables=tables, sha256=sha256 or sha256_file(path), meta=meta,
                     defects=tuple(collapse_defects(log_defects(backward, dec))), messages=dec.counts)


def log_defects(backward: dict[str, tuple[int, float]], dec: col.DataFlashColumns) -> list[Defect]:
    """The defects of a decoded log: backward time steps, skipped bytes, undecodable types, text lines not
    read and a cut last record.

    Parameters
    ----------
    backward : dict
        Table name -> (number of backward time steps, time of the first [s]).
    dec : DataFlashColumns
        The decoded log (or any object with its ``skipped``, ``undecodable``, ``text_losses`` and
        ``truncated_at`` fields, as the chunked reader's merged gaps).

    Returns
    -------
    list of Defect
    """
    defects = [Defect("non_monotonic", f"{n} backward time steps", channel=tname, t_start_s=t, count=n)
               for tname, (n, t) in backward.items()]
    for off, nbytes in dec.skipped:
        defects.append(Defect("bad_data", f"{nbytes} bytes skipped (no record of a defined type starts there)",
                              location=f"byte {off}", count=int(nbytes)))
    for name, n, off, why in dec.undecodable:
        defects.append(Defect("undecodable", f"{n} {name} records not decoded: {why}", channel=name,
                              location=f"byte {off}", count=n))
    for token, nlost, line in getattr(dec, "text_losses", []):
        defects.append(Defect("bad_data", f"{nlost} {token!r} lines could not be read (lines of this "
                                          f"type start at line {line})", channel=token,
                              location=f"line {line}", count=int(nlost)))
    if dec.truncated_at is not None:
        defects.append(Defect("truncated", "last record cut short by the end of the file",
                              location=f"byte {dec.truncated_at}", count=1))
    return defects


_TEXT_FMT = re.compile(rb"(?:^|\n)\s*FMT,\s*\d+,\s*\d+,")


def is_text_log(head: bytes) -> bool:
    """Whether the first bytes of a file are a DataFlash text log (FMT lines, almost only printable).

    Parameters
    ----------
    head : bytes
        The file's first bytes (its first 4096 bytes are checked for printable characters).

    Returns
    -------
    bool
        True when ``head`` holds an ``FMT`` line and at least 97 % of its first 4096 bytes are printable.
    """
    if not _TEXT_FMT.search(head):
        return False
    sample = head[:4096]
    printable = sum(1 for b in sample if 32 <= b < 127 or b in (9, 10, 13))
    return printable >= 0.97 * len(sample)


def read_dataflash(path: str | Path, *, engine: str = "auto", tables: Callable[[str], bool] | None = None
                   ) -> Recording:
    """Read a DataFlash log (binary or text).

    Parameters
    ----------
    path : str or Path
        The ``.bin`` or ``.log`` file.
    engine : {"auto", "columnar", "pymavlink"}
        ``auto`` uses the columnar decoder for binary logs and falls back to pymavlink where it cannot
        decode; ``pymavlink`` forces message-by-message decoding.
    tables : callable, optional
        ``tables(type_name) -> bool``: the columnar decoder makes tables of these message types only
        (a quick look at a large log: less memory and time); every type is still counted in
        ``Recording.messages``. The pymavlink paths decode everything.

    Returns
    -------
    Recording
        One table per message type (SI), with the log's metadata and defects.
    """
    path = Path(path)
    if tables is not None and path.is_file() and path.stat().st_size > 0:
        # a selective read (a quick look at a possibly large log): map the file rather than copy it; the
        # decoded columns are copies, so the map closes once the recording is built
        import mmap

        try:
            with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
                return _read_buffer(path, mm, engine, tables)
        except (OSError, ValueError):
            pass  # not mappable (a pipe, a special file system): read it whole below
    try:
        buf = path.read_bytes()
    except OSError as exc:
        raise FormatError(path, problem=f"cannot read: {exc.strerror or exc}") from None
    return _read_buffer(path, buf, engine, tables)


def _read_buffer(path: Path, buf: Any, engine: str, tables: Callable[[str], bool] | None) -> Recording:
    """:func:`read_dataflash` on the file's content (``bytes`` or a read-only ``mmap``)."""
    check_not_empty(path, len(buf), "a DataFlash log")
    sha = hashlib.sha256(buf).hexdigest()
    if is_text_log(buf[:65536]):
        try:
            dec = decode_pymavlink(path, text=True)
        except Exception as exc:  # pymavlink's text reader raises whatever a bad line provokes
            raise FormatError(path, "text log", problem=f"pymavlink cannot parse it ({exc})") from None
        return build_recording(path, dec, fmt_name="dataflash", decoder="pymavlink-text", sha256=sha)
    if engine not in ("auto", "columnar", "pymavlink"):
        raise FormatError(path, problem=f"unknown engine {engine!r}", expected="auto, columnar or pymavlink")
    if b"\xa3\x95\x80" in buf[:65536]:  # binary DataFlash (FMT records), not another file forced as one
        check_newline_conversion(path, buf, "a binary DataFlash log")
    if engine != "pymavlink":
        try:
            dec = decode(buf, tables)
            return build_recording(path, dec, fmt_name="dataflash", decoder="columnar", sha256=sha)
        except col.ColumnarUnsupported as exc:
            if engine == "columnar":
                raise FormatError(path, problem=f"columnar decoder cannot decode it: {exc}") from None
    try:
        dec = decode_pymavlink(path)
    except Exception as exc:  # pymavlink raises bare KeyError/struct.error on corrupt FMT records
        raise FormatError(path, problem=f"neither decoder can read it (pymavlink: {type(exc).__name__}: "
                                        f"{exc})", expected="a DataFlash log with consistent FMT records") from None
    return build_recording(path, dec, fmt_name="dataflash", decoder="pymavlink", sha256=sha)


class DataFlashIngester:
    """Registry entry for DataFlash logs (binary and text)."""

    name = "dataflash"
    extensions = (".bin", ".log")

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is an ArduPilot DataFlash log."""
        if head[:3] == b"\xa3\x95\x80":
            return 1.0
        if is_text_log(head):
            return 0.9
        n = head.count(b"\xa3\x95")
        if n >= 8 and b"\xa3\x95\x80" in head:
            return 0.7
        return 0.0

    def read(self, path: Path, *, engine: str = "auto", tables: Callable[[str], bool] | None = None) -> Recording:
        # explicit keywords: campaign.read_recording passes only the sidecar options a reader accepts
        """Read an ArduPilot DataFlash log (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_dataflash(path, engine=engine, tables=tables)


register(DataFlashIngester())
