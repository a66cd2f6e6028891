"""A columnar decoder of ArduPilot DataFlash binary logs (``.bin``).

pymavlink's ``DFReader`` builds one Python object per record. This decoder instead

1. finds every ``0xA3 0x95`` header with numpy,
2. walks the record chain exactly as ``DFReader._parse_next`` does (a record of a type whose ``FMT``
   has been seen is ``Length`` bytes long; anything else is skipped one byte at a time, i.e. to the
   next header), defining formats as their ``FMT`` records go by,
3. decodes all records of one type at once through a numpy structured dtype built from the format
   characters (``b B h H i I f d n N Z c C e E L M q Q a g``).

The values are exactly pymavlink's (``DFMessage.__getattr__`` with the multiplier applied), kept in
the logged numpy type (int8..uint64, float32/64: ``.item()`` gives pymavlink's Python value, and a
third of the memory of widening everything), ``c C e E`` as float64 divided by 100 and ``L`` by 1e7
(pymavlink divides rather than multiplies, and so does this), strings cut at the first NUL and
decoded as UTF-8 (ISO-8859-1 when that fails), ``a`` as 32 int16. Units are *not* converted here: :mod:`.dataflash` does that.

A type redefined with another format in the middle of a log is decoded record by record with the
FMT in force where each record starts (pymavlink applies the *last* definition to the whole log,
because its index pass runs first; this decoder does better there and says so in the tests). The
records of a type whose FMT format size disagrees with its length are skipped and listed in
``undecodable`` (pymavlink cannot unpack them either).
"""

from __future__ import annotations

import array
import struct
from bisect import bisect_left
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

__all__ = ["FORMAT_CHARS", "DFType", "DataFlashColumns", "ColumnarUnsupported", "decode_columns", "apply_units"]

HEAD1, HEAD2, FMT_ID = 0xA3, 0x95, 0x80

# format char -> (numpy dtype, shape, divisor or None); the divisor is 1/multiplier as pymavlink computes it
FORMAT_CHARS: dict[str, tuple[str, tuple[int, ...], float | None]] = {
    "a": ("<i2", (32,), None), "b": ("i1", (), None), "B": ("u1", (), None), "g": ("<f2", (), None),
    "h": ("<i2", (), None), "H": ("<u2", (), None), "i": ("<i4", (), None), "I": ("<u4", (), None),
    "f": ("<f4", (), None), "n": ("S4", (), None), "N": ("S16", (), None), "Z": ("S64", (), None),
    "c": ("<i2", (), 1 / 0.01), "C": ("<u2", (), 1 / 0.01), "e": ("<i4", (), 1 / 0.01),
    "E": ("<u4", (), 1 / 0.01), "L": ("<i4", (), 1 / 1.0e-7), "d": ("<f8", (), None),
    "M": ("i1", (), None), "q": ("<i8", (), None), "Q": ("<u8", (), None),
}
_FMT_STRUCT = struct.Struct("<BB4s16s64s")


class _Undecodable(Exception):
    """Records of one type that cannot be decoded (their FMT is inconsistent)."""


class ColumnarUnsupported(Exception):
    """The log uses something the columnar decoder does not handle; use pymavlink instead."""


def _null_term(raw: bytes) -> str:
    try:
        s = raw.decode("utf-8")
    except UnicodeDecodeError:
        s = raw.decode("ISO-8859-1")
    i = s.find("\0")
    return s if i < 0 else s[:i]


@dataclass(frozen=True)
class DFType:
    """One message type as its ``FMT`` record defines it."""

    type_id: int
    name: str
    length: int
    format: str
    columns: tuple[str, ...]

    def dtype(self) -> np.dtype:
        return np.dtype([(f"f{i}", FORMAT_CHARS[c][0], FORMAT_CHARS[c][1]) for i, c in enumerate(self.format)])


