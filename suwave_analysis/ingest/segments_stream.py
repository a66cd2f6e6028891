"""Segmenting a long binary DataFlash log in bounded memory: chunk by chunk.

:func:`stream_segments` reads the file in chunks of ``chunk_bytes``, each decoded by the columnar decoder
with the definitions seen so far (``FMT``, ``FMTU``, ``UNIT``, ``MULT`` and the last batch-sampler headers)
put in front of it, and mapped to the standard tables (:func:`~.channels.map_channels`). The accelerometer
is kept only over a short carry (the last ``CARRY_S`` seconds, or back to an unfinished fall) and over the
dives found; the slow standard tables (velocity, throttle, mode, ...: tens of Hz) are kept whole. The
dives are those :func:`~.segments.find_dives` finds on the carry plus the new chunk, so the segments are
the ones the whole-file path gives (a test compares them). Memory is bounded by the chunk, the carry and
the segments themselves, not by the file.

Defects with byte offsets are not carried over from the chunks (``suwave ingest`` on the whole file
reports them).
"""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..data import Recording, Table
from ..errors import FormatError
from . import _dataflash_columnar as col
from .channels import STANDARD_TABLES, map_channels
from .segments import POST_ENTRY_S, PRE_FALL_S, Segment, runs, impact_info, find_dives, find_segments, FREE_FALL_MPS2

__all__ = ["stream_segments", "STREAM_MIN_BYTES", "CHUNK_BYTES", "CARRY_S"]

STREAM_MIN_BYTES = 32 << 20  #: binary DataFlash logs from this size on are segmented chunk by chunk [bytes]
CHUNK_BYTES = 16 << 20  #: bytes decoded at a time
CARRY_S = 3.0  #: accelerometer seconds carried from one chunk to the next [s]
_DEF_TYPES = ("FMT", "FMTU", "UNIT", "MULT")


def _concat(a: Table | None, b: Table) -> Table:
    if a is None or not len(a):
        return b
    cols = {c: np.concatenate([np.asarray(a.columns[c]), np.asarray(b.columns[c])]) for c in b.columns
            if c in a.columns}
    return Table(b.name, np.concatenate([a.t_s, b.t_s]), cols, {c: b.units[c] for c in cols}, dict(b.meta))


def _slice(tab: Table, t0: float, t1: float = np.inf) -> Table:
    t = np.asarray(tab.t_s)
    i, j = int(np.searchsorted(t, t0, "left")), int(np.searchsorted(t, t1, "right"))
    return Table(tab.name, t[i:j], {c: np.asarray(v)[i:j] for c, v in tab.columns.items()}, dict(tab.units),
                 dict(tab.meta))


def _definitions(buf: bytes, dec: col.DataFlashColumns, prev: dict[int, bytes]) -> dict[int, bytes]:
    """Definition records (and the last ISBH headers) of a decoded buffer, by byte offset order."""
    out = dict(prev)
    base = max(out) + 1 if out else 0
    for name in (*_DEF_TYPES, "ISBH"):
        if name not in dec.offsets or name not in dec.types:
            continue
        length = dec.types[name].length
        pos = dec.offsets[name] if name != "ISBH" else dec.offsets[name][-4:]
        for p in pos.tolist():
            rec = bytes(buf[p:p + length])
            if rec not in out.values():
                out[base] = rec
                base += 1
    return out


