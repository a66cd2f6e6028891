"""Writers of flight logs: ArduPilot DataFlash ``.bin``, MAVLink ``.tlog``, PX4 ULog (MCAP: ``writers``).

Each writer takes SI values and writes them as the autopilot does, so that the chain is tested in the real
formats; tests read every output back with the reference library (pymavlink, pyulog, mcap).

* :func:`write_dataflash` -- ``A3 95 <type>`` records: FMT for every type, UNIT and MULT tables, FMTU per
  type, then the data in time order (vectorised: a 100 MB log is written in seconds). Message layouts are
  those of ArduPilot 4.x (``IMU``, ``XKF1``, ``BARO``, ``RCOU``, ``MODE``, ``ISBH``/``ISBD``, ...): see
  :data:`DATAFLASH_TYPES`.
* :func:`write_tlog` -- 8-byte big-endian µs stamps, each followed by a MAVLink 2 frame built by pymavlink
  (``HEARTBEAT``, ``SCALED_IMU``, ``LOCAL_POSITION_NED``, ``SERVO_OUTPUT_RAW``, ``NAMED_VALUE_FLOAT``,
  ``SYSTEM_TIME``, ...).
* :func:`write_ulog` -- a ULog file (header, flag bits, formats, subscriptions, data messages) with
  ``sensor_combined``, ``vehicle_local_position`` and ``actuator_outputs``.
"""

from __future__ import annotations

import struct
from os import PathLike
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["DATAFLASH_TYPES", "DataflashStream", "write_dataflash", "write_tlog", "write_ulog", "ulog_stream"]

_DF_HEAD = b"\xa3\x95"
_DF_CHARS = {"b": "i1", "B": "u1", "h": "<i2", "H": "<u2", "i": "<i4", "I": "<u4", "f": "<f4", "d": "<f8",
             "n": "S4", "N": "S16", "Z": "S64", "c": "<i2", "C": "<u2", "e": "<i4", "E": "<u4", "L": "<i4",
             "M": "u1", "q": "<i8", "Q": "<u8", "a": ("<i2", (32,))}
_DF_SCALE = {"c": 100.0, "C": 100.0, "e": 100.0, "E": 100.0, "L": 1e7}

#: name -> (type id, format, labels, unit ids, multiplier ids) of ArduPilot 4.x messages
DATAFLASH_TYPES: dict[str, tuple[int, str, str, str, str]] = {
    "PARM": (32, "QNff", "TimeUS,Name,Value,Default", "s---", "F---"),
    "XKF1": (44, "QBccCfffffffccce", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH",
             "s#ddhnnnnmmmkkkm", "F-BBB0000000BBBB"),
    "BARO": (65, "QBffcfIffB", "TimeUS,I,Alt,Press,Temp,CRt,SMS,Offset,GndTemp,Health", "s#mPOnsmO-",
             "F-00B0C?0-"),
    "RCOU": (62, "QHHHHHHHHHHHHHH", "TimeUS,C1,C2,C3,C4,C5,C6,C7,C8,C9,C10,C11,C12,C13,C14",
             "sYYYYYYYYYYYYYY", "F--------------"),
    "ATT": (72, "QffffffB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,AEKF", "sddddhh-", "F000000-"),
    "ESC": (86, "QBffffcfcf", "TimeUS,Instance,RPM,RawRPM,Volt,Curr,Temp,CTot,MotTemp,Err", "s#qqvAOaO%",
            "F-00--BCB-"),
    "FMTU": (118, "QBNN", "TimeUS,FmtType,UnitIds,MultIds", "s---", "F---"),
    "UNIT": (119, "QbZ", "TimeUS,Id,Label", "s--", "F--"),
    "MULT": (120, "Qbd", "TimeUS,Id,Mult", "s--", "F--"),
    "MODE": (122, "QMBB", "TimeUS,Mode,ModeNum,Rsn", "s---", "F---"),
    "IMU": (163, "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz",
            "s#EEEooo--O--zz", "F-000000-----00"),
    "ISBH": (164, "QHBBHHQf", "TimeUS,N,type,instance,mul,smp_cnt,SampleUS,smp_rate", "s-----sz", "F-----F-"),
    "ISBD": (165, "QHHaaa", "TimeUS,N,seqno,x,y,z", "s--ooo", "F--???"),
}
_UNITS = {"-": "", "#": "instance", "s": "s", "E": "rad/s", "o": "m/s/s", "n": "m/s", "m": "m", "d": "deg",
          "h": "degheading", "P": "Pa", "k": "deg/s", "Y": "us", "q": "rpm", "v": "V", "A": "A", "O": "degC", "a": "Ah",
          "%": "%", "z": "Hz", "?": "UNKNOWN"}
