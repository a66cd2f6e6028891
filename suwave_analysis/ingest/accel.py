"""Accelerometer drop CSVs (docs/model.md §6) and PicoQuake IMU exports.

Layout::

    # sample_rate_hz: 512          <- optional '#' comment lines; 'key: value' pairs become metadata
    # accel_range_g: 16
    t_s,a_x [g],a_y [g],a_z [g]    <- one header row; units in brackets, parentheses or a suffix
    0.000,0.01,-0.02,0.00
    ...

A LabVIEW-style export is read too: ``Key - value`` preamble lines (``Sampling Frequency - 5000``) are
metadata like comments, and a row of units under the names (``s<TAB>g<TAB>g<TAB>g``) gives each column
its unit; numbers such as ``2.44141E-3`` are ordinary floats. ``Sampling Frequency`` is the declared rate.

* Time column: ``t``, ``time``, ``t_s``, ``Time (s)``, ``t_ms``, ``time [us]``, ``Time (µs)``, ... (no unit =
  seconds). With no time column, a ``count``/``sample``/``index`` column or the row number is divided by
  the rate: the ``sample_rate_hz`` read option (sidecar key), else a rate in the comments
  (``sample_rate_hz``, ``sample_rate``, ``data_rate``, ``rate_hz``, ``fs``, ``sampling_frequency``).
* Axis columns: ``a_x``, ``ax``, ``acc_x``, ``AccX``, ``X`` ... -> ``"a_x","a_y","a_z"`` [m/s^2] (specific
  force, as measured; an enDAQ-style ``X (100g)`` is in g and declares a 100 g range); ``g_x``, ``gx``,
  ``gyro_x``, ``wx`` ... -> ``"g_x","g_y","g_z"`` [rad/s]. The
  unit decides when the name does not (``X (g)`` is an acceleration, ``X (deg/s)`` a rate). Columns with
  no unit take ``accel_unit``/``gyro_unit`` from the comments; a PicoQuake export is in g and deg/s.
  Other columns are kept (lower-cased names) in SI.
* Time stamps must increase strictly: a repeated or decreasing time stamp is a FormatError naming the
  line (integrating a drop needs a clean clock). Rate mismatch, dropouts, jitter and clipping are
  :class:`~suwave_analysis.data.Defect` s (thresholds in :mod:`.timing`).

The numeric body is parsed with ``pyarrow.csv`` straight from a read-only memory map; any file that
it refuses is re-read by a line-by-line parser that names the line and column of the bad cell.
"""

from __future__ import annotations

import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError, InputError
from ..units import UnitError, normalise_unit, parse_quantity, to_si
from ._csv import (ARROW_MIN_BYTES, check_binary, decode, detect_delimiter, head_text, parse_metadata_comment,
                   parse_numeric_rows, read_text, split_line, split_name_unit)
from .timing import check_increasing, clipping_defect, clock_defects
from .registry import register

__all__ = ["AccelCsvIngester", "read_accel_csv", "classify_columns"]

_ACCEL_UNITS = {"g", "mg", "m/s^2", "mm/s^2", "cm/s^2"}
_RATE_UNITS = {"deg/s", "rad/s", "mrad/s", "rpm", "cdeg/s"}
_TIME_UNITS = {"s", "ms", "us", "ns", "min"}
_AXIS = re.compile(r"^(?P<pre>[a-z]*?)[ _\-.]*(?P<axis>[xyz])$")
_ACCEL_PREFIX = {"", "a", "acc", "accel", "acceleration", "accelerometer", "f", "sf"}
_GYRO_PREFIX = {"g", "gyr", "gyro", "gyroscope", "w", "omega", "rot", "rotation", "angvel", "ang_vel", "rate"}
_TIME_NAMES = {"t", "time", "timestamp", "time_stamp", "elapsed", "elapsed_time", "seconds"}
_COUNT_NAMES = {"count", "sample", "samples", "index", "idx", "n", "sample_index", "sample_number", "frame"}
_RATE_KEYS = ("sample_rate_hz", "sample_rate", "data_rate", "rate_hz", "rate", "fs", "sampling_rate",
              "sampling_frequency", "sample_frequency", "sampling_freq")
