"""Helpers shared by the flight-log ingesters (MAVLink, DataFlash, MCAP, ULog).

Column assembly from per-message records, the summary of per-channel time spans, defect lists that
stay readable when a corrupted file produces thousands of them, a common empty-file check and the
detection of binary logs damaged by a text-mode newline conversion.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..data import Defect
from ..errors import FormatError

__all__ = ["MAX_DEFECTS", "check_not_empty", "check_newline_conversion", "collapse_defects", "column_from_values",
           "newline_conversion", "spans"]

MAX_DEFECTS = 50  #: defects of one kind listed one by one; the rest are summarised in one record
CRLF_MIN_LF = 20  #: LF bytes needed before a file can be judged newline-converted
CRLF_MIN_FRACTION = 0.98  #: share of LF bytes preceded by CR that marks a text-mode conversion


def check_not_empty(path: Path, size: int, what: str) -> None:
    """Raise :class:`FormatError` for an empty file (a clear message instead of a parser traceback)."""
    if size == 0:
        raise FormatError(path, "byte 0", found="an empty file", expected=what)


def newline_conversion(buf: bytes | bytearray | memoryview) -> tuple[int, int, int] | None:
    """``(offset of the first CR-LF pair, LF bytes, LF bytes after a CR)`` when ``buf`` looks converted.

    In a binary log 0x0A is an ordinary byte value, preceded by 0x0D about once in 256 times; a text-mode
    copy (``\\n`` -> ``\\r\\n``) puts a CR before every one. At least :data:`CRLF_MIN_LF` LF bytes and
    a share of :data:`CRLF_MIN_FRACTION` after a CR are required (for uniformly random bytes the chance of
    that is below 1e-30). ``None`` when the file does not look converted.
    """
    if not hasattr(buf, "count"):  # a read-only mmap: count block by block, never copying the file
        return _newlines_blocks(buf)
    buf = bytes(buf) if isinstance(buf, memoryview) else buf
    n_lf = buf.count(b"\n")
    if n_lf < CRLF_MIN_LF:
        return None
    n_crlf = buf.count(b"\r\n")  # "\r\n" cannot overlap itself: one count per LF preceded by CR
    if n_crlf < CRLF_MIN_FRACTION * n_lf:
        return None
    return buf.find(b"\r\n"), n_lf, n_crlf


def _newlines_blocks(buf: Any, block: int = 1 << 23) -> tuple[int, int, int] | None:
    """:func:`newline_conversion` of a buffer without ``bytes`` methods (an ``mmap``), in blocks."""
    import numpy as np

    data = np.frombuffer(buf, dtype=np.uint8)
    n_lf = n_crlf = 0
    first = -1
    for a in range(0, data.size, block):
        d = data[a:min(a + block + 1, data.size)]  # one byte of overlap: a CR-LF across the boundary
        n_lf += int(np.count_nonzero(d[:block] == 10))
        pair = np.flatnonzero((d[:-1] == 13) & (d[1:] == 10))
        n_crlf += int(pair.size)
        if first < 0 and pair.size:
            first = a + int(pair[0])
    del data
    if n_lf < CRLF_MIN_LF or n_crlf < CRLF_MIN_FRACTION * n_lf:
        return None
    return first, n_lf, n_crlf


def check_newline_conversion(path: Path, buf: bytes | bytearray | memoryview, what: str) -> None:
    """Raise :class:`FormatError` when ``buf`` (the whole file) went through a text-mode newline conversion.

    Parameters
    ----------
    path : Path
        The file, named in the error.
    buf : bytes
        Its content.
    what : str
        What the file should be (``"a binary DataFlash log"``), for the ``expected`` part of the message.
    """
    hit = newline_conversion(buf)
    if hit is None:
        return
    off, n_lf, n_crlf = hit
    raise FormatError(
        path, f"byte {off}",
        found=f"a CR-LF pair; every LF preceded by CR ({n_crlf} of {n_lf} LF bytes): the file went through "
              f"a text-mode newline conversion",
        expected=f"{what}, in which 0x0A is an ordinary byte (copy the original again in binary mode)")


def collapse_defects(defects: Iterable[Defect], limit: int = MAX_DEFECTS) -> list[Defect]:
    """Keep the first ``limit`` defects of each kind and summarise the rest in one record per kind.

    Nothing is lost silently: the summary record says how many more there were, and where the first
    one of them was.
    """
    out: list[Defect] = []
    extra: dict[str, list[Defect]] = {}
    seen: dict[str, int] = {}
    for d in defects:
        n = seen.get(d.kind, 0)
        seen[d.kind] = n + 1
        if n < limit:
            out.append(d)
        else:
            extra.setdefault(d.kind, []).append(d)
    for kind, rest in extra.items():
        out.append(Defect(
            kind, f"{len(rest)} more {kind} defects not listed (first at {rest[0].location}), "
                  f"{sum(r.count for r in rest)} records/bytes in all",
            location=rest[0].location, count=sum(r.count for r in rest), merged=sum(r.merged for r in rest),
        ))
    return out


def column_from_values(values: Sequence[Any]) -> tuple[np.ndarray, bool]:
    """Turn a list of per-message field values into one column.

    Returns ``(array, numeric)``: numbers become float64 (int64 when every value is an int that
    fits), lists/tuples of numbers become 2-D float columns (ragged ones are NaN padded), anything
    else stays an object column.
    """
    if not values:
        return np.zeros(0), True
    first = values[0]
    if isinstance(first, bool) or isinstance(first, (int, np.integer)):
        if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
            try:
                return np.asarray(values, dtype=np.int64), True
            except OverflowError:
                return np.asarray(values, dtype=float), True
    if isinstance(first, (int, float, np.integer, np.floating)) and not isinstance(first, bool):
        try:
            return np.asarray(values, dtype=float), True
        except (TypeError, ValueError):
            pass
    if isinstance(first, (list, tuple, np.ndarray)) and not isinstance(first, (str, bytes)):
        try:
            lens = {len(v) for v in values}
            if len(lens) == 1:
                arr = np.asarray(values, dtype=float)
                if arr.ndim == 2:
                    return arr, True
            else:
                width = max(lens)
                arr = np.full((len(values), width), np.nan)
                for i, v in enumerate(values):
                    arr[i, : len(v)] = np.asarray(v, dtype=float)
                return arr, True
        except (TypeError, ValueError):
            pass
    obj = np.empty(len(values), dtype=object)
    obj[:] = list(values)
    return obj, False


def spans(tables: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Per table: rows, first and last time stamp [s] (``Recording.meta["spans"]``)."""
    out = {}
    for name, tab in tables.items():
        t = tab.t_s
        out[name] = {"n": int(t.size), "t0_s": float(t[0]) if t.size else None,
                     "t1_s": float(t[-1]) if t.size else None}
    return out
