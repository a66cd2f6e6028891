"""MCAP recordings (ROS 2 bags and others), through the ``mcap`` package.

Records are read in file order with ``mcap.stream_reader.StreamReader`` (so a file without a summary,
or with a damaged tail, loads everything up to the damage, which is reported with its byte offset).
Messages are decoded per channel by decoder factories: ROS 2 CDR (mcap-ros2-support, plus fast
built-in decoders for Imu/JointState/PoseStamped/Odometry, :mod:`._flight_cdr`), protobuf
(mcap-protobuf-support) and JSON. A channel that cannot be decoded (unknown encoding, a schema the
decoder rejects) is an ``undecodable`` Defect; the other channels still load.

Tables
------
One table per topic (``"/imu"``; a topic carried by two channels gets ``"/imu#<channel id>"`` for
the second). ``t_s`` is the message ``log_time`` (ns -> s, rows in log-time order);
``header.stamp`` [s] is a column when the message has a header.

Columns
-------
* ``sensor_msgs/msg/Imu``: ``orientation.x..w`` [1], ``angular_velocity.x..z`` [rad/s],
  ``linear_acceleration.x..z`` [m/s^2], the three ``*_covariance`` as 9-wide 2-D columns.
* ``geometry_msgs/msg/PoseStamped``: ``position.x..z`` [m], ``orientation.x..w`` [1].
* ``nav_msgs/msg/Odometry``: as PoseStamped plus ``linear.x..z`` [m/s], ``angular.x..z`` [rad/s],
  ``pose_covariance``/``twist_covariance`` (36 wide), ``child_frame_id``.
* ``sensor_msgs/msg/JointState``: ``position.<joint>`` [rad|m], ``velocity.<joint>`` [rad/s|m/s],
  ``effort.<joint>`` [N*m|N] per joint name (the message does not say revolute or prismatic).
* any other schema: nested fields joined by ``"."``; time fields (sec/nanosec, seconds/nanos) as one
  column in seconds; numeric arrays as 2-D columns (ragged ones NaN padded); strings, bytes and
  lists of messages as object columns (unit ``""``); other numbers with unit ``"?"`` (not declared).
"""

from __future__ import annotations

import array
import contextlib
import io
import struct
import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from mcap.records import Channel, Footer, Header, Message, Schema, Statistics
from mcap.stream_reader import StreamReader

from ..data import Defect, Recording, Table, sha256_file
from ..errors import FormatError
from . import _flight_cdr as cdr
from ._flight_common import check_newline_conversion, check_not_empty, collapse_defects, column_from_values, spans
from .registry import register

__all__ = ["MAGIC", "McapIngester", "read_mcap", "flatten"]

MAGIC = b"\x89MCAP0\r\n"
MAGIC_LF = MAGIC.replace(b"\r\n", b"\n")  #: the magic after a CR-LF -> LF conversion (git autocrlf, dos2unix)
_CRLF_SCAN_MAX = 1 << 30  # a damaged magic is checked for a text-mode newline conversion up to this size [bytes]
_JOINT_UNITS = {"position": "rad|m", "velocity": "rad/s|m/s", "effort": "N*m|N"}
_KNOWN_UNITS = {
    "header.stamp": "s", "header.frame_id": "", "child_frame_id": "",
    "orientation.x": "1", "orientation.y": "1", "orientation.z": "1", "orientation.w": "1",
    "angular_velocity.x": "rad/s", "angular_velocity.y": "rad/s", "angular_velocity.z": "rad/s",
    "linear_acceleration.x": "m/s^2", "linear_acceleration.y": "m/s^2", "linear_acceleration.z": "m/s^2",
    "orientation_covariance": "rad^2", "angular_velocity_covariance": "rad^2/s^2",
    "linear_acceleration_covariance": "m^2/s^4", "position.x": "m", "position.y": "m", "position.z": "m",
    "linear.x": "m/s", "linear.y": "m/s", "linear.z": "m/s", "angular.x": "rad/s", "angular.y": "rad/s",
    "angular.z": "rad/s", "pose_covariance": "mixed", "twist_covariance": "mixed",
}


class _JsonDecoderFactory:
    """``message_encoding == "json"``: the message data is one JSON document."""

    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Callable[[bytes], Any] | None:
        if message_encoding != "json":
            return None
        return lambda data: json.loads(data)