#: a LabVIEW-style preamble line ``Sampling Frequency - 5000`` (no delimiter in it): metadata, like a comment
_DASH_META = re.compile(r"^(?P<key>[A-Za-z][^\t,;:=]*?)\s+-\s+(?P<value>\S[^\t]*)$")
_HEAD_LIMIT = 1 << 18  # bytes searched for the header
_CHUNK = 4 << 20  # bytes parsed per pyarrow call: bounds the working memory (bench_ingest_lab.py)
_BLOCK_SIZE = 1 << 19  # pyarrow block within a chunk (one per thread)
_USE_THREADS = True


def _norm(name: str) -> str:
    return re.sub(r"\s+", "_", name.strip().lower())


def classify_columns(header: list[str], meta: dict[str, str], picoquake: bool, path: Path,
                     line: int) -> list[tuple[str, str, str, str | None]]:
    """Map header cells to ``(role, output name, source unit, raw header)``.

    role is ``"time"``, ``"count"``, ``"accel"``, ``"gyro"``, ``"other"`` or ``"pad"`` (an empty
    trailing header cell). Raises :class:`FormatError` for a unit that is unknown or does not fit.
    """
    out: list[tuple[str, str, str, str | None]] = []
    accel_default = meta.get("accel_unit") or meta.get("acc_unit") or meta.get("units")
    gyro_default = meta.get("gyro_unit")
    if picoquake:
        accel_default, gyro_default = accel_default or "g", gyro_default or "deg/s"
    used: set[str] = set()
    for cell in header:
        if cell == "":
            out.append(("pad", "", "", None))
            continue
        name, unit = split_name_unit(cell)
        low = _norm(name)
        if unit is not None and re.fullmatch(r"\d+(?:\.\d+)?\s*g", unit):
            unit = "g"  # enDAQ-style "X (100g)": values in g from a 100 g sensor
        if unit is not None and unit not in _ACCEL_UNITS | _RATE_UNITS | _TIME_UNITS:
            try:
                unit = normalise_unit(unit)
            except UnitError:
                raise FormatError(path, f"line {line}, column {cell!r}", found=f"unit {unit!r}",
                                  expected="a known unit (g or m/s^2 for accelerations, s/ms/us for time)") from None
        m = _AXIS.match(low.replace("_", "")) or _AXIS.match(low)
        if low in _TIME_NAMES or (low.startswith("time") and unit in _TIME_UNITS) or (low == "t" and unit):
            role, out_name = "time", "t"
            unit = unit or "s"
            if unit not in _TIME_UNITS:
                raise FormatError(path, f"line {line}, column {cell!r}", found=f"unit {unit!r}",
                                  expected="a time unit (s, ms, us)")
        elif low in _COUNT_NAMES and unit in (None, "1"):
            role, out_name, unit = "count", "count", "1"
        elif m and m.group("pre") in _ACCEL_PREFIX | _GYRO_PREFIX:
            pre, axis = m.group("pre"), m.group("axis")
            if unit in _ACCEL_UNITS:
                role = "accel"
            elif unit in _RATE_UNITS:
                role = "gyro"
            elif unit is None:
                role = "gyro" if pre in _GYRO_PREFIX else "accel"
                unit = gyro_default if role == "gyro" else accel_default
                if unit is None:
                    raise FormatError(path, f"line {line}, column {cell!r}", found="no unit",
                                      expected="a unit in the header, e.g. 'a_x [g]', 'ax_mps2' or 'X (g)'")
                unit = normalise_unit(unit)
            else:
                raise FormatError(path, f"line {line}, column {cell!r}", found=f"unit {unit!r}",
                                  expected="g or m/s^2 (acceleration) or deg/s or rad/s (rate)")
            out_name = f"{'a' if role == 'accel' else 'g'}_{axis}"
        else:
            role, out_name = "other", re.sub(r"[^\w]+", "_", low).strip("_") or "col"
            unit = unit or "1"
        base = out_name
        k = 2
        while out_name in used:
            out_name = f"{base}_{k}"
            k += 1
        used.add(out_name)
        out.append((role, out_name, unit, cell))
    return out


