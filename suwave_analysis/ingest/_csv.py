"""Shared helpers of the text ingesters (Vicon, accelerometer and thrust-stand CSV).

Reading is read-only and never locks the file. Text is decoded as UTF-8 (with or without BOM), then
cp1252 (Excel re-saves), then Latin-1; line ends may be CRLF, LF or CR-only. Binary content (NUL or
other control bytes) is refused with the byte offset. :func:`parse_numeric_rows` turns delimited lines
into a float matrix and names the line and column of the first cell that is not a number.
:func:`split_name_unit` reads column headers such as ``a_x [g]``, ``X (g)``, ``ax_mps2``, ``Time (s)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FormatError, InputError
from ..units import UnitError, normalise_unit

__all__ = [
    "TextFile", "read_text", "decode", "check_binary", "detect_delimiter", "split_line",
    "parse_numeric_rows", "parse_numeric_block", "split_name_unit", "head_text", "parse_metadata_comment", "to_float",
]

_LINE_END = re.compile(r"\r\n|\r|\n")
_BIN_BYTES = re.compile(rb"[\x00-\x08\x0e-\x1f]")


@dataclass(frozen=True)
class TextFile:
    """A decoded text file: its lines (no line ends), encoding, BOM and line-end style."""

    path: Path
    lines: list[str]
    encoding: str
    bom: bool
    newline: str


def check_binary(data: bytes, path: Path, offset: int = 0) -> None:
    """Raise :class:`FormatError` when ``data`` holds control bytes that no CSV has (NUL, ...)."""
    m = _BIN_BYTES.search(data)
    if m:
        pos = offset + m.start()
        raise FormatError(path, f"byte {pos}", found=f"binary byte 0x{data[m.start()]:02x}",
                          expected="text (a CSV export)")


def decode(data: bytes, path: Path) -> tuple[str, str, bool]:
    """Decode bytes; returns ``(text, encoding, had_bom)``. Tries UTF-8, then cp1252, then Latin-1."""
    bom = data.startswith(b"\xef\xbb\xbf")
    if bom:
        data = data[3:]
    try:
        return data.decode("utf-8"), "utf-8", bom
    except UnicodeDecodeError as exc:
        # a head cut inside a multi-byte character is still UTF-8
        if exc.start >= len(data) - 3 and exc.reason == "unexpected end of data":
            return data[: exc.start].decode("utf-8"), "utf-8", bom
    try:
        return data.decode("cp1252"), "cp1252", bom
    except UnicodeDecodeError:
        return data.decode("latin-1"), "latin-1", bom


def _newline(text: str) -> str:
    m = _LINE_END.search(text)
    return m.group(0) if m else "\n"


def read_text(path: Path) -> TextFile:
    """Read a whole text file (read-only), refusing empty or binary files.

    Raises
    ------
    InputError
        The file cannot be opened.
    FormatError
        Empty, or binary content (the message gives the byte offset).
    """
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise InputError(path, problem=f"cannot open: {exc.strerror or exc}") from None
    if not data.strip():
        raise FormatError(path, "byte 0", found="an empty file", expected="a header row and data rows")
    check_binary(data, path)
    text, enc, bom = decode(data, path)
    lines = _LINE_END.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return TextFile(path=path, lines=lines, encoding=enc, bom=bom, newline=_newline(text))


def head_text(head: bytes) -> list[str] | None:
    """Lines of a sniffed head (the last, possibly partial line dropped); None when it looks binary."""
    if _BIN_BYTES.search(head):
        return None
    text, _, _ = decode(head, Path("?"))
    lines = _LINE_END.split(text)
    if len(lines) > 1:
        lines = lines[:-1]
    return lines


def detect_delimiter(line: str) -> str:
    """The delimiter of a header/data line: ``;``, tab or ``,`` (the most frequent; comma on a tie)."""
    counts = {d: line.count(d) for d in (",", ";", "\t")}
    best = max(counts.values())
    if best == 0:
        return ","
    for d in (",", ";", "\t"):
        if counts[d] == best:
            return d
    return ","  # pragma: no cover


def split_line(line: str, delim: str) -> list[str]:
    """Split one line into stripped cells, honouring simple double quotes."""
    if '"' not in line:
        return [c.strip() for c in line.split(delim)]
    import csv

    return [c.strip() for c in next(csv.reader([line], delimiter=delim))]


def to_float(cell: str, decimal_comma: bool = False) -> float:
    """One cell as a float: empty -> NaN; raises ValueError for anything that is not a number."""
    if cell == "":
        return math.nan
    if decimal_comma:
        cell = cell.replace(",", ".")
    return float(cell)


def parse_numeric_rows(
    lines: list[str],
    first: int,
    stop: int,
    names: list[str],
    delim: str,
    path: Path,
    *,
    decimal_comma: bool = False,
    skip_blank: bool = True,
    comment: str | None = None,
) -> tuple[np.ndarray, list[int]]:
    """Parse ``lines[first:stop]`` into an ``(n, len(names))`` float array.

    Cells beyond ``len(names)`` must be empty (trailing padding); empty cells are NaN. Line numbers in
    errors are 1-based file lines.

    Returns
    -------
    values : ndarray
        The numbers.
    line_numbers : list of int
        The 1-based file line of each row.

    Raises
    ------
    FormatError
        A non-numeric cell, a row with too few or too many cells.
    """
    ncol = len(names)
    rows: list[list[float]] = []
    where: list[int] = []
    for i in range(first, stop):
        line = lines[i]
        if skip_blank and not line.strip(delim + " \t"):
            continue
        if comment and line.lstrip().startswith(comment):
            continue
        cells = split_line(line, delim)
        if len(cells) < ncol:
            if any(cells) and len(cells) >= 1:
                missing = names[len(cells):]
                raise FormatError(path, f"line {i + 1}", found=f"{len(cells)} cells",
                                  expected=f"{ncol} cells (missing {', '.join(missing[:3])}"
                                           f"{' ...' if len(missing) > 3 else ''}; truncated row?)")
            continue
        if len(cells) > ncol and any(cells[ncol:]):
            extra = next(j for j in range(ncol, len(cells)) if cells[j])
            raise FormatError(path, f"line {i + 1}, cell {extra + 1}", found=repr(cells[extra][:40]),
                              expected=f"at most {ncol} columns as in the header")
        try:
            rows.append([to_float(c, decimal_comma) for c in cells[:ncol]])
        except ValueError:
            j = next(j for j, c in enumerate(cells[:ncol]) if not _is_number(c, decimal_comma))
            raise FormatError(path, f"line {i + 1}, column {names[j]!r}", found=repr(cells[j][:40]),
                              expected="a number") from None
        where.append(i + 1)
    if not rows:
        return np.empty((0, ncol)), where
    return np.array(rows, dtype=float), where


#: blocks with fewer rows are parsed line by line: importing pyarrow (~0.2 s) costs more than parsing them
ARROW_MIN_ROWS = 20_000
#: files smaller than this are parsed line by line, for the same reason
ARROW_MIN_BYTES = 1 << 20


def parse_numeric_block(lines: list[str], first: int, stop: int, names: list[str], delim: str,
                        path: Path) -> tuple[np.ndarray, list[int]]:
    """Like :func:`parse_numeric_rows` for a block of consecutive non-blank lines, parsed by pyarrow.

    Falls back to :func:`parse_numeric_rows` (which names the bad line and cell) whenever pyarrow refuses
    the block or finds anything in the trailing padding columns.
    """
    ncol = len(names)
    if stop <= first or stop - first < ARROW_MIN_ROWS:  # small blocks: cheaper than importing pyarrow
        return parse_numeric_rows(lines, first, stop, names, delim, path)
    import pyarrow as pa
    import pyarrow.csv as pacsv

    width = len(split_line(lines[first], delim))
    if width < ncol:
        return parse_numeric_rows(lines, first, stop, names, delim, path)
    cols = [f"c{i}" for i in range(width)]
    try:
        tab = pacsv.read_csv(
            pa.py_buffer("\n".join(lines[first:stop]).encode("utf-8")),
            read_options=pacsv.ReadOptions(column_names=cols),
            parse_options=pacsv.ParseOptions(delimiter=delim),
            convert_options=pacsv.ConvertOptions(column_types={c: pa.float64() for c in cols}, null_values=[""],
                                                 strings_can_be_null=False),
            memory_pool=pa.system_memory_pool(),
        )
    except (pa.ArrowException, ValueError, UnicodeEncodeError):  # any refusal: the fallback names the cell
        return parse_numeric_rows(lines, first, stop, names, delim, path)
    if tab.num_rows != stop - first or any(tab.column(j).null_count != tab.num_rows for j in range(ncol, width)):
        return parse_numeric_rows(lines, first, stop, names, delim, path)
    data = np.column_stack([tab.column(j).to_numpy(zero_copy_only=False) for j in range(ncol)])
    return data, list(range(first + 1, stop + 1))


def _is_number(cell: str, decimal_comma: bool) -> bool:
    try:
        to_float(cell, decimal_comma)
        return True
    except ValueError:
        return False


# ---------------------------------------------------------------------------------------------------
# column headers with units

_BRACKET = re.compile(r"^(?P<name>.*?)\s*[\[(](?P<unit>[^\[\]()]*)[\])]\s*$")
#: unit suffixes written into names (``ax_mps2``, ``t_ms``, ``thrust_N``)
_SUFFIX_UNITS = {
    "mps2": "m/s^2", "ms2": "m/s^2", "m_s2": "m/s^2", "g": "g", "mg": "mg", "s": "s", "ms": "ms", "us": "us",
    "µs": "us", "ns": "ns", "dps": "deg/s", "degps": "deg/s", "deg_s": "deg/s", "rads": "rad/s",
    "radps": "rad/s", "rad_s": "rad/s", "n": "N", "gf": "gf", "kgf": "kgf", "nm": "N*m", "v": "V", "a": "A",
    "rpm": "rpm", "mm": "mm", "m": "m", "deg": "deg", "rad": "rad", "hz": "Hz", "pct": "%",
}


def split_name_unit(header: str) -> tuple[str, str | None]:
    """Split a column header into ``(name, unit)``; the unit is normalised, or None when absent.

    >>> split_name_unit("a_x [g]")
    ('a_x', 'g')
    >>> split_name_unit("Time (µs)")
    ('Time', 'us')
    >>> split_name_unit("ax_mps2")
    ('ax', 'm/s^2')
    >>> split_name_unit("count")
    ('count', None)
    """
    h = header.strip().strip('"').strip()
    m = _BRACKET.match(h)
    if m:
        unit = m.group("unit").strip()
        try:
            return m.group("name").strip(), normalise_unit(unit)
        except UnitError:
            return m.group("name").strip(), unit  # kept raw; callers decide
    if "_" in h:
        base, _, suf = h.rpartition("_")
        if base and suf.lower() in _SUFFIX_UNITS and not (len(base) == 1 and suf.lower() in "xyz"):
            return base, _SUFFIX_UNITS[suf.lower()]
    return h, None


_META_PAIR = re.compile(r"^\s*([A-Za-z][\w .\-/]*?)\s*[:=]\s*(.*?)\s*$")


def parse_metadata_comment(line: str) -> dict[str, str]:
    """``# key: value`` (or ``key = value``, several separated by commas) -> ``{key: value}``.

    Keys are lower-cased with spaces and dots turned into underscores (``Num. samples`` ->
    ``num_samples``).
    """
    body = line.lstrip("#").strip()
    out: dict[str, str] = {}
    if not body:
        return out
    whole = _META_PAIR.match(body)
    parts = [p for p in re.split(r",\s+(?=[A-Za-z][\w .\-/]*\s*[:=])", body)] if whole else []
    for part in parts:
        m = _META_PAIR.match(part)
        if m:
            key = re.sub(r"[\s.\-/]+", "_", m.group(1).strip().lower()).strip("_")
            out[key] = m.group(2)
            inner = _META_PAIR.match(m.group(2))  # "Config: data_rate = 2000.0 Hz"
            if inner and "=" in m.group(2) and " " not in inner.group(1).strip():
                out[inner.group(1).strip().lower()] = inner.group(2)
    return out