def _factories() -> list[Any]:
    out: list[Any] = []
    try:
        from mcap_ros2.decoder import DecoderFactory as Ros2

        out.append(Ros2())
    except ImportError:  # pragma: no cover - installed with the package
        pass
    try:
        from mcap_protobuf.decoder import DecoderFactory as Proto

        out.append(Proto())
    except ImportError:  # pragma: no cover
        pass
    out.append(_JsonDecoderFactory())
    return out


def _time_value(obj: Any) -> float | None:
    """Seconds from a ROS Time/Duration, protobuf Timestamp/Duration or a JSON {sec, nsec} object."""
    if isinstance(obj, dict):
        keys = set(obj)
        for s, n in (("sec", "nanosec"), ("sec", "nsec"), ("seconds", "nanos")):
            if keys == {s, n} and all(isinstance(obj[k], (int, float)) for k in keys):
                return obj[s] + obj[n] * 1e-9
        return None
    slots = getattr(type(obj), "__slots__", None)
    if slots is not None and tuple(slots) in (("sec", "nanosec"), ("sec", "nsec")):
        return getattr(obj, slots[0]) + getattr(obj, slots[1]) * 1e-9
    desc = getattr(obj, "DESCRIPTOR", None)
    if desc is not None and desc.full_name in ("google.protobuf.Timestamp", "google.protobuf.Duration"):
        return obj.seconds + obj.nanos * 1e-9
    return None


def _children(obj: Any) -> list[tuple[str, Any]] | None:
    if isinstance(obj, dict):
        return list(obj.items())
    slots = getattr(type(obj), "__slots__", None)
    if slots and not isinstance(obj, (str, bytes)):
        return [(s, getattr(obj, s)) for s in slots]
    desc = getattr(obj, "DESCRIPTOR", None)
    if desc is not None and hasattr(desc, "fields"):
        return [(f.name, getattr(obj, f.name)) for f in desc.fields]
    return None


def flatten(obj: Any, prefix: str = "", out: dict[str, Any] | None = None,
            times: set[str] | None = None) -> dict[str, Any]:
    """Flatten a decoded message into ``{"a.b.c": value}`` (see the module docstring for the rules)."""
    out = {} if out is None else out
    t = _time_value(obj)
    if t is not None:
        out[prefix or "value"] = t
        if times is not None:
            times.add(prefix or "value")
        return out
    kids = _children(obj)
    if kids is not None:
        for k, v in kids:
            flatten(v, f"{prefix}.{k}" if prefix else str(k), out, times)
        return out
    key = prefix or "value"
    if isinstance(obj, bool):
        out[key] = int(obj)
    elif isinstance(obj, (int, float, str, bytes)) or obj is None:
        out[key] = obj
    elif isinstance(obj, (bytearray, memoryview)):
        out[key] = bytes(obj)
    else:
        try:
            seq = list(obj)
        except TypeError:
            out[key] = repr(obj)
            return out
        if seq and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in seq):
            out[key] = tuple(seq)
        elif not seq:
            out[key] = ()
        else:
            out[key] = [flatten(v) if _children(v) is not None else v for v in seq]
    return out


def _columns_from_rows(rows: list[dict[str, Any]], times: set[str], known: bool) -> tuple[dict, dict]:
    keys: dict[str, None] = {}
    for r in rows[:1] + rows[-1:]:
        keys.update(dict.fromkeys(r))
    if len(rows) > 2 and any(len(r) != len(keys) for r in rows):
        for r in rows:
            keys.update(dict.fromkeys(r))
    cols, units = {}, {}
    for k in keys:
        vals = [r.get(k) for r in rows]
        if any(v is None for v in vals):
            if all(v is None or isinstance(v, (int, float)) for v in vals):
                vals = [np.nan if v is None else v for v in vals]
        if all(isinstance(v, tuple) for v in vals) and not any(vals):
            continue  # always-empty numeric arrays: nothing to keep
        arr, numeric = column_from_values(vals)
        cols[k] = arr
        if not numeric:
            units[k] = ""
        elif k in times:
            units[k] = "s"
        elif known and k in _KNOWN_UNITS:
            units[k] = _KNOWN_UNITS[k]
        else:
            units[k] = "?"
    return cols, units


