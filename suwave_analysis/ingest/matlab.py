"""MATLAB ``.mat`` drop files (v4 to v7.2, read with :func:`scipy.io.loadmat`).

Each numeric 2-D variable with at least two columns is one drop: column 0 is time [s], the next
(up to three) columns are accelerometer axes in g (specific force). Each becomes an accelerometer table
named after its variable (``meta["sensor"] == "accel"``, columns ``"a_x","a_y","a_z"`` in m/s^2).
Variables that are not such matrices are skipped and listed in ``Recording.meta["skipped"]``, except the
scalars that declare the acquisition settings: a sampling rate [Hz] named ``fs``, ``sample_rate``,
``sample_rate_hz``, ``sampling_rate``, ``samplerate``, ``srate`` or ``rate_hz`` (any case) and an accelerometer
range [g] named ``accel_range_g`` or ``range_g``. They are kept in every table's meta (``declared_rate_hz``,
``full_scale``) for the rate and clipping checks; the ``accel_range_g`` read option (sidecar) overrides the range.
The time unit and the acceleration unit can be changed with the ``time_unit`` and ``accel_unit`` read
options. Time must increase strictly (FormatError otherwise); rate, dropouts and jitter are checked
as for the accelerometer CSV. MATLAB v7.3 files (HDF5) are refused with a message saying so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError, InputError
from ..units import UnitError, to_si
from .timing import check_increasing, clipping_defect, clock_defects
from .registry import register

__all__ = ["MatlabIngester", "read_mat"]

_AXES = ("a_x", "a_y", "a_z")
_RATE_VARS = {"fs", "sample_rate", "sample_rate_hz", "sampling_rate", "samplerate", "srate", "rate_hz"}
_RANGE_VARS = {"accel_range_g", "range_g"}


def _declared(doc: dict[str, Any], names: set[str]) -> tuple[float, str] | None:
    """A positive finite scalar variable whose lower-cased name is in ``names``: (value, name)."""
    for key, val in doc.items():
        if key.lower() in names and isinstance(val, np.ndarray) and val.size == 1 and val.dtype.kind in "fiu":
            x = float(val.ravel()[0])
            if np.isfinite(x) and x > 0:
                return x, key
    return None


def read_mat(path: Path, *, time_unit: str = "s", accel_unit: str = "g", accel_range_g: float | None = None,
             fmt: str = "matlab") -> Recording:
    """Read every drop variable of a MATLAB file into its own accelerometer table.

    Parameters
    ----------
    path : Path
        The file (opened read-only).
    time_unit, accel_unit : str
        Units of column 0 and of the acceleration columns (default s and g).
    accel_range_g : float, optional
        Full scale [g] for the clipping check.
    fmt : str
        The format name recorded in the :class:`Recording`.

    Returns
    -------
    Recording
        One accelerometer table per drop variable (SI).
    """
    import scipy.io

    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(128)
            fh.seek(0)
            if b"MATLAB 7.3" in head:
                raise FormatError(path, "byte 0", found="a MATLAB v7.3 (HDF5) file",
                                  expected="a MATLAB v5-v7.2 file (re-save with save(..., '-v7'))")
            try:
                doc = scipy.io.loadmat(fh, squeeze_me=False, struct_as_record=True)
            except Exception as exc:  # scipy raises many kinds of errors on damaged files
                raise FormatError(path, f"byte {fh.tell()}", found=f"unreadable MATLAB data ({type(exc).__name__}: "
                                  f"{str(exc)[:80]})", expected="a valid MATLAB v5 file") from None
    except OSError as exc:
        raise InputError(path, problem=f"cannot open: {exc.strerror or exc}") from None
    try:
        t_factor = to_si(1.0, time_unit)[0]
        a_factor = to_si(1.0, accel_unit)[0]
    except UnitError as exc:
        raise FormatError(path, None, found=str(exc), expected="time_unit s/ms/us and accel_unit g or m/s^2") from None
    tables: dict[str, Table] = {}
    defects: list[Defect] = []
    skipped: dict[str, str] = {}
    rate = _declared(doc, _RATE_VARS)
    scale = (float(accel_range_g), "option accel_range_g") if accel_range_g is not None else _declared(doc, _RANGE_VARS)
    settings: dict[str, Any] = {}
    if rate is not None:
        settings.update(declared_rate_hz=rate[0], declared_rate_source=f"MATLAB variable {rate[1]!r}")
    fs = None
    if scale is not None:
        fs = scale[0] * to_si(1.0, "g")[0]
        how = scale[1] if scale[1].startswith("option") else f"MATLAB variable {scale[1]!r}"
        settings.update(full_scale={"accel": fs}, full_scale_source=how)
    declared_names = {v[1] for v in (rate, scale) if v is not None}
    for name in sorted(k for k in doc if not k.startswith("__") and k not in declared_names):
        arr = doc[name]
        if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "fiu" or arr.ndim != 2:
            skipped[name] = f"{type(arr).__name__} {getattr(arr, 'dtype', '')} {getattr(arr, 'shape', '')}".strip()
            continue
        if arr.shape[1] < 2 and arr.shape[0] >= 2:
            skipped[name] = f"shape {arr.shape}: needs [time, accel...] columns"
            continue
        if arr.shape[1] > 16 and arr.shape[0] <= 16:
            arr = arr.T  # stored as rows
        if arr.shape[0] < 2:
            skipped[name] = f"shape {arr.shape}: fewer than two samples"
            continue
        data = np.asarray(arr, dtype=float)
        t = data[:, 0] * t_factor
        check_increasing(t, path, lambda i, n=name: f"variable {n!r}, row {i + 1}")
        cols: dict[str, np.ndarray] = {}
        for j in range(1, min(data.shape[1], 4)):
            cols[_AXES[j - 1]] = data[:, j] * a_factor
        for j in range(4, data.shape[1]):
            cols[f"col{j}"] = data[:, j]
        units = {k: ("m/s^2" if k in _AXES else "1") for k in cols}
        defects += clock_defects(t, settings.get("declared_rate_hz"), name,
                                 lambda i, n=name: f"variable {n!r}, row {i + 1}")
        for k in _AXES:
            if k in cols:
                d = clipping_defect(cols[k], t, f"{name}/{k}", fs, "m/s^2")
                if d is not None:
                    defects.append(d)
        tables[name] = Table(name, t, cols, units, {"sensor": "accel", "variable": name,
                                                    "source_units": {"t": time_unit, **{k: accel_unit for k in
                                                                                        cols if k in _AXES}},
                                                    "shape": list(arr.shape), **settings})
    if not tables:
        raise FormatError(path, None, found=f"variables {', '.join(skipped) or 'none'}",
                          expected="numeric matrices [time s, accel axes in g] (one per drop)")
    header = doc.get("__header__", b"")
    meta: dict[str, Any] = {"header": header.decode("latin-1", "replace") if isinstance(header, bytes) else str(header),
                            "variables": list(tables), "skipped": skipped}
    return Recording(path=path, format=fmt, tables=tables, sha256=sha256_file(path), meta=meta,
                     defects=tuple(defects), kind="impact")


class MatlabIngester:
    """MATLAB .mat drop files: one accelerometer table per variable."""

    name = "matlab"
    extensions = (".mat",)

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is a MATLAB file."""
        if head.startswith(b"MATLAB 5.0 MAT-file") or head.startswith(b"MATLAB 7.3 MAT-file"):
            return 0.95
        if path.suffix.lower() == ".mat" and len(head) >= 20 and head[:4] in (b"\x00\x00\x00\x00", b"\x0a\x00\x00\x00"):
            return 0.3  # MATLAB v4 (no text header)
        return 0.0

    def read(self, path: Path, *, time_unit: str = "s", accel_unit: str = "g",
             accel_range_g: float | None = None) -> Recording:
        """Read a MATLAB file (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_mat(path, time_unit=time_unit, accel_unit=accel_unit, accel_range_g=accel_range_g, fmt=self.name)


register(MatlabIngester())