@dataclass
class DataFlashColumns:
    """Decoded log: raw pymavlink-equal columns per message type, in file order within each type.

    Attributes
    ----------
    types : dict
        Type name -> :class:`DFType`.
    columns : dict
        Type name -> {column: ndarray}; string columns are object arrays of ``str``.
    offsets : dict
        Type name -> byte offsets of its records (int64).
    order : ndarray
        Byte offsets of every decoded record, in file order.
    units, mults : dict
        Type name -> per-column unit id / multiplier id characters from ``FMTU`` (absent when the log
        has no ``FMTU``).
    unit_lookup, mult_lookup : dict
        ``UNIT`` id -> label and ``MULT`` id -> multiplier (rounded to 7 digits as pymavlink does).
    skipped : list of (offset, nbytes)
        Byte ranges that were not part of any record (garbage, unknown types, resyncs).
    truncated_at : int or None
        Offset of a last record cut short by the end of the file.
    """

    size: int
    types: dict[str, DFType] = field(default_factory=dict)
    columns: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    offsets: dict[str, np.ndarray] = field(default_factory=dict)
    order: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    units: dict[str, str] = field(default_factory=dict)
    mults: dict[str, str] = field(default_factory=dict)
    unit_lookup: dict[str, str] = field(default_factory=dict)
    mult_lookup: dict[str, float] = field(default_factory=dict)
    skipped: list[tuple[int, int]] = field(default_factory=list)
    truncated_at: int | None = None
    col_formats: dict[str, dict[str, str]] = field(default_factory=dict)
    text_losses: list[tuple[str, int, int]] = field(default_factory=list)
    undecodable: list[tuple[str, int, int, str]] = field(default_factory=list)  # (type, records, offset, why)  # text logs: (type, lines, first line)

    @property
    def counts(self) -> dict[str, int]:
        return {name: int(off.size) for name, off in self.offsets.items() if off.size}


def _parse_fmt(body: bytes) -> DFType | None:
    """A DFFormat as pymavlink builds it from an FMT body, or None where pymavlink's would raise."""
    ftype, flen, name, fmt, cols = _FMT_STRUCT.unpack(body)
    try:
        fmt_s = _null_term(fmt)
        name_s = _null_term(name)
        cols_s = _null_term(cols)
    except Exception:  # pragma: no cover - decode falls back to latin-1, which never fails
        return None
    if any(c not in FORMAT_CHARS for c in fmt_s):
        return None
    columns = tuple(cols_s.split(",")) if cols_s else ()
    return DFType(ftype, name_s, flen, fmt_s, columns)


_BLOCK = 1 << 23  # bytes per header-search block: the masks stay small however large the log


def _headers(data: np.ndarray) -> np.ndarray:
    """Offsets p with ``data[p:p+2] == A3 95`` and a type byte after them (one block-sized mask at a time)."""
    n = data.size - 2
    parts = []
    for a in range(0, max(n, 0), _BLOCK):
        first = np.flatnonzero(data[a:min(a + _BLOCK, n)] == HEAD1) + a
        parts.append(first[data[first + 1] == HEAD2].astype(np.int64))
    return np.concatenate(parts) if parts else np.zeros(0, np.int64)


def _walk(buf: bytes, data: np.ndarray) -> tuple[list[int], list[int], dict[int, list[tuple[int, DFType]]],
                                               list[tuple[int, int]], int | None]:
    """Follow the record chain; return record offsets, their type ids, FMT definitions, gaps, truncation."""
    n = data.size
    if n < 3:
        return [], [], {}, ([(0, n)] if n else []), None
    cand = _headers(data)
    hdr = cand.tolist()
    tids = data[cand + 2].tolist()
    ncand = len(hdr)
    lens = [0] * 256
    lens[FMT_ID] = 89
    defs: dict[int, list[tuple[int, DFType]]] = {}
    rec_pos: list[int] = []
    rec_tid: list[int] = []
    gaps: list[tuple[int, int]] = []
    truncated = None
    expect = 0  # where the next record should start
    i = 0
    while i < ncand:
        p = hdr[i]
        t = tids[i]
        L = lens[t]
        if L == 0:  # header of a type not defined (yet): pymavlink skips a byte
            i += 1
            continue
        if p + L > n:  # cut short by the end of the file
            truncated = p
            break
        if t == FMT_ID:
            d = _parse_fmt(buf[p + 3: p + 89])
            if d is None:  # pymavlink drops it and rescans after the header
                i += 1
                continue
            defs.setdefault(d.type_id, []).append((p, d))
            lens[d.type_id] = d.length if d.length >= 3 else 0
        if p != expect:
            gaps.append((expect, p - expect))
        rec_pos.append(p)
        rec_tid.append(t)
        expect = q = p + L
        if i + 1 < ncand and hdr[i + 1] == q:
            i += 1
        else:
            i = bisect_left(hdr, q, i + 1)
    end = truncated if truncated is not None else n
    if end > expect:
        gaps.append((expect, end - expect))
    return rec_pos, rec_tid, defs, gaps, truncated