def _scan_head(path: Path) -> tuple[list[str], list[str], int, int, str, str]:
    """Comments, header cells, byte offset of the data, 1-based header line, encoding and delimiter."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEAD_LIMIT)
    except OSError as exc:
        raise InputError(path, problem=f"cannot open: {exc.strerror or exc}") from None
    if not head.strip():
        raise FormatError(path, "byte 0", found="an empty file", expected="a header row and data rows")
    check_binary(head, path)
    comments: list[str] = []
    pos = 3 if head.startswith(b"\xef\xbb\xbf") else 0
    line_no = 0
    for m in re.finditer(rb"[^\r\n]*(?:\r\n|\r|\n|$)", head[pos:]):
        raw = m.group(0)
        if not raw:
            break
        line_no += 1
        end = pos + m.end()
        text = decode(raw.rstrip(b"\r\n"), path)[0]
        stripped = text.strip()
        if not stripped or not stripped.strip(",;\t "):
            continue
        if stripped.startswith("#"):
            comments.append(stripped)
            continue
        dash = _DASH_META.match(stripped)
        if dash:  # LabVIEW-style "Key - value" preamble
            comments.append(f"# {dash.group('key').strip()}: {dash.group('value').strip()}")
            continue
        if not raw.endswith((b"\n", b"\r")) and end == len(head) and len(head) == _HEAD_LIMIT:
            break
        delim = detect_delimiter(text)
        cells = split_line(text, delim)
        units_row = _units_row(head, end, delim, len(cells), path)
        if units_row is not None:  # a row of units under the names (LabVIEW): "Time [s]", "Accel X [g]"...
            units, end = units_row
            cells = [f"{c} [{u}]" if c and u else c for c, u in zip(cells, units)]
            line_no += 1
        enc = decode(head[:end], path)[1]
        return comments, cells, end, line_no, enc, delim
    raise FormatError(path, f"line {line_no + 1}", found="end of file" if len(head) < _HEAD_LIMIT else
                      f"no header in the first {_HEAD_LIMIT} bytes", expected="a header row of column names")


def _units_row(head: bytes, pos: int, delim: str, ncol: int, path: Path) -> tuple[list[str], int] | None:
    """The row after the header at byte ``pos`` when it holds only units (``s<TAB>g<TAB>g``): (units, end)."""
    m = re.compile(rb"[^\r\n]*(?:\r\n|\r|\n)").match(head, pos)
    if m is None:
        return None
    cells = split_line(decode(m.group(0).rstrip(b"\r\n"), path)[0], delim)
    if len(cells) != ncol or not any(cells) or _is_numeric_row(cells):
        return None
    for c in cells:
        if c and c not in _ACCEL_UNITS | _RATE_UNITS | _TIME_UNITS:
            try:
                normalise_unit(c)
            except UnitError:
                return None
    return cells, m.end()


def _is_numeric_row(cells: list[str]) -> bool:
    try:
        [float(c) for c in cells if c]
        return any(cells)
    except ValueError:
        return False


def _arrow_body(path: Path, offset: int, ncol: int, delim: str) -> tuple[list[np.ndarray], bool] | None:
    """The numeric body via ``pyarrow.csv``, parsed chunk by chunk into preallocated float arrays.

    The file is read in :data:`_CHUNK` pieces cut at line ends; each is parsed by ``pyarrow.csv.read_csv``
    (multi-threaded, system allocator) and copied into the output, so the working memory stays at a few
    chunks whatever the file size. Returns None when pyarrow refuses the body (the caller then uses the
    line-by-line parser, which names the offending line). The flag says whether every line of the body
    was a data row (no blank lines), so that row ``i`` is file line ``header_line + 1 + i``.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    names = [f"c{i}" for i in range(ncol)]
    lines = 0
    read_opts = pacsv.ReadOptions(column_names=names, block_size=_BLOCK_SIZE, use_threads=_USE_THREADS)
    parse_opts = pacsv.ParseOptions(delimiter=delim)
    conv_opts = pacsv.ConvertOptions(column_types={c: pa.float64() for c in names}, null_values=[""],
                                     strings_can_be_null=False)
    pool = pa.system_memory_pool()  # returns freed memory at once (the default pools keep it)
    size = path.stat().st_size
    out: list[np.ndarray] = []
    n = 0
    capacity = 0
    with open(path, "rb") as fh:
        fh.seek(offset)
        chunk = _CHUNK
        while True:
            data = fh.read(chunk)
            if not data:
                break
            cut = max(data.rfind(b"\n"), data.rfind(b"\r")) + 1
            if len(data) == chunk and 0 < cut < len(data):
                fh.seek(cut - len(data), 1)  # re-read the partial last line with the next chunk
            elif len(data) == chunk and cut == 0:  # a line longer than the chunk: read more at once
                fh.seek(-len(data), 1)
                chunk *= 2
                continue
            else:
                cut = len(data)
            view = memoryview(data)[:cut]
            lines += (data.count(b"\n", 0, cut) or data.count(b"\r", 0, cut)) + (data[cut - 1] not in b"\r\n")
            if data.isspace():
                continue
            try:
                tab = pacsv.read_csv(pa.py_buffer(view), read_options=read_opts, parse_options=parse_opts,
                                     convert_options=conv_opts, memory_pool=pool)
            except (pa.ArrowException, ValueError):  # any refusal: the line-by-line parser names the cell
                return None
            k = tab.num_rows
            if not out:  # size the output from the first chunk's bytes per row
                capacity = int((size - offset) * k / max(cut, 1) * 1.02) + 1024
                out = [np.empty(capacity) for _ in names]
            if n + k > capacity:  # the estimate was short: grow by half
                capacity = int((n + k) * 1.5)
                out = [np.resize(a, capacity) for a in out]
            for j in range(ncol):
                col = tab.column(j)
                out[j][n:n + k] = col.to_numpy() if col.null_count == 0 else col.to_numpy(zero_copy_only=False)
            n += k
            del tab, view
    if not out:
        return [np.empty(0) for _ in names], False
    return [a[:n] for a in out], lines == n


