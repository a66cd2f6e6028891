"""The data model: :class:`Recording` (one input file) made of :class:`Table` s of named SI channels.

A table is a set of columns that share one time base ``t_s`` (seconds): the markers of a Vicon
export, one MAVLink message type, one MCAP topic. Channels are addressed as ``"table/column"``.
Defects found while reading (gaps, dropouts, clock jumps, undecodable records) are kept as
:class:`Defect` records instead of being hidden. Records are frozen and their arrays read-only;
users get pandas DataFrames back through :meth:`Recording.frame`.

>>> import numpy as np
>>> tab = Table("accel", np.array([0.0, 0.5, 1.0]), {"a_x": np.zeros(3)}, {"a_x": "m/s^2"})
>>> rec = Recording(path="drop.csv", format="accel_csv", tables={"accel": tab}, sha256="0" * 64)
>>> rec.frame("accel").shape
(3, 1)
>>> rec.channel("accel/a_x").unit
'm/s^2'
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Iterator, Mapping

import numpy as np

from .errors import ChannelNotFoundError, ParameterError, SuwaveError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Defect", "Table", "Channel", "ChannelInfo", "Recording", "sha256_file", "median_step", "sampling_rate",
           "shift_clock"]


def sha256_file(path: str | PathLike[str], chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file, read in chunks (the file is opened read-only and never locked)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(chunk):
            h.update(block)
    return h.hexdigest()


def _frozen_array(a: Any, dtype: Any = None) -> np.ndarray:
    arr = np.array(a, dtype=dtype, copy=True) if dtype is not None else np.array(a, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Defect:
    """Something wrong in an input that was recorded rather than hidden.

    Attributes
    ----------
    kind : str
        ``"gap"``, ``"dropout"``, ``"clock_jump"``, ``"jitter"``, ``"bad_data"``, ``"truncated"``,
        ``"undecodable"``, ``"non_monotonic"``, ``"duplicate_time"``, ``"clipping"``, ...
    message : str
        One line for people.
    channel : str, optional
        ``"table"`` or ``"table/column"`` it concerns.
    t_start_s, t_end_s : float, optional
        Time span in the recording's clock.
    location : str, optional
        Place in the file: ``"line 120"``, ``"byte 40960"``.
    count : int
        How many samples/records/frames (for ``bad_data``: bytes) it covers.
    merged : int
        How many defects this record stands for: 1, or more for the summary of the defects of one kind
        that were not listed one by one (so that counts of corrupt frames stay right).
    """

    kind: str
    message: str
    channel: str | None = None
    t_start_s: float | None = None
    t_end_s: float | None = None
    location: str | None = None
    count: int = 1
    merged: int = 1

    def to_dict(self) -> dict[str, Any]:
        """The defect as a JSON-ready dict."""
        return {k: getattr(self, k) for k in ("kind", "message", "channel", "t_start_s", "t_end_s",
                                               "location", "count", "merged")}


@dataclass(frozen=True)
class ChannelInfo:
    """Summary of one channel, as ``suwave ingest`` prints it.

    ``n`` and ``rate_hz`` describe the table the channel belongs to (rows, and the rate from the median
    step of its time base), so a blank frame does not change them; ``n_valid`` counts the finite samples
    and ``t0_s``/``t1_s`` are the times of the first and last of them.
    """

    name: str
    unit: str
    n: int
    rate_hz: float | None
    t0_s: float | None
    t1_s: float | None
    n_valid: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """The channel's summary as a JSON-ready dict."""
        return {"name": self.name, "unit": self.unit, "n": self.n, "rate_hz": self.rate_hz,
                "t0_s": self.t0_s, "t1_s": self.t1_s, "n_valid": self.n if self.n_valid is None else self.n_valid}


@dataclass(frozen=True)
class Channel:
    """One column with its own time base, unit and name (``"table/column"``)."""

    name: str
    t_s: np.ndarray
    values: np.ndarray
    unit: str


def median_step(t_s: np.ndarray) -> float:
    """The median time step [s] of ``t_s`` over its increasing finite steps (NaN when there is none).

    The one rule of the package for a record's sample period: repeated and backward time stamps (a
    logger's glitches) do not count.

    >>> median_step(np.array([0.0, 0.01, 0.01, 0.02, 0.03]))
    0.01
    """
    dt = np.diff(np.asarray(t_s, dtype=float))
    dt = dt[np.isfinite(dt) & (dt > 0)]
    return float(np.median(dt)) if dt.size else math.nan