def _joint_columns(rows: list[dict[str, Any]]) -> tuple[dict, dict]:
    """JointState rows -> ``position.<joint>`` etc., joints in order of first appearance."""
    joints: dict[str, None] = {}
    for names in dict.fromkeys(r["name"] for r in rows):
        joints.update(dict.fromkeys(names))
    jidx = {j: i for i, j in enumerate(joints)}
    n, m = len(rows), len(joints)
    cols: dict[str, np.ndarray] = {"header.stamp": np.fromiter((r["header.stamp"] for r in rows), float, n)}
    frame = np.empty(n, dtype=object)
    frame[:] = [r["header.frame_id"] for r in rows]
    cols["header.frame_id"] = frame
    units = {"header.stamp": "s", "header.frame_id": ""}
    by_names: dict[tuple[str, ...], list[int]] = {}
    for i, r in enumerate(rows):
        by_names.setdefault(r["name"], []).append(i)
    for field in ("position", "velocity", "effort"):
        mat = np.full((n, m), np.nan)
        for names, idx in by_names.items():
            target = [jidx[j] for j in names]
            for i in idx:
                vals = rows[i][field]
                if vals:
                    k = min(len(vals), len(target))
                    mat[i, target[:k]] = vals[:k]
        if np.isnan(mat).all():
            continue
        for j, jn in enumerate(joints):
            cols[f"{field}.{jn}"] = mat[:, j]
            units[f"{field}.{jn}"] = _JOINT_UNITS[field]
    return cols, units


class _ChannelData:
    """Messages of one channel, stored compactly: one byte blob, lengths and log times (ns)."""

    __slots__ = ("blob", "length", "log_time")

    def __init__(self) -> None:
        self.blob = bytearray()
        self.length = array.array("q")
        self.log_time = array.array("q")

    def __len__(self) -> int:
        return len(self.length)

    def messages(self, order: np.ndarray) -> list[bytes]:
        ends = np.cumsum(np.frombuffer(self.length, dtype=np.int64))
        starts = ends - np.frombuffer(self.length, dtype=np.int64)
        mv = memoryview(self.blob)
        return [bytes(mv[a:b]) for a, b in zip(starts[order].tolist(), ends[order].tolist())]

    def matrix(self, order: np.ndarray) -> np.ndarray | None:
        """(n, L) uint8 rows in ``order`` when every message has the same length L."""
        lens = np.frombuffer(self.length, dtype=np.int64)
        if lens.size == 0 or (lens != lens[0]).any() or lens[0] == 0:
            return None
        mat = np.frombuffer(self.blob, dtype=np.uint8).reshape(lens.size, int(lens[0]))
        return mat if (np.diff(order) == 1).all() else mat[order]


def _scan(fh: Any, size: int) -> tuple[dict, dict, dict, dict[str, Any], list[Defect]]:
    """Read records in file order: schemas, channels, messages per channel, file info, defects."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    msgs: dict[int, _ChannelData] = {}
    info: dict[str, Any] = {"summary": False, "footer": False}
    defects: list[Defect] = []
    reader = StreamReader(fh, record_size_limit=size)
    good_end = len(MAGIC)
    try:
        for rec in reader.records:
            if isinstance(rec, Message):
                entry = msgs.get(rec.channel_id)
                if entry is None:
                    entry = msgs[rec.channel_id] = _ChannelData()
                entry.log_time.append(rec.log_time)
                entry.length.append(len(rec.data))
                entry.blob += rec.data
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Header):
                info.update(profile=rec.profile, library=rec.library)
            elif isinstance(rec, Statistics):
                info["statistics_message_count"] = rec.message_count
            elif isinstance(rec, Footer):
                info["footer"] = True
                info["summary"] = rec.summary_start != 0
            good_end = getattr(reader._stream, "count", good_end)
    except Exception as exc:  # the mcap reader raises many types on damaged data; keep what is intact
        at = getattr(reader._stream, "count", good_end)
        defects.append(Defect(
            "truncated", f"unreadable from here on ({type(exc).__name__}: {exc}); "
                         f"records before it are loaded", location=f"byte {good_end}",
            count=max(size - good_end, 0)))
        info["damaged_at"] = good_end
        info["error_at"] = at
    return schemas, channels, msgs, info, defects


def _refuse_magic(path: Path, head: bytes, size: int) -> None:
    """Raise the FormatError for a file that does not start with the MCAP magic, naming a newline conversion
    in either direction when that is what damaged it."""
    if head.startswith(MAGIC_LF):  # the CR of the magic's CR-LF is gone: every CR-LF became LF
        with open(path, "rb") as fh:
            fh.seek(max(size - len(MAGIC), 0))
            tail = fh.read()
        end = " and at its end" if tail.endswith(MAGIC_LF) else ""
        raise FormatError(path, f"byte {len(MAGIC_LF) - 1}",
                          found=f"the MCAP magic with its CR-LF turned into LF ({MAGIC_LF!r} at the start{end}): "
                                "the file went through a text-mode newline conversion (CR-LF -> LF), which "
                                "deleted bytes",
                          expected=f"a binary MCAP file starting with {MAGIC!r} (copy the original again in "
                                   "binary mode; in git, mark *.mcap as binary)")
    if head.startswith(MAGIC[:-1]) and size <= _CRLF_SCAN_MAX:  # b"\x89MCAP0\r" + "\r" of a CR-LF copy
        with open(path, "rb") as fh:
            check_newline_conversion(path, fh.read(), "a binary MCAP file")
    raise FormatError(path, "byte 0", found=f"{head!r}", expected=f"the MCAP magic {MAGIC!r}")


def _find_decoder(factories: Any, encoding: str, schema: Any) -> tuple[Any, str]:
    """The first factory's decoder for this message encoding and schema, or (None, why not)."""
    why = "no decoder for this message/schema encoding"
    for fac in factories:
        try:
            quiet = io.StringIO()  # mcap-ros2 prints schema errors
            with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
                decoder = fac.decoder_for(encoding, schema)
        except Exception as exc:  # a factory rejecting the schema text
            why = f"{type(exc).__name__}: {exc}"
            decoder = None
        if decoder is not None:
            return decoder, why
    return None, why


