"""PX4 ULog files (``.ulg``), through pyulog.

Tables
------
One table per topic and instance: ``"vehicle_attitude"`` when the topic has only instance 0, else
``"sensor_accel[0]"``, ``"sensor_accel[1]"``. Columns keep pyulog's field names (``"q[0]"``,
``"accelerometer_m_s2[2]"``). ``Recording.messages`` counts rows per table.

Time
----
``t_s = timestamp / 1e6`` (boot-relative); the ``timestamp`` column itself is not repeated; other
time fields (``timestamp_sample``, ``*_us``) are converted to seconds.

Units
-----
From PX4 naming conventions (:data:`SUFFIX_UNITS`): ``_m_s2`` m/s^2, ``_rad_s`` rad/s, ``_m_s`` m/s,
``_rad`` rad, ``_m`` m, ``_ga`` gauss -> T, ``_deg`` -> rad, ``_us`` -> s, ``_pa`` Pa, ``_v`` V,
``_a`` A, ``_c`` degC; plus a few well-known topics (:data:`TOPIC_UNITS`: local position, attitude
quaternion, angular velocity, sensor_combined; latitude/longitude stay in degrees). Anything else keeps its logged value with unit ``"?"``.

Defects
-------
Each dropout pyulog reports is a ``dropout`` Defect (time and duration); a file pyulog flags as
corrupt is a ``corrupt`` Defect (what could be read is kept).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..data import Defect, Recording, Table
from ..errors import FormatError
from ._flight_common import check_newline_conversion, check_not_empty, collapse_defects, spans
from .registry import register

__all__ = ["MAGIC", "SUFFIX_UNITS", "TOPIC_UNITS", "ULogIngester", "read_ulog"]

MAGIC = b"ULog\x01\x12\x35"
_D = math.pi / 180.0
#: field-name suffix -> (factor to SI, SI unit), longest suffix first
SUFFIX_UNITS: list[tuple[str, tuple[float, str]]] = [
    ("_m_s2", (1.0, "m/s^2")), ("_rad_s2", (1.0, "rad/s^2")), ("_rad_s", (1.0, "rad/s")),
    ("_m_s", (1.0, "m/s")), ("_deg_s", (_D, "rad/s")), ("_rad", (1.0, "rad")), ("_deg", (_D, "rad")),
    ("_ga", (1e-4, "T")), ("_gauss", (1e-4, "T")), ("_us", (1e-6, "s")), ("_ms", (1e-3, "s")),
    ("_pa", (1.0, "Pa")), ("_hpa", (100.0, "Pa")), ("_v", (1.0, "V")), ("_a", (1.0, "A")),
    ("_c", (1.0, "degC")), ("_celcius", (1.0, "degC")), ("_hz", (1.0, "Hz")), ("_m", (1.0, "m")),
    ("_s", (1.0, "s")), ("_n", (1.0, "N")), ("_nm", (1.0, "N*m")),
]
#: well-known topics whose fields carry no unit suffix
TOPIC_UNITS: dict[str, dict[str, str]] = {
    "vehicle_local_position": {"x": "m", "y": "m", "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
                               "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "heading": "rad",
                               "dist_bottom": "m", "z_deriv": "m/s", "eph": "m", "epv": "m",
                               "ref_lat": "deg", "ref_lon": "deg", "ref_alt": "m"},
    "vehicle_attitude": {"q": "1", "delta_q_reset": "1", "rollspeed": "rad/s", "pitchspeed": "rad/s",
                         "yawspeed": "rad/s"},
    "sensor_combined": {"gyro_rad": "rad/s", "gyro_integral_dt": "us", "accelerometer_integral_dt": "us",
                        "accelerometer_timestamp_relative": "us"},
    "vehicle_attitude_setpoint": {"q_d": "1", "roll_body": "rad", "pitch_body": "rad", "yaw_body": "rad"},
    "vehicle_angular_velocity": {"xyz": "rad/s", "xyz_derivative": "rad/s^2"},
    "vehicle_acceleration": {"xyz": "m/s^2"},
    "sensor_accel": {"x": "m/s^2", "y": "m/s^2", "z": "m/s^2", "temperature": "degC"},
    "sensor_gyro": {"x": "rad/s", "y": "rad/s", "z": "rad/s", "temperature": "degC"},
    "sensor_mag": {"x": "gauss", "y": "gauss", "z": "gauss", "temperature": "degC"},
    "vehicle_odometry": {"position": "m", "q": "1", "velocity": "m/s", "angular_velocity": "rad/s"},
}
_FACTORS = {"m": (1.0, "m"), "m/s": (1.0, "m/s"), "m/s^2": (1.0, "m/s^2"), "rad": (1.0, "rad"),
            "rad/s": (1.0, "rad/s"), "rad/s^2": (1.0, "rad/s^2"), "1": (1.0, "1"), "degC": (1.0, "degC"),
            "gauss": (1e-4, "T"), "us": (1e-6, "s"), "deg": (1.0, "deg")}
_INDEX = re.compile(r"\[\d+\]$")


@functools.lru_cache(maxsize=4096)
def _unit(topic: str, field: str) -> tuple[float, str]:
    base = _INDEX.sub("", field)
    if base in TOPIC_UNITS.get(topic, {}):
        return _FACTORS[TOPIC_UNITS[topic][base]]
    if base.startswith("timestamp") or base.endswith("_timestamp") or base.endswith("timestamp_relative"):
        return 1e-6, "s"
    low = base.lower()
    for suffix, fu in SUFFIX_UNITS:
        if low.endswith(suffix) and len(low) > len(suffix):
            return fu
    return 1.0, "?"


def read_ulog(path: str | Path) -> Recording:
    """Read a PX4 ULog file.

    Parameters
    ----------
    path : str or Path
        The ``.ulg`` file.

    Returns
    -------
    Recording
        One table per topic (SI), with the log's metadata and defects.
    """
    path = Path(path)
    try:
        buf = path.read_bytes()
    except OSError as exc:
        raise FormatError(path, problem=f"cannot read: {exc.strerror or exc}") from None
    check_not_empty(path, len(buf), "a ULog file")
    if not buf.startswith(MAGIC):
        raise FormatError(path, "byte 0", found=f"{buf[:8]!r}", expected=f"the ULog magic {MAGIC!r}")
    check_newline_conversion(path, buf, "a binary ULog file")
    from pyulog import ULog

    quiet = io.StringIO()  # pyulog prints its warnings; they become Defects below
    try:
        with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
            ulog = ULog(io.BytesIO(buf))
    except Exception as exc:  # pyulog raises assorted types on damaged headers/definitions
        raise FormatError(path, problem=f"pyulog cannot parse it ({type(exc).__name__}: {exc})",
                          expected="a ULog file with valid header and definitions") from None
    defects: list[Defect] = []
    instances: dict[str, set[int]] = {}
    for d in ulog.data_list:
        instances.setdefault(d.name, set()).add(d.multi_id)
    tables: dict[str, Table] = {}
    counts: dict[str, int] = {}
    for d in ulog.data_list:
        multi = instances[d.name] != {0}
        tname = f"{d.name}[{d.multi_id}]" if multi else d.name
        ts = d.data.get("timestamp")
        if ts is None:
            defects.append(Defect("undecodable", "topic has no timestamp field", channel=tname,
                                  count=len(next(iter(d.data.values()), []))))
            continue
        t_s = ts.astype(np.float64) / 1e6
        cols: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for field, arr in d.data.items():
            if field == "timestamp":
                continue
            factor, unit = _unit(d.name, field)
            if arr.dtype.kind in "iuf" and factor != 1.0:
                arr = arr.astype(np.float64) * factor
            elif arr.dtype.kind not in "iufb":
                arr = arr.astype(object)
                unit = ""
            cols[field], units[field] = arr, unit
        tables[tname] = Table(tname, t_s, cols, units, {"topic": d.name, "multi_id": d.multi_id,
                                                        "msg_id": d.msg_id})
        counts[tname] = int(ts.size)
        back = np.diff(t_s) < 0
        if back.any():
            k = int(np.argmax(back))
            defects.append(Defect("non_monotonic", f"{int(back.sum())} backward time steps", channel=tname,
                                  t_start_s=float(t_s[k]), count=int(back.sum())))
    for drop in ulog.dropouts:
        t0 = drop.timestamp / 1e6
        defects.append(Defect("dropout", f"logger dropped data for {drop.duration} ms", t_start_s=t0,
                              t_end_s=t0 + drop.duration / 1e3, count=1))
    if ulog.file_corruption:
        defects.append(Defect("corrupt", "pyulog detected corruption; the readable part is loaded",
                              count=1))
    cut = _cut_message(buf)
    if cut is not None:
        defects.append(Defect("truncated", f"last message cut short by the end of the file "
                                           f"({len(buf) - cut} bytes of it present)", location=f"byte {cut}",
                              count=1))
    warn = quiet.getvalue().strip()
    if warn and not ulog.file_corruption and "corrupt" in warn.lower():
        defects.append(Defect("corrupt", warn.splitlines()[0][:200], count=1))
    meta: dict[str, Any] = {
        "info": {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in ulog.msg_info_dict.items()},
        "params": dict(ulog.initial_parameters),
        "logged_messages": [m.message for m in ulog.logged_messages[:20]],
        "start_timestamp_s": ulog.start_timestamp / 1e6, "last_timestamp_s": ulog.last_timestamp / 1e6,
        "appended_offsets": list(getattr(ulog, "_appended_offsets", [])),
        "spans": spans(tables),
    }
    if not tables:
        raise FormatError(path, "byte 0", found="no data messages", expected="logged topics")
    return Recording(path=path, format="ulog", tables=tables, sha256=hashlib.sha256(buf).hexdigest(),
                     meta=meta, defects=tuple(collapse_defects(defects)), messages=counts)


def _cut_message(buf: bytes) -> int | None:
    """Offset of a last message that runs past the end of the file (pyulog drops it silently)."""
    n = len(buf)
    pos = 16  # file header: magic, version, timestamp
    while pos + 3 <= n:
        size = buf[pos] | (buf[pos + 1] << 8)
        end = pos + 3 + size
        if end > n:
            return pos
        pos = end
    return pos if pos < n else None


class ULogIngester:
    """Registry entry for PX4 ULog files."""

    name = "ulog"
    extensions = (".ulg", ".ulog")

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is a PX4 ULog."""
        return 1.0 if head.startswith(MAGIC) else 0.0

    def read(self, path: Path) -> Recording:
        # no options: campaign.read_recording passes only the sidecar options a reader accepts
        """Read a PX4 ULog (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_ulog(path)


register(ULogIngester())