_MULTS = {"-": 0.0, "?": 1.0, "0": 1.0, "B": 1e-2, "C": 1e-3, "F": 1e-6}


def _df_dtype(fmt: str, labels: Sequence[str]) -> np.dtype:
    fields = [("h0", "u1"), ("h1", "u1"), ("typ", "u1")]
    for ch, lab in zip(fmt, labels):
        spec = _DF_CHARS[ch]
        fields.append((lab, spec[0], spec[1]) if isinstance(spec, tuple) else (lab, spec))
    return np.dtype(fields)


class DataflashStream:
    """One message type's records: ``name`` (a key of :data:`DATAFLASH_TYPES`), time [s], field values.

    ``values`` maps labels to arrays in the units the log stores (``deg``, ``us``, ``m/s/s``: what the
    FMTU unit says, before its multiplier); fields not given are 0. ``TimeUS`` comes from ``t_s``.
    """

    def __init__(self, name: str, t_s: np.ndarray, values: Mapping[str, Any]):
        if name not in DATAFLASH_TYPES:
            raise ValueError(f"unknown DataFlash type {name!r}; expected one of {', '.join(DATAFLASH_TYPES)}")
        self.name = name
        self.t_s = np.asarray(t_s, float)
        self.values = dict(values)

    def records(self) -> np.ndarray:
        """The records as a structured array (header bytes included)."""
        tid, fmt, labels, _, _ = DATAFLASH_TYPES[self.name]
        labs = labels.split(",")
        dt = _df_dtype(fmt, labs)
        rec = np.zeros(self.t_s.size, dtype=dt)
        rec["h0"], rec["h1"], rec["typ"] = 0xA3, 0x95, tid
        rec["TimeUS"] = np.round(self.t_s * 1e6).astype(np.uint64)
        for lab, ch in zip(labs, fmt):
            if lab == "TimeUS" or lab not in self.values:
                continue
            v = self.values[lab]
            if ch in "nNZ":
                rec[lab] = np.broadcast_to(np.asarray(v, dtype=dt[lab]), rec.shape)
                continue
            v = np.asarray(v, float) * _DF_SCALE.get(ch, 1.0)
            if dt[lab].base.kind in "iu":
                info = np.iinfo(dt[lab].base)
                v = np.clip(np.round(v), info.min, info.max)
            rec[lab] = v
        return rec


def _fmt_record(name: str) -> bytes:
    tid, fmt, labels, _, _ = DATAFLASH_TYPES[name]
    length = _df_dtype(fmt, labels.split(",")).itemsize
    return _DF_HEAD + bytes([128]) + struct.pack("<BB4s16s64s", tid, length, name.encode(), fmt.encode(),
                                                  labels.encode())