def read_mcap(path: str | Path, *, fast_cdr: bool = True) -> Recording:
    """Read an MCAP file.

    Parameters
    ----------
    path : str or Path
        The ``.mcap`` file.
    fast_cdr : bool
        Use the built-in CDR decoders for Imu/JointState/PoseStamped/Odometry (same values as
        mcap-ros2-support, faster); False decodes every channel through the decoder factories.

    Returns
    -------
    Recording
        One table per topic (SI), with the file's metadata and defects.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            head = fh.read(len(MAGIC))
    except OSError as exc:
        raise FormatError(path, problem=f"cannot read: {exc.strerror or exc}") from None
    check_not_empty(path, size, "an MCAP file")
    if head != MAGIC:
        _refuse_magic(path, head, size)
    with open(path, "rb") as fh:  # streamed, not read whole: the messages are kept compactly instead
        schemas, channels, msgs, info, defects = _scan(fh, size)
    factories = _factories()
    cache: dict[tuple, tuple[Any, str]] = {}  # decoders by schema content (files repeat schemas per channel)
    tables: dict[str, Table] = {}
    counts: dict[str, int] = {}
    for cid in list(msgs):
        store = msgs.pop(cid)  # each channel's bytes are freed once its table is made
        n_msg = len(store)
        ch = channels.get(cid)
        if ch is None:
            defects.append(Defect("undecodable", f"{n_msg} messages on unknown channel id {cid}", count=n_msg))
            continue
        counts[ch.topic] = counts.get(ch.topic, 0) + n_msg
        schema = schemas.get(ch.schema_id)
        sname = schema.name if schema is not None else ""
        tname = ch.topic if ch.topic not in tables else f"{ch.topic}#{cid}"
        log_ns = np.frombuffer(store.log_time, dtype=np.int64)
        order = np.argsort(log_ns, kind="stable")
        t_s = log_ns[order] / 1e9
        rows, times, known = None, set(), False
        fast = cdr.FAST_DECODERS.get(sname) if fast_cdr and ch.message_encoding == "cdr" else None
        if fast is not None:
            try:
                mat = store.matrix(order)
                batch = cdr.decode_matrix(sname, mat) if mat is not None else None
            except (cdr.CdrError, struct.error, UnicodeDecodeError, ValueError):
                batch = None
            if batch is not None:
                cols, units = _batch_columns(sname, batch, n_msg)
                tables[tname] = Table(tname, t_s, cols, units, _table_meta(ch, schema, cid))
                continue
        datas = store.messages(order)
        del store
        if fast is not None:
            try:
                rows = [fast(d) for d in datas]
                times, known = {cdr.STAMP}, True
            except (cdr.CdrError, struct.error, UnicodeDecodeError):
                rows = None
        if rows is None:
            key = (ch.message_encoding, schema.encoding if schema else None, sname,
                   schema.data if schema else None)
            if key not in cache:
                cache[key] = _find_decoder(factories, ch.message_encoding, schema)
            decoder, why = cache[key]
            if decoder is None:
                defects.append(Defect(
                    "undecodable", f"channel {cid} (message encoding {ch.message_encoding!r}, schema "
                                   f"{sname!r}, {schema.encoding if schema else 'no schema'}): {why}",
                    channel=tname, count=len(datas)))
                continue
            rows, keep, bad = [], [], 0
            first_err = None
            for i, d in enumerate(datas):
                try:
                    rows.append(flatten(decoder(d), times=times))
                    keep.append(i)
                except Exception as exc:  # one bad message does not lose the channel
                    bad += 1
                    first_err = first_err or f"{type(exc).__name__}: {exc}"
            if bad:
                defects.append(Defect("undecodable", f"{bad} messages could not be decoded ({first_err})",
                                      channel=tname, count=bad))
            t_s = t_s[keep]
            known = sname in cdr.FAST_DECODERS
            if sname == "sensor_msgs/msg/JointState" and rows:
                rows = [{"header.stamp": r.get("header.stamp"), "header.frame_id": r.get("header.frame_id"),
                         "name": tuple(r.get("name") or ()), "position": r.get("position") or (),
                         "velocity": r.get("velocity") or (), "effort": r.get("effort") or ()} for r in rows]
            if not rows:
                continue
        if sname == "sensor_msgs/msg/JointState":
            cols, units = _joint_columns(rows)
        else:
            if known and sname in ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry") and \
                    any(k.startswith("pose.") for k in rows[0]):
                rows = [_strip_known(r) for r in rows]
            cols, units = _columns_from_rows(rows, times, known)
        tables[tname] = Table(tname, t_s, cols, units, _table_meta(ch, schema, cid))
    file_meta = {k: v for k, v in info.items()}
    file_meta["spans"] = spans(tables)
    file_meta["channels"] = len(channels)
    if not info["summary"]:
        file_meta["note"] = "no summary section" + ("" if info["footer"] else " (file has no footer)")
    return Recording(path=path, format="mcap", tables=tables, sha256=sha256_file(path),
                     meta=file_meta, defects=tuple(collapse_defects(defects)), messages=counts)


def _table_meta(ch: Channel, schema: Schema | None, cid: int) -> dict[str, Any]:
    return {"topic": ch.topic, "schema": schema.name if schema else "", "message_encoding": ch.message_encoding,
            "schema_encoding": schema.encoding if schema else "", "channel_id": cid}


def _batch_columns(sname: str, batch: dict[str, Any], n: int) -> tuple[dict, dict]:
    """Columns and units from :func:`._flight_cdr.decode_batch` output."""
    cols: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for k, v in batch.items():
        if k.startswith("_") or k in ("position", "velocity", "effort") and "_joints" in batch:
            continue
        if isinstance(v, str):
            arr = np.empty(n, dtype=object)
            arr[:] = v
            cols[k], units[k] = arr, ""
        else:
            cols[k], units[k] = v, _KNOWN_UNITS.get(k, "?")
    if "_joints" in batch:
        for field in ("position", "velocity", "effort"):
            mat = batch[field]
            if mat.shape[1] == 0:
                continue
            for j, jn in enumerate(batch["_joints"][: mat.shape[1]]):
                cols[f"{field}.{jn}"] = mat[:, j]
                units[f"{field}.{jn}"] = _JOINT_UNITS[field]
    return cols, units


def _strip_known(r: dict[str, Any]) -> dict[str, Any]:
    """Generic-decoded PoseStamped/Odometry -> the column names of the fast decoders."""
    out = {}
    for k, v in r.items():
        for old, new in (("pose.pose.", ""), ("pose.covariance", "pose_covariance"),
                         ("twist.twist.", ""), ("twist.covariance", "twist_covariance"), ("pose.", "")):
            if k.startswith(old):
                k = new + k[len(old):]
                break
        out[k] = v
    return out


class McapIngester:
    """Registry entry for MCAP files."""

    name = "mcap"
    extensions = (".mcap",)

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the file's first bytes) is an MCAP recording."""
        if head.startswith(MAGIC):
            return 1.0
        if head.startswith(MAGIC[:-1] + b"\r\n") or head.startswith(MAGIC_LF):
            return 0.5  # a newline-converted copy (LF -> CR-LF or CR-LF -> LF): read() says so
        return 0.0

    def read(self, path: Path, *, fast_cdr: bool = True) -> Recording:
        # explicit keywords: campaign.read_recording passes only the sidecar options a reader accepts
        """Read an MCAP recording (the ``Ingester`` protocol of ``ingest.registry``; options as the reader's)."""
        return read_mcap(path, fast_cdr=fast_cdr)


register(McapIngester())