def _fast_walk(buf: bytes, data: np.ndarray) -> tuple[Any, Any, dict[int, list[tuple[int, DFType]]],
                                                    list[tuple[int, int]], int | None]:
    """The chain of :func:`_walk`, found with numpy successor links instead of byte-level Python.

    Every header candidate gets a successor: the first candidate at or after its end when its type is
    defined there (an FMT for it appears earlier), the next candidate otherwise. The chain from the
    first candidate is then a cheap list walk. Formats come from the FMT records found *on* the chain;
    when that set differs from the one assumed (a stray ``A3 95 80`` inside data), it is recomputed.
    """
    n = data.size
    if n < 3:
        return _walk(buf, data)
    cand = _headers(data)
    tids = data[cand + 2]  # uint8: a type id per candidate, a byte each
    nc = cand.size
    fmt_idx = np.flatnonzero((tids == FMT_ID) & (cand + 89 <= n))
    parsed: dict[int, DFType] = {}
    for k in fmt_idx.tolist():
        p = int(cand[k])
        d = _parse_fmt(buf[p + 3: p + 89])
        if d is not None:
            parsed[k] = d
    use = set(parsed)
    for _ in range(6):
        defpos = np.full(256, np.iinfo(np.int64).max, dtype=np.int64)
        lens = np.zeros(256, dtype=np.int64)
        defpos[FMT_ID], lens[FMT_ID] = -1, 89
        distinct: dict[int, set] = {}
        for k in sorted(use):
            d = parsed[k]
            if d.type_id == FMT_ID:
                continue
            distinct.setdefault(d.type_id, set()).add((d.name, d.format, d.columns, d.length))
            if defpos[d.type_id] == np.iinfo(np.int64).max:
                defpos[d.type_id], lens[d.type_id] = cand[k], d.length
        if any(len(v) > 1 for v in distinct.values()) or (lens[lens > 0] < 3).any():
            return _walk(buf, data)  # formats change along the log: walk it the exact way
        ends = lens[tids]
        known = ends > 0
        known &= defpos[tids] < cand
        ends += cand
        succ = np.arange(1, nc + 1, dtype=np.int64)
        kk = np.flatnonzero(known)
        succ[kk] = np.searchsorted(cand, ends[kk], side="left")
        del kk
        trunc = known & (ends > n)
        del ends
        succ[trunc] = nc
        succ_l = array.array("q", succ.tobytes())  # compact, fast to index from Python
        del succ
        path = array.array("q")
        i = 0
        while i < nc:
            path.append(i)
            i = succ_l[i]
        del succ_l
        path_a = np.frombuffer(path, dtype=np.int64)
        rec = path_a[known[path_a]]
        on_fmt = set(rec[tids[rec] == FMT_ID].tolist())
        bad_fmt = on_fmt - set(parsed)
        if bad_fmt:  # an FMT pymavlink rejects is not a record: walk it the exact way
            return _walk(buf, data)
        if on_fmt == use:
            break
        use = on_fmt
    else:
        return _walk(buf, data)
    truncated = None
    if rec.size and trunc[rec[-1]]:
        truncated = int(cand[rec[-1]])
        rec = rec[:-1]
    pos = cand[rec]
    tid = tids[rec].astype(np.int64)
    defs: dict[int, list[tuple[int, DFType]]] = {}
    for k in sorted(use):
        defs.setdefault(parsed[k].type_id, []).append((int(cand[k]), parsed[k]))
    # gaps between records (and before the first / after the last)
    rend = pos + lens[tid]
    starts = np.concatenate(([0], rend))
    stops = np.concatenate((pos, [truncated if truncated is not None else n]))
    g = np.flatnonzero(stops > starts)
    gaps = list(zip(starts[g].tolist(), (stops[g] - starts[g]).tolist()))
    return pos, tid, defs, gaps, truncated  # numpy: Python lists of 40k ints would cost ~1 file size each


