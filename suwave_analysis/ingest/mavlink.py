"""MAVLink telemetry logs (``.tlog``: 8-byte big-endian µs time stamp + MAVLink 1/2 frame).

Decoding is :mod:`._flight_tlog` (pymavlink's values, counts and ``BAD_DATA``, columnar and fast).

Tables
------
One table per message type and source. The main autopilot (the system/component whose heartbeats
say it is an autopilot, else the busiest source) gets the bare name, ``"ATTITUDE"``; any other source
gets ``"<TYPE>@<sysid>/<compid>"``, e.g. ``"HEARTBEAT@255/190"`` for a ground station. Messages with an
instance field in the MAVLink definition and more than one instance in the log get one table per
instance (``"BATTERY_STATUS[0]"``, ``"BATTERY_STATUS[1]"``; a single instance keeps the bare name);
``NAMED_VALUE_FLOAT``/``NAMED_VALUE_INT`` always get one table per name:
``"NAMED_VALUE_FLOAT[CamTilt]"`` (and ``"NAMED_VALUE_FLOAT[CamTilt]@1/194"``). ``Recording.messages`` counts messages per type, as
pymavlink does, ``BAD_DATA`` included.

Time
----
``t_s`` is the tlog time stamp (s since the epoch, ground-station clock). On-board times are kept as
columns under their MAVLink names, converted to seconds (``time_boot_ms`` [s], ``time_usec`` [s]).

Units
-----
From the MAVLink definitions (pymavlink's ``fieldunits_by_name``) converted by :data:`MAVLINK_UNITS`:
ms/us -> s, mG -> m/s^2, mrad/s -> rad/s, cdeg/deg -> rad, cm and mm -> m, degE7 -> deg, mgauss -> T,
cdegC -> degC, mV -> V, cA -> A, hPa -> Pa, ... Quaternions (``ATTITUDE_QUATERNION.q1..q4``, q1 = w)
are kept as they are: pitch passes 90 deg during a takeoff, where Euler angles fold. Fields without a
unit are dimensionless (``"1"``); text fields have unit ``""``.

Defects
-------
Each ``BAD_DATA`` (bad CRC, bad prefix) is a ``bad_data`` Defect with its byte offset and size; a
last frame cut short is ``truncated``. Neither is fatal. A log that went through a newline conversion is
refused with a FormatError saying so: LF -> CR-LF (every LF after a CR), or CR-LF -> LF (at least two
corrupt frames become valid when a CR is put back before one of their LF bytes, :func:`lost_cr_frames`).
"""

from __future__ import annotations

import hashlib
import math
import struct
from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table
from ..errors import FormatError
from ._flight_common import check_newline_conversion, check_not_empty, collapse_defects, newline_conversion, spans
from ._flight_tlog import TlogColumns, decode_tlog
from .registry import register

__all__ = ["MAVLINK_UNITS", "TlogIngester", "lost_cr_frames", "read_tlog", "tables_from_columns"]