def _full_scale(accel_range_g: float | None, meta_kv: dict[str, str],
                roles: list[tuple[str, str, str, str | None]]) -> tuple[dict[str, float | None], dict[str, str]]:
    """Declared full scales [SI] of the accelerometer and gyro, and where each comes from.

    Order: the ``accel_range_g`` option (sidecar), a comment (``acc_range``, ``accel_range_g``,
    ``accel_range``, ``gyro_range``), an enDAQ-style header ``X (100g)`` (in g, from a 100 g sensor).
    """
    full_scale: dict[str, float | None] = {"accel": None, "gyro": None}
    source: dict[str, str] = {}
    if accel_range_g is not None:
        full_scale["accel"] = float(accel_range_g) * to_si(1.0, "g")[0]
        source["accel"] = "option accel_range_g"
    for key, role in (("acc_range", "accel"), ("accel_range_g", "accel"), ("accel_range", "accel"),
                      ("gyro_range", "gyro")):
        if key in meta_kv and full_scale[role] is None:
            try:
                val = parse_quantity(meta_kv[key], "g" if role == "accel" else "deg/s")
            except UnitError:
                continue
            full_scale[role] = val if val > 0 else None
            source[role] = f"comment {key}"
    if full_scale["accel"] is None:
        for role, _, _, raw in roles:
            m = re.fullmatch(r"(\d+(?:\.\d+)?)\s*g", (split_name_unit(raw)[1] or "") if raw else "")
            if role == "accel" and m:
                full_scale["accel"] = float(m.group(1)) * to_si(1.0, "g")[0]
                source["accel"] = f"column header {raw!r}"
                break
    return full_scale, source