def _decode_type(buf: np.ndarray, pos: np.ndarray, d: DFType) -> dict[str, np.ndarray]:
    dt = d.dtype()
    body = d.length - 3
    if dt.itemsize != body:
        # pymavlink fails to unpack every record of this type too (struct size != body length)
        raise _Undecodable(f"format {d.format!r} is {dt.itemsize} bytes but its FMT says {body}")
    rows = np.lib.stride_tricks.sliding_window_view(buf, body)[pos + 3]  # (n, body) copy, no index array
    rec = rows.view(dt).reshape(pos.size)
    cols: dict[str, np.ndarray] = {}
    for i, c in enumerate(d.format):
        if i >= len(d.columns):
            break
        name = d.columns[i]
        raw = rec[f"f{i}"]
        kind, _, div = FORMAT_CHARS[c]
        if c in "nNZ":
            if d.name == "FILE" and c == "Z":
                out = np.empty(raw.size, dtype=object)
                full = rows
                start = dt.fields[f"f{i}"][1]
                for k in range(raw.size):
                    out[k] = bytes(full[k, start:start + 64])
                cols[name] = out
                continue
            uniq, inv = np.unique(raw, return_inverse=True)
            strs = np.array([_null_term(u) for u in uniq.tolist()] + [""], dtype=object)[:-1]
            cols[name] = strs[inv]
        elif div is not None:
            cols[name] = raw.astype(np.float64) / div
        elif c == "g":
            cols[name] = raw.astype(np.float32)  # exact: every half is a float32
        else:  # the logged type itself (int8..uint64, float32/64, int16[32]): same values as pymavlink
            cols[name] = np.ascontiguousarray(raw)
    if len(set(d.columns)) != len(d.columns):
        raise ColumnarUnsupported(f"{d.name}: duplicate column names {d.columns}")
    return cols


#: types always decoded, whatever ``only`` says (units, parameters, modes, events and text messages)
ALWAYS_DECODED = frozenset({"FMT", "FMTU", "UNIT", "MULT", "PARM", "MSG", "MODE", "EV"})


def decode_columns(buf: bytes, only: Callable[[str], bool] | None = None) -> DataFlashColumns:
    """Decode a DataFlash binary log held in memory.

    Parameters
    ----------
    buf : bytes
        The whole file.
    only : callable, optional
        ``only(type_name) -> bool``: decode just these types (and :data:`ALWAYS_DECODED`); the others
        keep their offsets (so :attr:`DataFlashColumns.counts` still counts them) but no columns.

    Returns
    -------
    DataFlashColumns

    Raises
    ------
    ColumnarUnsupported
        When two type ids share a name (pymavlink then decodes the log).
    """
    data = np.frombuffer(buf, dtype=np.uint8)
    rec_pos, rec_tid, defs, gaps, truncated = _fast_walk(buf, data)
    out = DataFlashColumns(size=data.size, skipped=gaps, truncated_at=truncated)
    pos_all = np.asarray(rec_pos, dtype=np.int64)
    tid_all = np.asarray(rec_tid, dtype=np.int64)
    out.order = pos_all
    base_fmt = DFType(FMT_ID, "FMT", 89, "BBnNZ", ("Type", "Length", "Name", "Format", "Columns"))
    if not pos_all.size:
        return out
    order = np.argsort(tid_all, kind="stable")
    tid_sorted = tid_all[order]
    bounds = np.flatnonzero(np.diff(tid_sorted)) + 1
    starts = np.concatenate(([0], bounds))
    ends = np.concatenate((bounds, [tid_sorted.size]))
    for s, e in zip(starts.tolist(), ends.tolist()):
        tid = int(tid_sorted[s])
        pos = pos_all[order[s:e]]
        if tid == FMT_ID:
            segments = [(base_fmt, pos)]
        else:
            versions = defs[tid]
            if len({(v.name, v.format, v.columns, v.length) for _, v in versions}) == 1:
                segments = [(versions[-1][1], pos)]
            else:  # redefined mid-log: each record is decoded with the FMT in force where it starts
                vpos = np.asarray([p for p, _ in versions], dtype=np.int64)
                which = np.searchsorted(vpos, pos, side="right") - 1
                segments = [(versions[k][1], pos[which == k]) for k in np.unique(which).tolist()]
        by_name: dict[str, list[tuple[DFType, np.ndarray]]] = {}
        for d, p in segments:
            by_name.setdefault(d.name, []).append((d, p))
        for name, segs in by_name.items():
            if name in out.types and out.types[name].type_id != tid:
                raise ColumnarUnsupported(f"two type ids share the name {name!r}")
            if only is not None and name not in ALWAYS_DECODED and not only(name):
                out.types[name] = segs[-1][0]
                out.offsets[name] = np.sort(np.concatenate([p for _, p in segs]))
                continue
            try:
                decoded = [(_decode_type(data, p, d), p) for d, p in segs]
            except _Undecodable as exc:
                n = int(sum(p.size for _, p in segs))
                out.undecodable.append((name, n, int(min(p[0] for _, p in segs)), str(exc)))
                continue
            out.types[name] = segs[-1][0]
            fmts = out.col_formats.setdefault(name, {})
            for d, _ in segs:
                fmts.update({c: d.format[i] for i, c in enumerate(d.columns) if i < len(d.format)})
            if len(decoded) == 1:
                out.columns[name], out.offsets[name] = decoded[0]
            else:
                out.columns[name], out.offsets[name] = _merge(decoded)
    apply_units(out)
    return out


