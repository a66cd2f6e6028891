"""Display decimation of long tables as they are read, chunk by chunk: the extremes per time bucket.

:class:`BucketExtremes` is a ``reduce(name, kept, new)`` for
:func:`~suwave_analysis.ingest.dataflash_stream.read_dataflash_chunked`: each table keeps, per time bucket
of width ``2**k`` seconds (from its first time stamp, the smallest ``k`` that gives at most ``buckets``
buckets over the times seen so far), the first and the last row and the rows of the minimum and of the
maximum of each key column (MinMax, NaN-aware). Buckets only ever merge in pairs as ``k`` grows, and the
extremes of a merged bucket are among the extremes of its halves, so the rows kept after the last chunk
are exactly those one pass over the whole table keeps (ties go to the earliest row for a minimum and the
latest for a maximum, both ways). The renderer then applies its MinMaxLTTB (:func:`~.specs.display_xy`)
to these rows: every peak, the ends and the shape survive, and the full-resolution columns never live at
once. Tables of at most ``min_rows`` rows, and tables without key columns (modes, events, text), are kept
whole.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from ..data import Table
from ..ingest.dataflash_stream import concat_tables
from .specs import DISPLAY_POINTS

__all__ = ["BucketExtremes", "bucket_extremes"]

Keys = Callable[[str, Table], Sequence[str]]


def bucket_extremes(tab: Table, keys: Sequence[str], origin: float, width: float) -> Table:
    """The rows of ``tab`` that are first, last, or the minimum or maximum of a ``keys`` column in their
    bucket ``floor((t - origin) / width)``, in their original order.

    Parameters
    ----------
    tab : Table
        The table to thin.
    keys : sequence of str
        Columns whose minimum and maximum per bucket are kept (NaN never chosen while a number is there).
    origin : float
        Time where bucket 0 starts [s].
    width : float
        Bucket width [s].

    Returns
    -------
    Table
        The kept rows, every column, with ``tab``'s units and meta (``tab`` itself when it is empty).
    """
    t = np.asarray(tab.t_s, float)
    if not t.size:
        return tab
    b = np.floor((t - origin) / width).astype(np.int64)
    order = np.argsort(b, kind="stable")
    bs = b[order]
    starts = np.flatnonzero(np.concatenate(([True], bs[1:] != bs[:-1])))
    ends = np.concatenate((starts[1:], [t.size])) - 1
    sel = [order[starts], order[ends]]
    for c in keys:
        v = np.asarray(tab.columns[c], float)
        nan = np.isnan(v)
        sel.append(np.lexsort((np.where(nan, np.inf, v), b))[starts])  # stable: the earliest minimum
        sel.append(np.lexsort((np.where(nan, -np.inf, v), b))[ends])  # the latest maximum
    keep = np.unique(np.concatenate(sel))
    return Table(tab.name, t[keep], {c: np.asarray(v)[keep] for c, v in tab.columns.items()}, dict(tab.units),
                 dict(tab.meta))


class BucketExtremes:
    """Keep per table the bucket extremes of its key columns (see the module docstring).

    Parameters
    ----------
    keys : callable
        ``keys(table_name, table) -> column names`` whose extremes are kept; none: the table is kept whole.
    buckets : int
        At most this many time buckets per table.
    min_rows : int
        Tables of up to this many rows (so far) are kept whole.
    """

    def __init__(self, keys: Keys, buckets: int = 2 * DISPLAY_POINTS, min_rows: int = 16 * DISPLAY_POINTS) -> None:
        if buckets < 1 or min_rows < 0:
            raise ValueError(f"buckets {buckets} and min_rows {min_rows}: expected buckets >= 1, min_rows >= 0")
        self.keys, self.buckets, self.min_rows = keys, int(buckets), int(min_rows)
        self._seen: dict[str, list[float]] = {}  # table -> [origin, lowest t, highest t, rows]

    def reset(self) -> None:
        """Forget every table (a new read starts)."""
        self._seen.clear()

    def __call__(self, name: str, kept: Table | None, new: Table) -> Table:
        tab = concat_tables(name, kept, new)
        keys = [c for c in self.keys(name, new) if c in tab.columns]
        t = np.asarray(new.t_s, float)
        if not keys or not t.size:
            return tab
        seen = self._seen.setdefault(name, [float(t[0]), math.inf, -math.inf, 0])
        seen[1], seen[2], seen[3] = min(seen[1], float(t.min())), max(seen[2], float(t.max())), seen[3] + t.size
        if seen[3] <= self.min_rows:
            return tab
        span = seen[2] - seen[1]
        width = 2.0 ** math.ceil(math.log2(span / self.buckets)) if span > 0 else 1.0
        return bucket_extremes(tab, keys, seen[0], width)