def stream_segments(path: str | Path, log: str, channels: Mapping[str, Any] | None = None, *,
                    where: str = "channels", accel_range_g: float | None = None, clock_offset_s: float = 0.0,
                    chunk_bytes: int = CHUNK_BYTES) -> tuple[list[Segment], Recording]:
    """The segments of a binary DataFlash log, read chunk by chunk.

    Returns
    -------
    segments : list of Segment
    recording : Recording
        The slow standard tables whole and the accelerometer over the segments' windows only (enough
        to crop every segment's trial from it).
    """
    from .dataflash import build_recording

    path = Path(path)
    sha = hashlib.sha256()
    defs: dict[int, bytes] = {}
    slow: dict[str, Table] = {}
    carry: Table | None = None
    kept: list[Table] = []
    dives: list[tuple[float, float]] = []
    sources: dict[str, Any] = {}
    fmt_meta: dict[str, Any] = {}
    leftover = b""
    span = [np.inf, -np.inf]  # first and last accelerometer time of the log
    with open(path, "rb") as fh:
        while True:
            raw = fh.read(chunk_bytes)
            sha.update(raw)
            last = len(raw) < chunk_bytes
            data = leftover + raw
            if not data:
                break
            prefix = b"".join(defs[k] for k in sorted(defs))
            buf = prefix + data
            dec = col.decode_columns(buf)
            end = dec.truncated_at if (dec.truncated_at is not None and not last) else len(buf)
            leftover = buf[max(end, len(prefix)):]
            defs = _definitions(buf, dec, defs)
            try:
                rec = build_recording(path, dec, fmt_name="dataflash", decoder="columnar", sha256="")
            except FormatError:  # a chunk without data records
                rec = None
            if rec is not None:
                if clock_offset_s:
                    from ..data import shift_clock

                    rec = shift_clock(rec, clock_offset_s)
                rec = map_channels(rec, channels, where=where, accel_range_g=accel_range_g)
                sources.update(rec.meta.get("channel_sources", {}))
                fmt_meta = {"format_version": rec.meta.get("format_version")}
                for name in STANDARD_TABLES:
                    if name in rec.tables and name != "accel":
                        slow[name] = _concat(slow.get(name), rec.tables[name])
                if "accel" in rec.tables and len(rec.tables["accel"]):
                    carry = _concat(carry, rec.tables["accel"])
                    span[0] = min(span[0], float(rec.tables["accel"].t_s[0]))
                    span[1] = max(span[1], float(rec.tables["accel"].t_s[-1]))
            if carry is not None and len(carry) > 10:
                carry, new = _scan(carry, dives, final=last and not leftover)
                kept.extend(new)
            if last and not leftover:
                break
            if last and len(leftover) == len(data):  # nothing decodable is left
                break
    tables = dict(slow)
    if kept:
        acc = kept[0]
        for k in kept[1:]:
            acc = _concat(acc, k)
        t = np.asarray(acc.t_s)
        _, first = np.unique(t, return_index=True)  # windows of neighbouring dives overlap
        tables["accel"] = Table("accel", t[first], {c: np.asarray(v)[first] for c, v in acc.columns.items()},
                                dict(acc.units), dict(acc.meta))
    light = Recording(path=path, format="dataflash", tables=tables, sha256=sha.hexdigest(),
                      meta={"channel_sources": sources, "streamed": True, **fmt_meta})
    segs = _dive_segments(light, log, dives, span)
    segs += [s for s in find_segments(replace(light, tables=slow), log) if s.kind != "impact"]
    return segs, light


def _scan(carry: Table, dives: list[tuple[float, float]], final: bool) -> tuple[Table, list[Table]]:
    """Find the finished dives in ``carry``; return the new carry and the accel kept around new dives."""
    t = np.asarray(carry.t_s, float)
    mag = np.sqrt(sum(np.square(np.asarray(carry.columns[c], float)) for c in ("a_x", "a_y", "a_z")))
    t_end = float(t[-1])
    new: list[Table] = []
    cut = t_end - CARRY_S
    last_done = dives[-1][0] if dives else -np.inf
    for t_rel, t_ent in find_dives(t, mag):
        if t_rel <= last_done + 1e-9:
            continue
        if not final and t_ent + POST_ENTRY_S > t_end:
            cut = min(cut, t_rel - PRE_FALL_S)  # not finished: keep it for the next chunk
            break
        dives.append((t_rel, t_ent))
        last_done = t_rel
        new.append(_slice(carry, t_rel - PRE_FALL_S, t_ent + POST_ENTRY_S))
    low = mag < FREE_FALL_MPS2
    if low.size and low[-1]:  # a fall runs into the next chunk
        a, _ = runs(low)
        cut = min(cut, float(t[a[-1]]) - PRE_FALL_S)
    return _slice(carry, cut), new


def _dive_segments(rec: Recording, log: str, dives: list[tuple[float, float]], span: list[float]) -> list[Segment]:
    """The impact segments with the windows of :func:`~.segments.find_segments` (neighbours clip them)."""
    out = []
    for i, (t_rel, t_ent) in enumerate(dives):
        lo = t_rel - PRE_FALL_S if i == 0 else max(t_rel - PRE_FALL_S, 0.5 * (dives[i - 1][1] + t_rel))
        hi = t_ent + POST_ENTRY_S if i + 1 == len(dives) else min(t_ent + POST_ENTRY_S, dives[i + 1][0] - 0.05)
        lo, hi = max(lo, span[0]), min(hi, span[1])
        info = impact_info(rec, t_rel, t_ent)
        out.append(Segment(log, "impact", i + 1, lo, hi, t_rel, info))
    return out
