"""Reading a binary DataFlash log chunk by chunk, in bounded memory (a quick look at a 100 MB log).

:func:`read_dataflash_chunked` reads the file ``chunk_bytes`` at a time (never mapping or holding it
whole). Each chunk is decoded by the columnar decoder with copies of the definition records seen so far
(``FMT``, ``FMTU``, ``UNIT``, ``MULT``) put in front of it; the copies are dropped again after decoding,
so every record of the file is decoded exactly once, with its file offset. A chunk ends at the last
complete record (a record cut by the chunk's end, or bytes after the last record, start the next chunk),
so the record chain is the one of the whole-file walk. Records without a time field take the time of the
record before them across chunk boundaries too (records before the log's first time stamp wait for it,
so a log without any is held whole). Units are those the log ends with, as the whole-file decode applies
them: when an ``FMTU``/``UNIT``/``MULT`` record in a later chunk changes the units of a type already
decoded, the file is read a second time with the final units. Message counts, parameters, text
messages, spans, the median rates and the defects (backward time steps also across boundaries, skipped
bytes with file offsets, undecodable types, a cut last record) are those of
:func:`~.dataflash.read_dataflash` (tests compare them on every real log and on damaged fixtures).

Each table's rows are merged chunk by chunk by ``reduce(name, kept, new) -> Table``: by default they are
concatenated (the whole-file tables); a caller that needs less, such as the quick look
(:class:`~suwave_analysis.report.decimate.BucketExtremes`), keeps only what it draws, so memory is bounded
by one chunk and what ``reduce`` keeps, not by the file.

A log in which a message type is redefined with another format (rare; the whole-file decoder handles it)
raises :class:`~._dataflash_columnar.ColumnarUnsupported`; callers then read the whole file.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from ..data import Recording, Table
from ..errors import FormatError
from . import _dataflash_columnar as col
from ._flight_common import check_newline_conversion, check_not_empty, collapse_defects
from .dataflash import build_recording, is_text_log, log_defects, read_dataflash, record_times

__all__ = ["read_dataflash_chunked", "read_chunked", "concat_tables", "CHUNK_BYTES"]

CHUNK_BYTES = 16 << 20  #: bytes read and decoded at a time
_DEF_TYPES = ("FMT", "FMTU", "UNIT", "MULT")  # definitions: copied in front of every later chunk

Reduce = Callable[[str, "Table | None", Table], Table]


def concat_tables(name: str, kept: Table | None, new: Table) -> Table:
    """The default ``reduce``: ``kept`` followed by ``new``.

    Parameters
    ----------
    name : str
        The table's name.
    kept : Table or None
        The rows kept from the previous chunks (None at the first chunk).
    new : Table
        This chunk's rows.

    Returns
    -------
    Table
        The columns present in both, units of ``new``, meta of ``kept`` (``new`` itself when ``kept`` is None).
    """
    if kept is None:
        return new
    cols = {c: np.concatenate([np.asarray(kept.columns[c]), np.asarray(v)]) for c, v in new.columns.items()
            if c in kept.columns}
    return Table(name, np.concatenate([kept.t_s, new.t_s]), cols, {c: new.units[c] for c in cols}, dict(kept.meta))


class _Definitions:
    """The definition records seen so far, as the bytes put in front of the next chunk."""

    def __init__(self) -> None:
        self.records: dict[str, dict[Any, bytes]] = {n: {} for n in _DEF_TYPES}

    def prefix(self) -> bytes:
        return b"".join(r for n in _DEF_TYPES for r in self.records[n].values())

    def add(self, buf: bytes, dec: col.DataFlashColumns, shift: int) -> None:
        """The definition records of a chunk (file offset - ``shift`` = position in ``buf``); a type
        redefined with another format raises."""
        for name in _DEF_TYPES:
            if name not in dec.offsets or name not in dec.types:
                continue
            d = dec.types[name]
            timed = d.format and d.columns and d.columns[0] in ("TimeUS", "TimeMS")
            skip = 3 + (np.dtype(col.FORMAT_CHARS[d.format[0]][0]).itemsize if timed else 0)
            for p in (dec.offsets[name] - shift).tolist():
                rec = bytes(buf[p:p + d.length])
                key = rec[3] if name == "FMT" else rec[skip:]  # FMT: its type id; others: content but time
                old = self.records[name].get(key)
                if name == "FMT" and old is not None and old[3:] != rec[3:]:
                    raise col.ColumnarUnsupported(f"message type {key} is redefined at byte {p} of a chunk")
                self.records[name].setdefault(key, rec)


class _Merger:
    """What the whole-file read computes over all records, accumulated chunk by chunk."""

    def __init__(self, reduce: Reduce) -> None:
        self.reduce = reduce
        self.tables: dict[str, Table] = {}
        self.order: dict[str, tuple[int, int]] = {}  # table -> (type id, first seen): the whole-file order
        self.counts: dict[str, int] = {}
        self.type_ids: dict[str, int] = {}
        self.spans: dict[str, dict[str, Any]] = {}
        self.steps: dict[str, dict[float, int]] = {}  # table -> {positive time step: how often}
        self.last_t: dict[str, float] = {}
        self.backward: dict[str, tuple[int, float]] = {}
        self.params: dict[str, Any] = {}
        self.texts: list[str] = []
        self.gaps = col.DataFlashColumns(size=0)  # skipped, undecodable, truncated_at with file offsets

    def add(self, rec: Recording, dec: col.DataFlashColumns) -> None:
        for name, n in rec.messages.items():
            self.counts[name] = self.counts.get(name, 0) + n
            self.type_ids.setdefault(name, dec.types[name].type_id)
        self.params.update(rec.meta.get("params", {}))
        self.texts += list(rec.meta.get("messages_text", []))[:20 - len(self.texts)]
        self.add_gaps(dec)
        for name, tab in rec.tables.items():
            self._table(name, tab)

    def add_gaps(self, dec: col.DataFlashColumns) -> None:
        """A chunk's skipped bytes, undecodable types and cut last record (file offsets)."""
        self.gaps.skipped += dec.skipped
        self.gaps.undecodable += dec.undecodable
        if dec.truncated_at is not None:
            self.gaps.truncated_at = dec.truncated_at

    def _table(self, name: str, tab: Table) -> None:
        t = np.asarray(tab.t_s, float)
        if not t.size:
            return
        self.order.setdefault(name, (int(tab.meta.get("type_id", 0)), len(self.order)))
        prev = self.last_t.get(name)
        joined = np.concatenate(([prev], t)) if prev is not None else t  # the step across the boundary too
        dt = np.diff(joined)
        back = dt < 0
        if back.any():
            n0, t0 = self.backward.get(name, (0, 0.0))
            self.backward[name] = (n0 + int(back.sum()), t0 if n0 else float(joined[int(np.argmax(back))]))
        vals, cnt = np.unique(dt[np.isfinite(dt) & (dt > 0)], return_counts=True)
        steps = self.steps.setdefault(name, {})
        for v, c in zip(vals.tolist(), cnt.tolist()):
            steps[v] = steps.get(v, 0) + c
        sp = self.spans.setdefault(name, {"n": 0, "t0_s": float(t[0]), "t1_s": None})
        sp["n"] += int(t.size)
        sp["t1_s"] = float(t[-1])
        self.last_t[name] = float(t[-1])
        self.tables[name] = self.reduce(name, self.tables.get(name), tab)

    def rates(self) -> dict[str, float | None]:
        """``1 / median step`` per table, exactly as :func:`~suwave_analysis.data.median_step` gives it."""
        out: dict[str, float | None] = {}
        for name, steps in self.steps.items():
            if not steps:
                out[name] = None
                continue
            vals = np.array(sorted(steps))
            cum = np.cumsum([steps[v] for v in vals.tolist()])
            n = int(cum[-1])
            lo, hi = vals[np.searchsorted(cum, (n - 1) // 2 + 1)], vals[np.searchsorted(cum, n // 2 + 1)]
            out[name] = 1.0 / float(np.mean([lo, hi]))
        return out


def _cut(dec: col.DataFlashColumns, size: int, last: bool) -> int:
    """Where the decoded part of a chunk ends: the file's end, or the end of the last complete record."""
    if last:
        return size
    end = dec.truncated_at if dec.truncated_at is not None else size
    if dec.skipped and sum(dec.skipped[-1]) == end:  # bytes after the last record: they start the next chunk
        end = dec.skipped.pop()[0]
    dec.truncated_at = None
    return end


def _drop_prefix(dec: col.DataFlashColumns, n_prefix: int, shift: int) -> None:
    """Remove the records of the definition copies; offsets become file offsets (``+ shift``)."""
    for name in list(dec.offsets):
        off = dec.offsets[name]
        keep = off >= n_prefix
        if not keep.all():
            if name in dec.columns:
                dec.columns[name] = {c: v[keep] for c, v in dec.columns[name].items()}
            off = off[keep]
        if not off.size:
            dec.offsets.pop(name)
            dec.columns.pop(name, None)
            continue
        dec.offsets[name] = off + shift
    dec.skipped = [(o + shift, n) for o, n in dec.skipped if o >= n_prefix]
    dec.undecodable = [(name, n, off + shift, why) for name, n, off, why in dec.undecodable]
    if dec.truncated_at is not None:
        dec.truncated_at += shift


def _last_time(dec: col.DataFlashColumns, t_before: float | None) -> float | None:
    """The time of the chunk's last record (its own, or forward-filled), for the next chunk's leading records."""
    if not dec.offsets:
        return t_before
    times = record_times(dec, float("nan") if t_before is None else t_before)  # NaN: no time stamp so far
    last = max((n for n in times if times[n].size), key=lambda n: int(dec.offsets[n][-1]), default=None)
    if last is None:
        return t_before
    t = float(times[last][-1])
    return t if np.isfinite(t) else t_before


def _chunks(path: Path, only: Callable[[str], bool] | None, chunk_bytes: int, sha: Any = None
            ) -> Iterator[tuple[col.DataFlashColumns, float | None]]:
    """``(decoded chunk with file offsets, time of the record before it)``, chunk after chunk."""
    defs = _Definitions()
    leftover, base, first, t_last = b"", 0, True, None
    with open(path, "rb") as fh:
        while True:
            raw = fh.read(chunk_bytes)
            if sha is not None:
                sha.update(raw)
            if first:
                check_not_empty(path, len(raw), "a DataFlash log")
                if b"\xa3\x95\x80" in raw[:65536]:
                    check_newline_conversion(path, raw, "a binary DataFlash log")
                first = False
            last = len(raw) < chunk_bytes
            prefix = defs.prefix()
            buf = b"".join((prefix, leftover, raw))
            del raw
            if len(buf) == len(prefix):
                return
            dec = col.decode_columns(buf, only)
            end = _cut(dec, len(buf), last)
            _drop_prefix(dec, len(prefix), base - len(prefix))
            t_next = _last_time(dec, t_last)
            if t_next is None and not last:  # no time stamp yet: untimed records wait for the first one
                leftover = buf[len(prefix):]
                continue
            defs.add(buf, dec, base - len(prefix))
            leftover = buf[max(end, len(prefix)):]
            base += max(end, len(prefix)) - len(prefix)
            del buf
            yield dec, t_last
            t_last = t_next
            if last:
                return


class _Units:
    """The ``FMTU``/``UNIT``/``MULT`` state of the log so far, as :func:`~._dataflash_columnar.apply_units`
    builds it for a whole file: definitions in file order, later ones winning, an ``FMTU`` also for a type
    defined after it."""

    def __init__(self) -> None:
        self.names: dict[int, str] = {}
        self.uids: dict[int, str] = {}
        self.mids: dict[int, str] = {}
        self.unit_lookup: dict[str, str] = {}
        self.mult_lookup: dict[str, float] = {}

    def add(self, dec: col.DataFlashColumns) -> None:
        """A chunk's own definition records (the copies in front of it are gone)."""
        self.names.update({d.type_id: n for n, d in dec.types.items()})
        own = col.DataFlashColumns(size=0, columns={n: dec.columns[n] for n in ("UNIT", "MULT") if n in dec.columns})
        col.apply_units(own)
        self.unit_lookup.update(own.unit_lookup)
        self.mult_lookup.update(own.mult_lookup)
        f = dec.columns.get("FMTU", {})
        for k, ftype in enumerate(f.get("FmtType", np.zeros(0)).tolist()):
            if f.get("UnitIds") is not None:
                self.uids[int(ftype)] = f["UnitIds"][k]
            if f.get("MultIds") is not None:
                self.mids[int(ftype)] = f["MultIds"][k]

    def apply(self, dec: col.DataFlashColumns) -> None:
        """Give a chunk this state instead of the one decoded from the chunk and its copies."""
        dec.units = {self.names[i]: u for i, u in self.uids.items() if i in self.names}
        dec.mults = {self.names[i]: m for i, m in self.mids.items() if i in self.names}
        dec.unit_lookup, dec.mult_lookup = dict(self.unit_lookup), dict(self.mult_lookup)

    def signature(self, name: str) -> tuple[Any, ...]:
        """Everything the units of type ``name`` depend on."""
        tid = next((i for i, n in self.names.items() if n == name), None)
        u, m = self.uids.get(tid), self.mids.get(tid)  # type: ignore[arg-type]
        return (u, m, tuple(self.unit_lookup.get(c) for c in u or ""), tuple(self.mult_lookup.get(c) for c in m or ""))


def _merge_chunks(path: Path, tables: Callable[[str], bool] | None, reduce: Reduce, chunk_bytes: int,
                  final: _Units | None) -> tuple[_Merger, str, int, _Units, bool]:
    """One pass: the merged chunks, the sha256, the chunk count, the units state at the end and whether
    every type was decoded with the units the whole log ends with (with ``final`` given, by construction)."""
    merge, sha, units, chunks, used = _Merger(reduce), hashlib.sha256(), _Units(), 0, set()
    for dec, t_before in _chunks(path, tables, chunk_bytes, sha):
        chunks += 1
        units.add(dec)
        (final or units).apply(dec)
        if final is None:
            used |= {(n, units.signature(n)) for n in dec.columns}
        if dec.offsets:
            merge.add(build_recording(path, dec, fmt_name="dataflash", decoder="columnar", sha256="-",
                                      t_before=t_before), dec)
        else:  # no complete record: bytes no record starts at, undecodable types, a cut last record
            merge.add_gaps(dec)
    exact = final is not None or all(units.signature(n) == sig for n, sig in used)
    return merge, sha.hexdigest(), chunks, units, exact


def read_dataflash_chunked(path: str | Path, *, tables: Callable[[str], bool] | None = None,
                           reduce: Reduce | None = None, chunk_bytes: int = CHUNK_BYTES) -> Recording:
    """Read a binary DataFlash log ``chunk_bytes`` at a time.

    Parameters
    ----------
    path : str or Path
        A binary ``.bin`` log.
    tables : callable, optional
        ``tables(type_name) -> bool``: decode only these types (every type is still counted).
    reduce : callable, optional
        ``reduce(table_name, kept, new) -> Table`` merges each chunk's rows of a table into what is kept
        (``kept`` is None for the first); default :func:`concat_tables`, the whole-file tables. When the
        log defines a unit after records it applies to, in a later chunk, the file is read a second time
        with the final units; ``reduce.reset()``, if it has one, is called before.
    chunk_bytes : int
        Bytes read at a time [bytes].

    Returns
    -------
    Recording
        As :func:`~.dataflash.read_dataflash` gives it (tables as ``reduce`` made them); ``meta["spans"]``
        and ``meta["rates_hz"]`` describe the tables as logged, ``meta["chunks"]`` says how many chunks.

    Raises
    ------
    FormatError
        An empty file, one that went through a newline conversion, or one without records.
    ColumnarUnsupported
        A message type redefined with another format, or two type ids sharing a name.
    """
    path = Path(path)
    merge, sha, chunks, units, exact = _merge_chunks(path, tables, reduce or concat_tables, chunk_bytes, None)
    if not exact:  # a unit defined after records it applies to, in a later chunk: again, with the final units
        getattr(reduce, "reset", lambda: None)()  # a reducer with state starts again
        merge, sha, chunks, _, _ = _merge_chunks(path, tables, reduce or concat_tables, chunk_bytes, units)
    if not merge.counts:
        raise FormatError(path, "byte 0", found="no DataFlash records",
                          expected="records with 0xA3 0x95 headers defined by FMT records")
    order = sorted(merge.tables, key=lambda n: merge.order[n])
    out_tables = {n: merge.tables[n] for n in order}
    messages = {n: merge.counts[n] for n in sorted(merge.counts, key=lambda n: merge.type_ids[n])}
    merge.gaps.skipped.sort()
    undecodable: dict[str, tuple[str, int, int, str]] = {}
    for name, n, off, why in merge.gaps.undecodable:  # one entry per type, as the whole-file decode has it
        had = undecodable.get(name)
        undecodable[name] = (name, n + (had[1] if had else 0), had[2] if had else off, had[3] if had else why)
    merge.gaps.undecodable = list(undecodable.values())
    meta: dict[str, Any] = {"decoder": "columnar", "params": merge.params,
                            "spans": {n: merge.spans[n] for n in order},
                            "skipped_bytes": int(sum(n for _, n in merge.gaps.skipped)),
                            "rates_hz": merge.rates(), "chunks": chunks}
    if merge.texts:
        meta["messages_text"] = merge.texts
    backward = {n: merge.backward[n] for n in order if n in merge.backward}
    return Recording(path=path, format="dataflash", tables=out_tables, sha256=sha, meta=meta,
                     defects=tuple(collapse_defects(log_defects(backward, merge.gaps))), messages=messages)


def read_chunked(path: str | Path, *, tables: Callable[[str], bool] | None = None, reduce: Reduce | None = None
                 ) -> Recording:
    """A binary log through :func:`read_dataflash_chunked`; a text log, or a binary one the chunked reader
    cannot follow (a type redefined mid-log), read whole and each table reduced once.

    Parameters
    ----------
    path : str or Path
        The DataFlash log (binary ``.bin`` or text ``.log``).
    tables : callable, optional
        ``tables(name) -> bool``: which message types to keep (default: all).
    reduce : callable, optional
        ``reduce(name, kept, new) -> Table`` merging each chunk's rows into those kept (default: the rows are
        concatenated, :func:`concat_tables`).

    Returns
    -------
    Recording
        Its ``meta["rates_hz"]`` holds the tables' median rates as logged [Hz], before any reduction.
    """
    path = Path(path)
    with open(path, "rb") as fh:
        head = fh.read(65536)
    if b"\xa3\x95\x80" in head and not is_text_log(head):
        try:
            return read_dataflash_chunked(path, tables=tables, reduce=reduce)
        except col.ColumnarUnsupported:
            pass
    rec = read_dataflash(path, tables=tables)
    return replace(rec, tables={n: reduce(n, None, tb) if reduce else tb for n, tb in rec.tables.items()},
                   meta={**rec.meta, "rates_hz": {n: tb.rate_hz for n, tb in rec.tables.items()}})