def sampling_rate(t_s: np.ndarray, *, required: bool = False) -> float:
    """Sampling rate [Hz] ``1 / median_step(t_s)``.

    Fewer than two increasing time stamps give NaN, or raise
    :class:`~suwave_analysis.errors.ParameterError` when ``required``.
    """
    step = median_step(t_s)
    if not step > 0:
        if required:
            raise ParameterError("cannot find a sampling rate: fewer than two increasing time stamps")
        return math.nan
    return 1.0 / step


def _rate(t: np.ndarray) -> float | None:
    rate = sampling_rate(t)
    return rate if math.isfinite(rate) else None


@dataclass(frozen=True)
class Table:
    """Columns sharing one time base.

    Parameters
    ----------
    name : str
        Table name (``"markers"``, ``"ATTITUDE"``, ``"/imu"``).
    t_s : array_like
        Time stamps in seconds, one per row (NaN is not allowed in time).
    columns : mapping of str to array_like
        Column values in SI units, each as long as ``t_s``. Missing samples are NaN.
    units : mapping of str to str
        SI unit per column (``"1"`` for dimensionless, ``""`` for text/enum columns).
    meta : mapping, optional
        Per-table metadata (message id, source system, topic schema, ...).
    """

    name: str
    t_s: np.ndarray
    columns: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = _frozen_array(self.t_s, float)
        if t.ndim != 1:
            raise SuwaveError(f"table {self.name!r}: t_s must be 1-D, got shape {t.shape}")
        cols = {}
        for key, val in self.columns.items():
            arr = _frozen_array(val)
            if arr.shape[:1] != t.shape:
                raise SuwaveError(f"table {self.name!r}: column {key!r} has {arr.shape[:1]} rows, "
                                  f"expected {t.shape[0]} (one per time stamp)")
            cols[key] = arr
        missing = set(cols) - set(self.units)
        if missing:
            raise SuwaveError(f"table {self.name!r}: no unit for columns {sorted(missing)}")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "columns", MappingProxyType(cols))
        object.__setattr__(self, "units", MappingProxyType({k: self.units[k] for k in cols}))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def __reduce__(self):  # mapping proxies do not pickle: rebuild from plain dicts
        return (Table, (self.name, self.t_s, dict(self.columns), dict(self.units), dict(self.meta)))

    @property
    def rate_hz(self) -> float | None:
        """Median sampling rate (from the median time step), or None for fewer than two rows."""
        return _rate(self.t_s)

    def frame(self) -> "pd.DataFrame":
        """The table as a DataFrame indexed by ``t_s`` (multi-dimensional columns are split ``name[i]``)."""
        data: dict[str, Any] = {}
        for key, arr in self.columns.items():
            if arr.ndim == 1:
                data[key] = arr
            else:
                flat = arr.reshape(arr.shape[0], -1)
                for i in range(flat.shape[1]):
                    data[f"{key}[{i}]"] = flat[:, i]
        import pandas as pd  # imported on first use: a plain `suwave ingest` never needs it

        df = pd.DataFrame(data, index=pd.Index(self.t_s, name="t_s"))
        df.attrs["units"] = dict(self.units)
        return df

    def infos(self) -> list[ChannelInfo]:
        """Per column: table rows and rate, valid (finite) samples and their first/last time."""
        out = []
        rate = self.rate_hz
        for key, arr in self.columns.items():
            if arr.dtype.kind in "fiub" and arr.ndim == 1:
                ok = np.isfinite(arr.astype(float))
                t = self.t_s[ok]
            else:
                t = self.t_s
            out.append(ChannelInfo(
                name=f"{self.name}/{key}", unit=self.units[key], n=len(self), rate_hz=rate,
                t0_s=float(t[0]) if t.size else None, t1_s=float(t[-1]) if t.size else None, n_valid=int(t.size),
            ))
        return out


