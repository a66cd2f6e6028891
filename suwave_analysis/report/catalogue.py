"""The results catalogue: every run's fitted parameters and errors, as a Parquet directory dataset.

The rows are :func:`~suwave_analysis.report.summary.param_rows` of the steps' typed records: each value
with its unit, stderr, 95 % interval, at-bound flag and source. Parts written before the ``unit``,
``at_bound`` and ``source`` columns existed read back with those empty.

Each run appends ONE part file ``part-<run_id>.parquet`` to the dataset directory (by default
``reports/catalogue.parquet/``), written to a hidden temporary name in the same directory and then
renamed (``os.replace``), so readers never see a half-written part and concurrent runs never collide.
Readers ignore hidden (``.``) and ``_`` files. :func:`history` gives one parameter's trend across runs.

>>> import tempfile, pandas as pd
>>> d = tempfile.mkdtemp()
>>> rows = pd.DataFrame([{"kind": "impact", "step": "fit", "scope": "pooled", "campaign": "c", "trial": "",
...                       "file": "", "param": "C_V", "path": "C_V", "quantity": "parameter",
...                       "value": 50.2, "unit": "kg/m^3", "stderr": 0.4, "ci95_lo": 49.4, "ci95_hi": 51.0,
...                       "at_bound": False, "source": "least-squares fit"}])
>>> _ = append(d + "/cat.parquet", rows, run_id="r1", pipeline="p")
>>> h = history(d + "/cat.parquet", "C_V")
>>> float(h["value"].iloc[0]), h["unit"].iloc[0]
(50.2, 'kg/m^3')
"""

from __future__ import annotations

import os
import tempfile
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from ..errors import InputError
from .summary import PARAM_COLUMNS

__all__ = ["PARAM_COLUMNS", "CATALOGUE_COLUMNS", "SCHEMA", "append", "read", "history"]

CATALOGUE_COLUMNS = ["run_id", "date_utc", "pipeline", "pipeline_sha256", "package_version", *PARAM_COLUMNS]
_STR = pa.string()
SCHEMA = pa.schema([
    ("run_id", _STR), ("date_utc", pa.timestamp("us", tz="UTC")), ("pipeline", _STR),
    ("pipeline_sha256", _STR), ("package_version", _STR), ("kind", _STR), ("step", _STR), ("scope", _STR),
    ("campaign", _STR), ("trial", _STR), ("file", _STR), ("param", _STR), ("path", _STR), ("quantity", _STR),
    ("value", pa.float64()), ("unit", _STR), ("stderr", pa.float64()), ("ci95_lo", pa.float64()),
    ("ci95_hi", pa.float64()), ("at_bound", pa.bool_()), ("source", _STR),
])


def append(path: str | os.PathLike[str], rows: pd.DataFrame, *, run_id: str, pipeline: str,
           date: datetime | None = None, pipeline_sha256: str = "", package_version: str = "") -> Path:
    """Append one run's rows (columns :data:`PARAM_COLUMNS`) as a new part file; returns the part's path."""
    root = Path(path)
    if root.exists() and not root.is_dir():
        raise InputError(root, found="a file", expected="a catalogue directory (Parquet dataset)")
    root.mkdir(parents=True, exist_ok=True)
    date = date or datetime.now(timezone.utc)
    frame = rows.reindex(columns=PARAM_COLUMNS).copy()
    frame.insert(0, "package_version", package_version)
    frame.insert(0, "pipeline_sha256", pipeline_sha256)
    frame.insert(0, "pipeline", pipeline)
    frame.insert(0, "date_utc", pd.Timestamp(date).tz_convert("UTC") if pd.Timestamp(date).tzinfo
                 else pd.Timestamp(date, tz="UTC"))
    frame.insert(0, "run_id", run_id)
    for col in ("value", "stderr", "ci95_lo", "ci95_hi"):
        frame[col] = pd.to_numeric(frame[col], errors="coerce").astype(float)
    frame["at_bound"] = frame["at_bound"].astype(object).where(frame["at_bound"].notna(), None)
    for col in SCHEMA.names:
        if SCHEMA.field(col).type == _STR:
            frame[col] = frame[col].astype(object).where(frame[col].notna(), "").astype(str)
    table = pa.Table.from_pandas(frame[SCHEMA.names], schema=SCHEMA, preserve_index=False)
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in run_id)
    final = root / f"part-{safe}.parquet"
    fd, tmp = tempfile.mkstemp(prefix=".part-", suffix=".tmp", dir=root)
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp made it 0600
        os.replace(tmp, final)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return final


def read(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The whole catalogue as a DataFrame sorted by date (empty, with the columns, when there is none)."""
    root = Path(path)
    if not root.exists():
        return pd.DataFrame(columns=CATALOGUE_COLUMNS)
    try:
        dataset = ds.dataset(str(root), format="parquet", schema=SCHEMA, ignore_prefixes=[".", "_"])
        frame = dataset.to_table().to_pandas()
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(root, found=f"an unreadable catalogue ({exc})",
                         expected="a Parquet dataset written by suwave run") from None
    return frame.sort_values(["date_utc", "run_id"], kind="stable").reset_index(drop=True)


def history(path: str | os.PathLike[str], param: str, *, kind: str | None = None,
            scope: str | None = None, step: str | None = None) -> pd.DataFrame:
    """One parameter's values across runs: rows whose ``param`` (or dotted ``path``) is ``param``.

    Parameters
    ----------
    path : path
        The catalogue directory.
    param : str
        A parameter name as catalogued (``C_V``, ``T_ss_N``, ``water_inertia.chi``) or a full dotted path.
    kind, scope : str, optional
        Keep only one trial kind (``impact``) or scope (``pooled`` / ``trial``).
    step : str, optional
        Keep only one step (``fit``, ``compare``, ``diagnose``); ``"any"`` keeps all. Default: the fit
        step's values when there are any (a diagnosis refits parameters too, as its baseline), else all.

    Returns
    -------
    pandas.DataFrame
        The matching rows, oldest run first.
    """
    frame = read(path)
    sel = (frame["param"] == param) | (frame["path"] == param)
    if kind:
        sel &= frame["kind"] == kind
    if scope:
        sel &= frame["scope"] == scope
    if step is None and (sel & (frame["step"] == "fit")).any():
        step = "fit"
    if step and step != "any":
        sel &= frame["step"] == step
    cols = ["date_utc", "run_id", "pipeline", "campaign", "kind", "step", "scope", "trial", "param", "value",
            "unit", "stderr", "ci95_lo", "ci95_hi", "at_bound", "source", "path"]
    return frame.loc[sel, cols].reset_index(drop=True)