def write_dataflash(path: str | PathLike[str], streams: Sequence[DataflashStream],
                    params: Mapping[str, float] | None = None) -> Path:
    """Write an ArduPilot DataFlash ``.bin`` log.

    Parameters
    ----------
    streams : sequence of DataflashStream
        The data; records of all streams are interleaved in time order (stable: a stream given first
        comes first at equal times).
    params : mapping, optional
        ``PARM`` records at t = 0 (``INS_ACCEL_FILTER = 20`` ...).
    path : str or PathLike
        The log to write.

    Returns
    -------
    Path
        The written log.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    used = ["FMT"] + sorted({"UNIT", "MULT", "FMTU", "PARM"} | {s.name for s in streams},
                            key=lambda n: DATAFLASH_TYPES[n][0])
    head = bytearray(_DF_HEAD + bytes([128]) + struct.pack("<BB4s16s64s", 128, 89, b"FMT", b"BBnNZ",
                                                            b"Type,Length,Name,Format,Columns"))
    for n in used[1:]:
        head += _fmt_record(n)
    pre = [DataflashStream("UNIT", np.zeros(len(_UNITS)), {"Id": [ord(k) for k in _UNITS],
                                                           "Label": list(_UNITS.values())}),
           DataflashStream("MULT", np.zeros(len(_MULTS)), {"Id": [ord(k) for k in _MULTS],
                                                           "Mult": list(_MULTS.values())}),
           DataflashStream("FMTU", np.zeros(len(used) - 1), {
               "FmtType": [DATAFLASH_TYPES[n][0] for n in used[1:]],
               "UnitIds": [DATAFLASH_TYPES[n][3] for n in used[1:]],
               "MultIds": [DATAFLASH_TYPES[n][4] for n in used[1:]]})]
    if params:
        pre.append(DataflashStream("PARM", np.zeros(len(params)), {"Name": list(params), "Value": list(params.values()),
                                                                   "Default": list(params.values())}))
    for s in pre:
        head += s.records().tobytes()
    # the data: every record's bytes at its offset in time order
    recs = [s.records() for s in streams]
    times = np.concatenate([s.t_s for s in streams]) if streams else np.zeros(0)
    which = np.concatenate([np.full(r.size, i) for i, r in enumerate(recs)]) if recs else np.zeros(0, int)
    lens = np.concatenate([np.full(r.size, r.dtype.itemsize) for r in recs]) if recs else np.zeros(0, int)
    order = np.lexsort((which, times))
    offs = np.zeros(order.size, dtype=np.int64)
    offs[order] = np.concatenate([[0], np.cumsum(lens[order])[:-1]]) if order.size else offs
    body = np.zeros(int(lens.sum()), dtype=np.uint8)
    start = 0
    for r in recs:
        rows = r.view(np.uint8).reshape(r.size, r.dtype.itemsize)
        o = offs[start:start + r.size]
        body[o[:, None] + np.arange(r.dtype.itemsize)[None, :]] = rows
        start += r.size
    with open(path, "wb") as fh:
        fh.write(bytes(head))
        fh.write(body.tobytes())
    return path


# ----------------------------------------------------------------------------------------------------- tlog
def write_tlog(path: str | PathLike[str], messages: Sequence[tuple[float, str, Mapping[str, Any]]], *,
               start_s: float = 1.7e9, sysid: int = 1, compid: int = 1) -> Path:
    """Write a MAVLink 2 telemetry log as QGroundControl / MAVProxy do.

    Parameters
    ----------
    messages : sequence of (t_s, NAME, fields)
        Message time [s from ``start_s``], MAVLink name (``"SCALED_IMU"``) and field values in MAVLink's
        own units (mG, cm/s, µs ...), as pymavlink's ``<name>_encode`` takes them. Sorted by time here.
    start_s : float
        The tlog's epoch of ``t_s = 0`` [s since the UNIX epoch] (the ground station's clock).
    path : str or PathLike
        The log to write.
    sysid, compid : int
        MAVLink system and component ids of every message.

    Returns
    -------
    Path
        The written log.
    """
    from pymavlink.dialects.v20 import ardupilotmega as mav

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    link = mav.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    out = bytearray()
    for t, name, fields in sorted(messages, key=lambda m: m[0]):
        cls = getattr(mav, f"MAVLink_{name.lower()}_message")
        args = [fields.get(f, 0) for f in cls.fieldnames]
        msg = cls(*args)
        frame = msg.pack(link)
        link.seq = (link.seq + 1) % 256
        out += struct.pack(">Q", int(round((start_s + t) * 1e6))) + frame
    path.write_bytes(bytes(out))
    return path


# ----------------------------------------------------------------------------------------------------- ULog
_ULOG_TYPES = {"uint64_t": "<u8", "int64_t": "<i8", "float": "<f4", "double": "<f8", "uint32_t": "<u4",
               "int32_t": "<i4", "uint16_t": "<u2", "int16_t": "<i2", "uint8_t": "u1", "int8_t": "i1",
               "bool": "u1"}


def ulog_stream(name: str, fields: Sequence[tuple[str, str, int]], t_s: np.ndarray,
                values: Mapping[str, Any]) -> dict[str, Any]:
    """A ULog topic: ``fields`` = ``[(type, name, array length or 0), ...]`` after ``timestamp``."""
    return {"name": name, "fields": list(fields), "t_s": np.asarray(t_s, float), "values": dict(values)}


def write_ulog(path: str | PathLike[str], streams: Sequence[Mapping[str, Any]],
               info: Mapping[str, str] | None = None) -> Path:
    """Write a ULog (version 1) file: definitions, one subscription per stream, data in time order."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    t_first = min((float(s["t_s"][0]) for s in streams if len(s["t_s"])), default=0.0)
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", int(t_first * 1e6)))

    def msg(kind: bytes, payload: bytes) -> bytes:
        return struct.pack("<H", len(payload)) + kind + payload

    out += msg(b"B", bytes(8) + bytes(8) + bytes(24))  # flag bits: no incompat/appended data
    for key, value in (info or {"sys_name": "PX4", "ver_hw": "SITL"}).items():
        k = f"char[{len(value)}] {key}".encode()
        out += msg(b"I", bytes([len(k)]) + k + value.encode())
    recs = []
    for msg_id, s in enumerate(streams):
        fdef = ";".join(["uint64_t timestamp"] + [f"{t}[{n}] {f}" if n else f"{t} {f}" for t, f, n in s["fields"]])
        out += msg(b"F", f"{s['name']}:{fdef};".encode())
        dt = np.dtype([("size", "<u2"), ("kind", "u1"), ("msg_id", "<u2"), ("timestamp", "<u8")] +
                      [(f, _ULOG_TYPES[t], (n,)) if n else (f, _ULOG_TYPES[t]) for t, f, n in s["fields"]])
        r = np.zeros(len(s["t_s"]), dtype=dt)
        r["size"], r["kind"], r["msg_id"] = dt.itemsize - 3, ord("D"), msg_id
        r["timestamp"] = np.round(np.asarray(s["t_s"]) * 1e6).astype(np.uint64)
        for t, f, n in s["fields"]:
            if f in s["values"]:
                r[f] = np.asarray(s["values"][f])
        recs.append(r)
    for msg_id, s in enumerate(streams):  # subscriptions open the data section, after every format
        out += msg(b"A", struct.pack("<BH", 0, msg_id) + s["name"].encode())
    times = np.concatenate([r["timestamp"] for r in recs]).astype(np.int64) if recs else np.zeros(0, np.int64)
    which = np.concatenate([np.full(r.size, i) for i, r in enumerate(recs)]) if recs else np.zeros(0, int)
    index = np.concatenate([np.arange(r.size) for r in recs]) if recs else np.zeros(0, int)
    chunks = [r.tobytes() for r in recs]
    sizes = [r.dtype.itemsize for r in recs]
    for k in np.lexsort((which, times)):
        i, j = int(which[k]), int(index[k])
        out += chunks[i][j * sizes[i]:(j + 1) * sizes[i]]
    path.write_bytes(bytes(out))
    return path