@dataclass(frozen=True)
class Recording:
    """One input file, read.

    Parameters
    ----------
    path : str or Path
        The source file.
    format : str
        Registered ingester name (``"vicon_nexus"``, ``"accel_csv"``, ``"dataflash"``, ...).
    tables : mapping of str to Table
        The data.
    sha256 : str
        Hex digest of the input bytes.
    meta : mapping, optional
        File-level metadata: ``format_version``, device, sample rate declared in the header, ...
    defects : tuple of Defect
        What was wrong but recoverable.
    kind : str, optional
        Trial kind the content suggests (``"takeoff"``, ``"impact"``, ``"thrust"``), if any.
    messages : mapping of str to int, optional
        Record counts per message type or topic, for flight logs.
    """

    path: Path
    format: str
    tables: Mapping[str, Table]
    sha256: str
    meta: Mapping[str, Any] = field(default_factory=dict)
    defects: tuple[Defect, ...] = ()
    kind: str | None = None
    messages: Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        object.__setattr__(self, "tables", MappingProxyType(dict(self.tables)))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        object.__setattr__(self, "defects", tuple(self.defects))
        object.__setattr__(self, "messages", MappingProxyType(dict(self.messages)))

    def __iter__(self) -> Iterator[Table]:
        return iter(self.tables.values())

    def __reduce__(self):  # mapping proxies do not pickle: rebuild from plain dicts
        return (Recording, (self.path, self.format, dict(self.tables), self.sha256, dict(self.meta), self.defects,
                            self.kind, dict(self.messages)))

    def table(self, name: str) -> Table:
        """The table ``name``; raises :class:`ChannelNotFoundError` listing what exists."""
        try:
            return self.tables[name]
        except KeyError:
            raise ChannelNotFoundError(name, self.tables.keys(), where=str(self.path)) from None

    def frame(self, name: str) -> "pd.DataFrame":
        """The table ``name`` as a DataFrame indexed by ``t_s``."""
        return self.table(name).frame()

    def channel(self, name: str) -> Channel:
        """One channel by ``"table/column"`` (or by a column name that is unique across tables)."""
        if "/" in name:
            tname, _, col = name.rpartition("/")
            if tname in self.tables and col in self.tables[tname].columns:
                tab = self.tables[tname]
                return Channel(name, tab.t_s, tab.columns[col], tab.units[col])
        hits = [(t, name) for t in self.tables.values() if name in t.columns]
        if len(hits) == 1:
            tab = hits[0][0]
            return Channel(f"{tab.name}/{name}", tab.t_s, tab.columns[name], tab.units[name])
        names = [f"{t.name}/{c}" for t in self.tables.values() for c in t.columns]
        raise ChannelNotFoundError(name, names, where=str(self.path))

    def channels(self) -> list[ChannelInfo]:
        """Summary of every channel (name, unit, samples, rate, start, end)."""
        return [info for tab in self.tables.values() for info in tab.infos()]

    def with_defects(self, *defects: Defect) -> "Recording":
        """A copy with more defects recorded."""
        from dataclasses import replace

        return replace(self, defects=self.defects + tuple(defects))

    def summary(self) -> dict[str, Any]:
        """The ``suwave ingest --json`` record of this file."""
        out: dict[str, Any] = {
            "path": str(self.path),
            "format": self.format,
            "kind": self.kind,
            "sha256": self.sha256,
            "channels": [c.to_dict() for c in self.channels()],
            "defects": [d.to_dict() for d in self.defects],
            "meta": _jsonable(dict(self.meta)),
        }
        if self.messages:
            out["messages"] = dict(self.messages)
        return out


def _jsonable(obj: Any) -> Any:
    """Make metadata JSON-friendly (numpy scalars, paths, tuples, bytes)."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (bytes, bytearray)):
        return obj.hex()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def shift_clock(rec: Recording, offset_s: float) -> Recording:
    """The recording with ``offset_s`` added to every table's ``t_s`` (and defect times): its clock aligned
    on another source's (``clock_offset_s`` of a sidecar)."""
    from dataclasses import replace

    tables = {n: Table(n, np.asarray(t.t_s) + offset_s, dict(t.columns), dict(t.units), dict(t.meta))
              for n, t in rec.tables.items()}
    defects = tuple(replace(d, t_start_s=None if d.t_start_s is None else d.t_start_s + offset_s,
                            t_end_s=None if d.t_end_s is None else d.t_end_s + offset_s) if isinstance(d, Defect) else d
                    for d in rec.defects)
    return replace(rec, tables=tables, defects=defects, meta={**rec.meta, "clock_offset_s": offset_s})