_D = math.pi / 180.0
#: MAVLink unit string -> (factor to SI, SI unit)
MAVLINK_UNITS: dict[str, tuple[float, str]] = {
    "s": (1.0, "s"), "ms": (1e-3, "s"), "us": (1e-6, "s"), "ns": (1e-9, "s"), "cs": (1e-2, "s"), "ds": (0.1, "s"),
    "m": (1.0, "m"), "cm": (1e-2, "m"), "mm": (1e-3, "m"), "dm": (0.1, "m"), "dam": (10.0, "m"),
    "m/s": (1.0, "m/s"), "cm/s": (1e-2, "m/s"), "mm/s": (1e-3, "m/s"), "dm/s": (0.1, "m/s"),
    "m/s*5": (0.2, "m/s"), "m/s/s": (1.0, "m/s^2"), "mG": (9.80665e-3, "m/s^2"),
    "rad": (1.0, "rad"), "deg": (_D, "rad"), "cdeg": (_D / 100.0, "rad"), "deg/2": (_D * 2.0, "rad"),
    "rad/s": (1.0, "rad/s"), "mrad/s": (1e-3, "rad/s"), "deg/s": (_D, "rad/s"), "ddeg/s": (_D / 10.0, "rad/s"),
    "degE7": (1e-7, "deg"), "degE5": (1e-5, "deg"), "gauss": (1e-4, "T"), "mgauss": (1e-7, "T"),
    "degC": (1.0, "degC"), "cdegC": (1e-2, "degC"), "V": (1.0, "V"), "mV": (1e-3, "V"), "cV": (1e-2, "V"),
    "A": (1.0, "A"), "cA": (1e-2, "A"), "mA": (1e-3, "A"), "mAh": (3.6, "C"), "hJ": (100.0, "J"), "W": (1.0, "W"),
    "Pa": (1.0, "Pa"), "hPa": (100.0, "Pa"), "kPa": (1e3, "Pa"), "mbar": (100.0, "Pa"), "%": (1.0, "%"),
    "c%": (1e-2, "%"), "d%": (0.1, "%"), "rpm": (2.0 * math.pi / 60.0, "rad/s"), "Hz": (1.0, "Hz"),
    "kg": (1.0, "kg"), "g": (1e-3, "kg"), "l": (1e-3, "m^3"), "cm^2": (1e-4, "m^2"), "cm^3": (1e-6, "m^3"),
    "cm^3/min": (1e-6 / 60.0, "m^3/s"), "bytes": (1.0, "B"), "bits/s": (1.0, "bit/s"), "KiB/s": (1024.0, "B/s"),
    "MiB": (1048576.0, "B"), "MiB/s": (1048576.0, "B/s"), "pix": (1.0, "pix"), "dB": (1.0, "dB"),
}
#: fields whose definition carries no unit although the autopilot sends a known one
FIELD_UNITS: dict[str, dict[str, str]] = {
    "RAW_IMU": {"xacc": "mG", "yacc": "mG", "zacc": "mG", "xgyro": "mrad/s", "ygyro": "mrad/s",
                "zgyro": "mrad/s", "xmag": "mgauss", "ymag": "mgauss", "zmag": "mgauss"},
    "VFR_HUD": {"airspeed": "m/s", "groundspeed": "m/s", "heading": "deg", "throttle": "%", "alt": "m",
                "climb": "m/s"},
}
_AUTOPILOT_INVALID = 8
_ALWAYS_SPLIT = {"NAMED_VALUE_FLOAT", "NAMED_VALUE_INT"}  # one table per name, whatever the count


def _field_unit(msg: str, fname: str, cls: Any) -> str | None:
    u = FIELD_UNITS.get(msg, {}).get(fname)
    if u is None and cls is not None:
        u = getattr(cls, "fieldunits_by_name", {}).get(fname)
    return u