def _to_si_inplace(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """Scale a float array we own to SI in place (no second copy of a million-row column)."""
    factor, si = to_si(1.0, unit)
    arr = np.asarray(values, dtype=float)
    if factor != 1.0:
        if arr.flags.writeable and arr is values:
            np.multiply(arr, factor, out=arr)
        else:
            arr = arr * factor
    return arr, si


def read_accel_csv(path: Path, *, sample_rate_hz: float | None = None, accel_range_g: float | None = None,
                   fmt: str = "accel_csv") -> Recording:
    """Read an accelerometer CSV into one table ``"accel"`` (see the module docstring).

    Parameters
    ----------
    path : Path
        The file (opened read-only).
    sample_rate_hz : float, optional
        Rate [Hz] for files with no time column (overrides a rate in the comments); with a time column
        it is the nominal rate checked against the time stamps.
    accel_range_g : float, optional
        Accelerometer full scale [g] for the clipping check (else ``acc_range`` from the comments).
    fmt : str
        The format name recorded in the :class:`Recording`.

    Returns
    -------
    Recording
        Table ``accel`` (SI) with the file's metadata and defects.
    """
    path = Path(path)
    comments, header, offset, header_line, encoding, delim = _scan_head(path)
    with ThreadPoolExecutor(max_workers=1) as pool:  # hashing releases the GIL: overlap it with parsing
        digest = pool.submit(sha256_file, path)
        rec = _read_accel(path, comments, header, offset, header_line, encoding, delim, sample_rate_hz, accel_range_g,
                          fmt, digest)
    return rec


def _read_accel(path: Path, comments: list[str], header: list[str], offset: int, header_line: int, encoding: str,
                delim: str, sample_rate_hz: float | None, accel_range_g: float | None, fmt: str,
                digest: Any) -> Recording:
    if _is_numeric_row(header):
        raise FormatError(path, f"line {header_line}", found=f"numbers {','.join(header[:3])}...",
                          expected="a header row of column names with units (e.g. t_s,a_x [g],a_y [g],a_z [g])")
    meta_kv: dict[str, str] = {}
    for c in comments:
        meta_kv.update(parse_metadata_comment(c))
    picoquake = any("picoquake" in c.lower() for c in comments)
    while header and header[-1] == "" and len(header) > 1 and header[-2] == "":
        header.pop()
    roles = classify_columns(header, meta_kv, picoquake, path, header_line)
    if not any(r[0] == "accel" for r in roles):
        raise FormatError(path, f"line {header_line}", found=f"columns {', '.join(h for h in header if h)[:80]}",
                          expected="accelerometer columns such as a_x [g], ax_mps2 or X (g)")
    names = [r[3] or f"_pad{i}" for i, r in enumerate(roles)]  # header cells, as errors quote them
    big = path.stat().st_size >= ARROW_MIN_BYTES  # a small file: the line parser beats importing pyarrow
    body = _arrow_body(path, offset, len(names), delim) if encoding == "utf-8" and big else None
    line_no: list[int] | None = None
    exact = False
    if body is not None:
        cols, exact = body
    else:
        text = read_text(path)
        decimal_comma = delim == ";" and any(re.fullmatch(r"-?\d+,\d+", c) for line in
                                             text.lines[header_line:header_line + 5] for c in split_line(line, delim))
        data, line_no = parse_numeric_rows(text.lines, header_line, len(text.lines), names, delim, path,
                                           decimal_comma=decimal_comma, comment="#")
        cols = [data[:, i] for i in range(data.shape[1])]
    n = int(cols[0].shape[0]) if cols else 0
    if n == 0:
        raise FormatError(path, f"line {header_line + 1}", found="no data rows", expected="samples after the header")

    def where(i: int) -> str:
        nonlocal line_no
        if exact:  # no blank lines in the body: row i is on line header_line + 1 + i
            return f"line {header_line + 1 + i}"
        if line_no is None:  # exact lines only when needed (error paths)
            text = read_text(path)
            line_no = parse_numeric_rows(text.lines, header_line, len(text.lines), names, delim, path,
                                         comment="#")[1]
        return f"line {line_no[i]}" if i < len(line_no) else f"data row {i + 1}"

    declared = sample_rate_hz
    source = "option" if declared is not None else None
    if declared is None:
        for key in _RATE_KEYS:
            if key in meta_kv:
                try:
                    declared = parse_quantity(meta_kv[key])
                    source = f"comment {key}"
                except UnitError:
                    raise FormatError(path, f"comment {key!r}", found=repr(meta_kv[key]),
                                      expected="a rate in Hz, e.g. '512' or '2000.0 Hz'") from None
                if not np.isfinite(declared) or declared <= 0:
                    raise FormatError(path, f"comment {key!r}", found=repr(meta_kv[key]), expected="a positive rate")
                break
    by_role = {r[0]: i for i, r in reversed(list(enumerate(roles)))}
    defects: list[Defect] = []
    if "time" in by_role:
        i = by_role["time"]
        t = _to_si_inplace(cols[i], roles[i][2])[0]
        time_source = roles[i][3]
    else:
        if declared is None:
            raise FormatError(path, f"line {header_line}", found="no time column and no sample rate",
                              expected="a time column (t_s, Time (s), t_ms, ...), a '# sample_rate_hz: N' comment "
                                       "or the sidecar key sample_rate_hz")
        if "count" in by_role:
            t = np.asarray(cols[by_role["count"]], dtype=float) / declared
            time_source = f"{roles[by_role['count']][3]} / {declared:g} Hz"
        else:
            t = np.arange(n, dtype=float) / declared
            time_source = f"row number / {declared:g} Hz"
    check_increasing(t, path, where)
    defects += clock_defects(t, declared, "accel", where)
    columns: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    src_units: dict[str, str] = {}
    full_scale, scale_source = _full_scale(accel_range_g, meta_kv, roles)
    order = sorted(range(len(roles)), key=lambda j: {"accel": 0, "gyro": 1}.get(roles[j][0], 2))
    for j in order:
        role, name, unit, raw = roles[j]
        if role in ("time", "pad", "count"):
            continue
        values, si = _to_si_inplace(cols[j], unit)
        columns[name], units[name] = values, si
        src_units[name] = unit
        if role in ("accel", "gyro"):
            d = clipping_defect(values, t, f"accel/{name}", full_scale[role], si)
            if d is not None:
                defects.append(d)
        cols[j] = None  # free memory as we go
    accel_units = {src_units[k] for k in columns if k.startswith("a_") and k[2:] in "xyz"}
    if len(accel_units) > 1:
        defects.append(Defect("mixed_units", f"acceleration columns in {', '.join(sorted(accel_units))}; each "
                              "converted to m/s^2 from its own unit", channel="accel", location=f"line {header_line}"))
    meta: dict[str, Any] = {"sensor": "accel", "source_units": src_units, "time_source": time_source,
                            "declared_rate_hz": declared, "declared_rate_source": source,
                            "full_scale": {k: v for k, v in full_scale.items() if v is not None},
                            "full_scale_source": scale_source.get("accel")}
    table = Table("accel", t, columns, units, meta)
    rec_meta: dict[str, Any] = {"comments": meta_kv, "header_line": header_line, "delimiter": delim,
                                "encoding": encoding, "sample_rate_hz": declared}
    if picoquake:
        rec_meta["device"] = "PicoQuake"
    return Recording(path=path, format=fmt, tables={"accel": table}, sha256=digest.result(), meta=rec_meta,
                     defects=tuple(defects), kind="impact")


class AccelCsvIngester:
    """Accelerometer drop CSV (docs/model.md §6) and PicoQuake exports."""

    name = "accel_csv"
    extensions = (".csv", ".txt")

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is an accelerometer CSV."""
        lines = head_text(head)
        if not lines:
            return 0.0
        picoquake = False
        for line in lines[:200]:
            s = line.strip().lstrip("\ufeff")
            if not s or not s.strip(",;\t "):
                continue
            if s.startswith("#"):
                picoquake |= "picoquake" in s.lower()
                continue
            if _DASH_META.match(s):  # LabVIEW-style preamble
                continue
            cells = split_line(s, detect_delimiter(s))
            low = " ".join(cells).lower()
            if "thrust" in low or cells[0].lower() in ("trajectories", "devices", "objects", "model outputs"):
                return 0.0
            try:
                roles = classify_columns(cells, {"accel_unit": "g", "gyro_unit": "deg/s"}, True, path, 0)
            except FormatError:
                return 0.0
            n_acc = sum(r[0] == "accel" for r in roles)
            if n_acc == 0:
                return 0.0
            return 0.9 if picoquake else 0.5 + 0.1 * min(n_acc, 3)
        return 0.0

    def read(self, path: Path, *, sample_rate_hz: float | None = None,
             accel_range_g: float | None = None) -> Recording:
        """Read an accelerometer CSV (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_accel_csv(path, sample_rate_hz=sample_rate_hz, accel_range_g=accel_range_g, fmt=self.name)


register(AccelCsvIngester())