def _merge(parts: list[tuple[dict[str, np.ndarray], np.ndarray]]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Concatenate the records of one type decoded under several definitions (union of columns,
    NaN or None where a definition lacks a column), in file order."""
    names: dict[str, None] = {}
    for cols, _ in parts:
        names.update(dict.fromkeys(cols))
    pos = np.concatenate([p for _, p in parts])
    order = np.argsort(pos, kind="stable")
    merged = {}
    for c in names:
        arrs = []
        for cols, p in parts:
            if c in cols:
                arrs.append(cols[c])
            else:
                like = next(cc[c] for cc, _ in parts if c in cc)
                fill = np.full((p.size,) + like.shape[1:], np.nan) if like.dtype.kind in "iuf" else \
                    np.array([None] * p.size, dtype=object)
                arrs.append(fill)
        kinds = {a.dtype.kind for a in arrs}
        if "O" in kinds:
            arrs = [a.astype(object) for a in arrs]
        elif len(kinds) > 1 or any(a.dtype != arrs[0].dtype for a in arrs):
            arrs = [a.astype(np.float64) for a in arrs]
        merged[c] = np.concatenate(arrs)[order]
    return merged, pos[order]


def apply_units(out: DataFlashColumns) -> None:
    """Fill the UNIT/MULT lookups and per-type unit/multiplier ids from FMTU (last one wins)."""
    cols = out.columns
    if "UNIT" in cols and "Id" in cols["UNIT"] and "Label" in cols["UNIT"]:
        for i, lab in zip(cols["UNIT"]["Id"].tolist(), cols["UNIT"]["Label"].tolist()):
            out.unit_lookup[chr(int(i) & 0xFF)] = lab
    if "MULT" in cols and "Id" in cols["MULT"] and "Mult" in cols["MULT"]:
        for i, m in zip(cols["MULT"]["Id"].tolist(), cols["MULT"]["Mult"].tolist()):
            out.mult_lookup[chr(int(i) & 0xFF)] = float("%.7g" % m)
    if "FMTU" in cols and "FmtType" in cols["FMTU"]:
        by_id = {d.type_id: name for name, d in out.types.items()}
        f = cols["FMTU"]
        uids = f.get("UnitIds")
        mids = f.get("MultIds")
        for k, ftype in enumerate(f["FmtType"].tolist()):
            name = by_id.get(int(ftype))
            if name is None:
                continue
            if uids is not None:
                out.units[name] = uids[k]
            if mids is not None:
                out.mults[name] = mids[k]


def instance_field(out: DataFlashColumns, name: str) -> str | None:
    """The instance column of a type (``'#'`` in its FMTU unit ids), as pymavlink finds it."""
    ids = out.units.get(name)
    if not ids:
        return None
    k = ids.find("#")
    cols = out.types[name].columns
    return cols[k] if 0 <= k < len(cols) else None


def field_values(out: DataFlashColumns, name: str, k: int) -> dict[str, Any]:
    """The ``k``-th record of type ``name`` as a dict of Python values (for tests and debugging)."""
    return {c: (v[k].tolist() if isinstance(v[k], np.ndarray) else v[k]) for c, v in out.columns[name].items()}