def _main_source(dec: TlogColumns) -> tuple[int, int] | None:
    hb = dec.columns.get("HEARTBEAT")
    if hb is not None and hb["_t_s"].size:
        ok = hb["autopilot"] != _AUTOPILOT_INVALID if "autopilot" in hb else np.ones(hb["_t_s"].size, bool)
        if ok.any():
            pairs = hb["_sysid"][ok].astype(np.int64) * 256 + hb["_compid"][ok]
            vals, cnt = np.unique(pairs, return_counts=True)
            best = int(vals[np.argmax(cnt)])
            return best // 256, best % 256
    tot: dict[tuple[int, int], int] = {}
    for name, cols in dec.columns.items():
        if name == "BAD_DATA":
            continue
        pairs = cols["_sysid"].astype(np.int64) * 256 + cols["_compid"]
        vals, cnt = np.unique(pairs, return_counts=True)
        for v, c in zip(vals.tolist(), cnt.tolist()):
            tot[(v // 256, v % 256)] = tot.get((v // 256, v % 256), 0) + c
    return max(tot, key=tot.get) if tot else None


def tables_from_columns(dec: TlogColumns) -> tuple[dict[str, Table], dict[str, Any]]:
    """Split decoded columns into SI tables by source and instance; returns (tables, meta)."""
    main = _main_source(dec)
    tables: dict[str, Table] = {}
    sources: dict[str, int] = {}
    for name in list(dec.columns):
        if name == "BAD_DATA":
            continue
        cols = dec.columns.pop(name)  # raw columns go as their tables are made (peak memory)
        cls = dec.classes.get(name)
        fields = [k for k in cols if not k.startswith("_")]
        conv: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for f in fields:
            v = cols[f]
            u = _field_unit(name, f, cls)
            if v.dtype == object:
                conv[f], units[f] = v, ""
                continue
            if u is None or u == "":
                conv[f], units[f] = v, "1"
                continue
            factor, si = MAVLINK_UNITS.get(u, (1.0, u))
            conv[f] = v.astype(float) * factor if factor != 1.0 else v
            units[f] = si
        src = cols["_sysid"].astype(np.int64) * 256 + cols["_compid"]
        inst_field = getattr(cls, "instance_field", None) if cls is not None else None
        if inst_field not in conv:
            inst_field = None
        for s in np.unique(src).tolist():
            sel_src = src == s
            sysid, compid = s // 256, s % 256
            sources[f"{sysid}/{compid}"] = sources.get(f"{sysid}/{compid}", 0) + int(sel_src.sum())
            suffix = "" if (sysid, compid) == main else f"@{sysid}/{compid}"
            uniq = list(dict.fromkeys(conv[inst_field][sel_src].tolist())) if inst_field else []
            if inst_field is None or (len(uniq) < 2 and name not in _ALWAYS_SPLIT):
                groups = [("", sel_src)]
            else:
                keys = conv[inst_field]
                groups = [(f"[{k}]", sel_src & (keys == k)) for k in uniq]
            for tag, sel in groups:
                tname = f"{name}{tag}{suffix}"
                meta = {"message": name, "sysid": sysid, "compid": compid,
                        "msgid": int(getattr(cls, "id", -1)) if cls is not None else -1}
                if sel.all():  # one source, one instance: no selection copy (Table copies once)
                    tables[tname] = Table(tname, cols["_t_s"], conv, units, meta)
                else:
                    tables[tname] = Table(tname, cols["_t_s"][sel], {k: v[sel] for k, v in conv.items()},
                                          units, meta)
    meta = {"dialect": f"ardupilotmega (MAVLink {dec.dialect})", "sources": sources,
            "main_source": f"{main[0]}/{main[1]}" if main else None,
            "frames_via_pymavlink": dec.n_pymavlink}
    return tables, meta


def _looks_like_tlog(head: bytes) -> float:
    """Confidence from the first frames: time stamp, magic, and the chain of frame lengths."""
    if len(head) < 8 + 8:
        return 0.0
    pos, good = 0, 0
    t0 = None
    while pos + 8 + 8 <= len(head) and good < 6:
        magic = head[pos + 8]
        if magic == 0xFE:
            flen = 6 + head[pos + 9] + 2
        elif magic == 0xFD:
            flen = 10 + head[pos + 9] + 2 + (13 if head[pos + 10] & 1 else 0)
        else:
            break
        t = struct.unpack(">Q", head[pos:pos + 8])[0] * 1e-6
        if t0 is None:
            t0 = t
        elif abs(t - t0) > 3 * 86400:
            break
        good += 1
        pos += 8 + flen
    if good >= 3 or (good >= 1 and pos >= len(head) - 8):
        return 0.95
    if good == 2 or (good == 1 and pos + 16 > len(head)):  # a tiny log: one or two frames and a tail
        return 0.6
    return 0.0


def _frames(dec: TlogColumns) -> int:
    """Valid frames decoded (BAD_DATA excluded)."""
    return sum(c for k, c in dec.counts.items() if k != "BAD_DATA")


def _good_at(dec: TlogColumns, offset: int) -> bool:
    """Whether a valid frame starts at byte ``offset`` of the decoded buffer."""
    return any(offset in cols["_offset"] for name, cols in dec.columns.items()
               if name != "BAD_DATA" and "_offset" in cols)


_LOST_CR_MAX_CHECKS = 200  #: corrupt frames tried for a lost CR (bounds the cost on a badly damaged log)


def lost_cr_frames(buf: bytes, bad: list[tuple[int, int, str, float]]) -> tuple[int, int, int | None]:
    """How many corrupt frames become valid when one CR is put back before an LF in them: ``(tried, repaired,
    byte offset of the first LF it was put back before)``.

    A CR-LF -> LF conversion (git ``autocrlf``, ``dos2unix``) deletes the CR of every CR-LF pair; each frame
    that held one then fails its CRC. Putting the CR back makes such a frame valid again, while for a frame
    damaged otherwise the chance that one inserted byte satisfies the CRC-16 is about 2^-16 per try.
    """
    tried = repaired = 0
    first: int | None = None
    for off, nbytes, _, _ in bad[:_LOST_CR_MAX_CHECKS]:
        lo, hi = max(0, off - 8), min(len(buf), off + nbytes + 1)
        lfs = [q for q in range(max(off, 1), hi) if buf[q] == 0x0A and buf[q - 1] != 0x0D]
        if not lfs:
            continue
        win = bytes(buf[lo:hi + 600])
        if _good_at(decode_tlog(win), off - lo):  # read alone, the frame passes: not what failed in the file
            continue
        tried += 1
        for q in lfs:
            k = q - lo
            # the very frame that failed now passes its CRC (not some other frame found by a shifted resync)
            if _good_at(decode_tlog(win[:k] + b"\r" + win[k:]), off - lo):
                repaired += 1
                first = q if first is None else first
                break
    return tried, repaired, first


def read_tlog(path: str | Path) -> Recording:
    """Read a MAVLink telemetry log.

    Parameters
    ----------
    path : str or Path
        The ``.tlog`` file (no magic: detected from its first time stamps and frames).

    Returns
    -------
    Recording
        One table per message type (SI), with the log's metadata and defects.
    """
    path = Path(path)
    try:
        buf = path.read_bytes()
    except OSError as exc:
        raise FormatError(path, problem=f"cannot read: {exc.strerror or exc}") from None
    check_not_empty(path, len(buf), "a MAVLink telemetry log")
    dec = decode_tlog(buf)
    good = _frames(dec)
    if good == 0:
        if newline_conversion(buf) is not None and _frames(decode_tlog(buf.replace(b"\r\n", b"\n"))):
            check_newline_conversion(path, buf, "a binary MAVLink telemetry log")  # frames once undone
        raise FormatError(path, "byte 0", found=f"no valid MAVLink frame in {len(buf)} bytes",
                          expected="8-byte big-endian time stamps each followed by a 0xFE/0xFD MAVLink frame")
    check_newline_conversion(path, buf, "a binary MAVLink telemetry log")  # frames found: it is a tlog
    if dec.bad and b"\n" in buf:
        tried, repaired, at = lost_cr_frames(buf, dec.bad)
        if repaired >= 2:  # one repair by chance is ~2^-16; two are a conversion
            raise FormatError(path, f"byte {at}",
                              found=f"{repaired} of {tried} corrupt frames with an LF byte become valid when a CR "
                                    "is put back before it (the first at this LF): the file went through a "
                                    "text-mode newline conversion "
                                    "(CR-LF -> LF), which deleted bytes",
                              expected="a binary MAVLink telemetry log (copy the original again in binary mode; in "
                                       "git, mark *.tlog as binary)")
    tables, meta = tables_from_columns(dec)
    defects = [Defect("bad_data", f"BAD_DATA ({reason}), {nbytes} bytes skipped", location=f"byte {off}",
                      t_start_s=t, count=int(nbytes)) for off, nbytes, reason, t in dec.bad]
    if dec.truncated is not None:
        defects.append(Defect("truncated", f"last frame cut short ({dec.truncated[1]} bytes)",
                              location=f"byte {dec.truncated[0]}", count=1))
    for tname, tab in tables.items():
        back = np.diff(tab.t_s) < 0
        if back.any():
            k = int(np.argmax(back))
            defects.append(Defect("non_monotonic", f"{int(back.sum())} backward time steps", channel=tname,
                                  t_start_s=float(tab.t_s[k]), count=int(back.sum())))
    meta["spans"] = spans(tables)
    return Recording(path=path, format="tlog", tables=tables, sha256=hashlib.sha256(buf).hexdigest(),
                     meta=meta, defects=tuple(collapse_defects(defects)), messages=dict(dec.counts))


class TlogIngester:
    """Registry entry for MAVLink telemetry logs."""

    name = "tlog"
    extensions = (".tlog", ".mavlink", ".raw")

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is a MAVLink telemetry log."""
        score = _looks_like_tlog(head)
        if score == 0.0 and newline_conversion(head) is not None:  # a CR-LF copy: read() says so
            score = 0.5 * _looks_like_tlog(head.replace(b"\r\n", b"\n"))
        return score

    def read(self, path: Path) -> Recording:
        # no options: campaign.read_recording passes only the sidecar options a reader accepts
        """Read a MAVLink telemetry log (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_tlog(path)


register(TlogIngester())
