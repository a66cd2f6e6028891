"""enDAQ ``.ide`` recordings (EBML), read with ``idelib``.

Accelerometer channels become accelerometer tables (``meta["sensor"] == "accel"``, columns
``"a_x","a_y","a_z"`` in m/s^2, calibrated values with no mean removal): the one with the highest
sample rate (on an S-series recorder, the 100 g piezoresistive X/Y/Z) is table ``"accel"``, a DC
(capacitive) accelerometer is ``"accel_dc"``, any further one ``"accel_<channel id>"``. A rotation
channel is table ``"gyro"`` (``"g_x","g_y","g_z"`` in rad/s). The environmental channels (pressure,
temperature, humidity, light) become tables named after the channel in snake case, in SI where a unit
is known. Time is the recorder's clock in seconds (idelib's microseconds / 1e6). The clock of every
table is checked as for the accelerometer CSV (dropouts, jitter).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError
from ..units import UnitError, normalise_unit, to_si
from .timing import clipping_defect, clock_defects
from .registry import register

__all__ = ["EndaqIngester", "read_ide"]

_EBML_MAGIC = b"\x1a\x45\xdf\xa3"
_UNIT_FIX = {"RH": "%", "Ill": "1", "Index": "1", "°C": "degC"}


def _snake(text: str) -> str:
    return re.sub(r"[^\w]+", "_", text.strip().lower()).strip("_") or "channel"


def _unit(unit: str) -> tuple[float, str]:
    u = _UNIT_FIX.get(unit, unit)
    try:
        return to_si(1.0, normalise_unit(u))
    except UnitError:
        return 1.0, unit


def _declared(cid: int, ch: Any, sensor: str | None, accel_range_g: float | None) -> dict[str, Any]:
    """What the file declares about a channel: its rate (channel definition) and, for an accelerometer, its
    full scale (the ``accel_range_g`` option, else the ``100g`` in the channel name), with their sources."""
    out: dict[str, Any] = {}
    rate = getattr(ch, "sampleRate", None)
    if rate:
        out.update(declared_rate_hz=float(rate), declared_rate_source=f"enDAQ channel {cid} definition")
    if sensor == "accel":
        m = re.search(r"(\d+(?:\.\d+)?)\s*g\b", ch.name)
        if accel_range_g is not None:
            fs_g, how = float(accel_range_g), "option accel_range_g"
        else:
            fs_g, how = (float(m.group(1)), f"enDAQ channel name {ch.name!r}") if m else (None, None)
        if fs_g is not None:
            out.update(full_scale={"accel": fs_g * to_si(1.0, "g")[0]}, full_scale_source=how)
    return out


def read_ide(path: Path, *, accel_range_g: float | None = None, fmt: str = "endaq_ide") -> Recording:
    """Read an enDAQ .ide file (see the module docstring).

    Parameters
    ----------
    path : Path  The file (idelib opens it read-only; it is closed before returning).
    accel_range_g : float, optional
        Full scale [g] of the main accelerometer for the clipping check (else ``100g``/``40g`` in names).
    fmt : str  The format name recorded in the :class:`Recording`.

    Returns
    -------
    Recording  The accelerometer tables (SI) with the file's metadata and defects.
    """
    import idelib

    path = Path(path)
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head != _EBML_MAGIC:
        raise FormatError(path, "byte 0", found=f"{head!r}", expected="an EBML (enDAQ .ide) file")
    try:
        doc = idelib.importFile(str(path), quiet=True)
    except Exception as exc:  # idelib raises many kinds of errors on damaged files
        raise FormatError(path, None, found=f"unreadable IDE data ({type(exc).__name__}: {str(exc)[:80]})",
                          expected="a valid enDAQ .ide recording") from None
    try:
        channels = []
        for cid, ch in sorted(doc.channels.items()):
            try:
                ev = ch.getSession()
                n = len(ev)
            except Exception as exc:  # a damaged channel: skip it, say so
                channels.append((cid, ch, None, f"{type(exc).__name__}: {str(exc)[:60]}"))
                continue
            channels.append((cid, ch, ev if n else None, None if n else "no samples"))
        tables: dict[str, Table] = {}
        defects: list[Defect] = []
        accel = [(cid, ch, ev) for cid, ch, ev, _ in channels
                 if ev is not None and ch.subchannels and ch.subchannels[0].units[0] == "Acceleration"]
        rates = {}
        for cid, ch, ev in accel:
            try:
                rates[cid] = float(ev.getSampleRate())
            except Exception:  # pragma: no cover - idelib without a rate estimate
                rates[cid] = 0.0
        accel.sort(key=lambda c: -rates[c[0]])
        names: dict[int, str] = {}
        for k, (cid, ch, _) in enumerate(accel):
            if k == 0:
                names[cid] = "accel"
            elif "dc" in ch.name.lower().split() and "accel_dc" not in names.values():
                names[cid] = "accel_dc"
            else:
                names[cid] = f"accel_{cid}"
        for cid, ch, ev, why in channels:
            if ev is None:
                defects.append(Defect("undecodable", f"channel {cid} {ch.name!r}: {why}", channel=str(cid)))
                continue
            try:
                ev.removeMean = False
                arr = np.asarray(ev.arraySlice(), dtype=float)
            except Exception as exc:
                defects.append(Defect("undecodable", f"channel {cid} {ch.name!r}: {type(exc).__name__}",
                                      channel=str(cid)))
                continue
            t = arr[0] * 1e-6
            order_ok = np.all(np.diff(t) > 0)
            if not order_ok:
                keep = np.concatenate([[True], np.diff(t) > 0])
                defects.append(Defect("non_monotonic", f"channel {cid}: {int((~keep).sum())} sample(s) with a "
                                      "repeated or backward time stamp dropped", channel=str(cid),
                                      count=int((~keep).sum())))
                arr, t = arr[:, keep], t[keep]
            kind = ch.subchannels[0].units[0] if ch.subchannels else ""
            cols: dict[str, np.ndarray] = {}
            units: dict[str, str] = {}
            src: dict[str, str] = {}
            if cid in names:
                tname, prefix, sensor = names[cid], "a", "accel"
            elif kind == "Rotation" and "gyro" not in tables:
                tname, prefix, sensor = "gyro", "g", "gyro"
            else:
                tname, prefix, sensor = _snake(ch.name), None, None
            for j, sc in enumerate(ch.subchannels):
                axis = (sc.axisName or "").strip().lower()
                if prefix and axis in ("x", "y", "z"):
                    key = f"{prefix}_{axis}"
                else:
                    key = _snake(sc.name.split(":")[-1] if ":" in sc.name and prefix else sc.name)
                factor, si = _unit(sc.units[1])
                cols[key] = arr[j + 1] * factor
                units[key] = si
                src[key] = sc.units[1]
            meta: dict[str, Any] = {"channel_id": cid, "channel": ch.name, "source_units": src}
            if sensor:
                meta["sensor"] = sensor
            meta.update(_declared(cid, ch, sensor, accel_range_g if tname == "accel" else None))
            fs = meta.get("full_scale", {}).get("accel")
            tables[tname] = Table(tname, t, cols, units, meta)
            defects += clock_defects(t, meta.get("declared_rate_hz"), tname)
            if sensor == "accel":
                for key in cols:
                    d = clipping_defect(cols[key], t, f"{tname}/{key}", fs, "m/s^2")
                    if d is not None:
                        defects.append(d)
        if "accel" not in tables:
            raise FormatError(path, None, found=f"channels {', '.join(c[1].name for c in channels) or 'none'}",
                              expected="an accelerometer channel")
        info = getattr(doc, "recorderInfo", None) or {}
        meta = {"recorder": {k: info[k] for k in ("ProductName", "PartNumber", "RecorderSerial", "FwRevStr")
                             if k in info},
                "channels": {str(cid): ch.name for cid, ch, _, _ in channels},
                "file_damaged": bool(getattr(doc, "fileDamaged", False))}
        if meta["file_damaged"]:
            defects.append(Defect("truncated", "idelib reports the file as damaged (recording cut short?)"))
    finally:
        doc.close()
    return Recording(path=path, format=fmt, tables=tables, sha256=sha256_file(path), meta=meta,
                     defects=tuple(defects), kind="impact")


class EndaqIngester:
    """enDAQ .ide recordings (accelerometers, gyro, environment channels)."""

    name = "endaq_ide"
    extensions = (".ide",)

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is an enDAQ IDE file."""
        if not head.startswith(_EBML_MAGIC):
            return 0.0
        return 0.95 if b"mide" in head[:64] or path.suffix.lower() == ".ide" else 0.2

    def read(self, path: Path, *, accel_range_g: float | None = None) -> Recording:
        """Read an enDAQ IDE file (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_ide(path, accel_range_g=accel_range_g, fmt=self.name)


register(EndaqIngester())
