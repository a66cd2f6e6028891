"""Regenerate the small flight-log fixtures in this folder (deterministic; run from anywhere).

    python tests/data/flight/make_fixtures.py

* ``tiny.bin``      DataFlash binary: FMT/UNIT/MULT/FMTU, IMU with instance field I (2 instances),
                    ATT with centi-degree 'c' fields, PARM, MSG; TimeUS clock.
* ``tiny_redef.bin`` the same with ATT redefined mid-log (another format): pymavlink fallback.
* ``tiny.log``      DataFlash text log with a banner line, TimeMS clock and a NaN parameter.
* ``copter31.log``  ArduCopter 3.1-era text log (no FMTU/MULT): the 3.1 formats of GPS (``TimeMS`` = GPS
                    time of week, boot time in ``T``, written a few ms after the record before it), CURR
                    (``Volt`` and ``Curr`` x 100 as integers, ``Vcc`` in mV; no time field) and IMU.
* ``tiny.tlog``     MAVLink 2 tlog: autopilot 1/1 (HEARTBEAT, ATTITUDE, ATTITUDE_QUATERNION, RAW_IMU,
                    SERVO_OUTPUT_RAW, NAMED_VALUE_FLOAT x2 names), GCS 255/190 HEARTBEAT, one frame with
                    a broken CRC.
* ``tiny_v1.tlog``  MAVLink 1 tlog (ATTITUDE, HEARTBEAT).
* ``tiny_signed.tlog`` as ``tiny.tlog`` with the autopilot's frames signed (MAVLink 2 signing).
* ``tiny.mcap``     ROS 2 CDR Imu, JointState, PoseStamped, Odometry; a JSON channel; a channel with an
                    unknown message encoding.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

HERE = Path(__file__).resolve().parent

# ----------------------------------------------------------------------------------------- DataFlash
_SIZES = {"b": "b", "B": "B", "h": "h", "H": "H", "i": "i", "I": "I", "f": "f", "d": "d", "n": "4s",
          "N": "16s", "Z": "64s", "c": "h", "C": "H", "e": "i", "E": "I", "L": "i", "M": "b", "q": "q",
          "Q": "Q"}


def _st(fmt: str) -> struct.Struct:
    return struct.Struct("<" + "".join(_SIZES[c] for c in fmt))


class _DF:
    def __init__(self) -> None:
        self.out = bytearray()
        self.fmts: dict[str, tuple[int, str]] = {}

    def fmt(self, tid: int, name: str, fmt: str, cols: str) -> None:
        self.fmts[name] = (tid, fmt)
        body = struct.pack("<BB4s16s64s", tid, 3 + _st(fmt).size, name.encode(), fmt.encode(), cols.encode())
        self.out += b"\xa3\x95\x80" + body

    def rec(self, name: str, *vals) -> None:
        tid, fmt = self.fmts[name]
        vals = [v.encode() if isinstance(v, str) else v for v in vals]
        self.out += bytes((0xA3, 0x95, tid)) + _st(fmt).pack(*vals)


def make_dataflash(redefine: bool = False) -> bytes:
    df = _DF()
    df.fmt(0x80, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    df.fmt(1, "UNIT", "QbZ", "TimeUS,Id,Label")
    df.fmt(2, "MULT", "Qbd", "TimeUS,Id,Mult")
    df.fmt(3, "FMTU", "QBNN", "TimeUS,FmtType,UnitIds,MultIds")
    df.fmt(4, "PARM", "QNf", "TimeUS,Name,Value")
    df.fmt(5, "IMU", "QBffffff", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ")
    df.fmt(6, "ATT", "QccC", "TimeUS,Roll,Pitch,Yaw")
    df.fmt(7, "MSG", "QZ", "TimeUS,Message")
    for uid, label in (("s", "s"), ("E", "rad/s"), ("o", "m/s/s"), ("d", "deg"), ("#", "instance"), ("-", "")):
        df.rec("UNIT", 0, ord(uid), label)
    for mid, mult in (("F", 1e-6), ("0", 1.0), ("B", 0.01), ("-", 0.0)):
        df.rec("MULT", 0, ord(mid), mult)
    df.rec("FMTU", 0, 5, "s#EEEooo", "F-000000")
    df.rec("FMTU", 0, 6, "sddd", "FBBB")
    df.rec("PARM", 1000, "RATE_RLL_P", 0.135)
    df.rec("PARM", 1000, "WPNAV_SPEED", 500.0)
    df.rec("MSG", 2000, "ArduSub V4.1.0 (tiny fixture)")
    for k in range(50):
        t = 100_000 + k * 20_000
        for inst in (0, 1):
            s = 0.01 * (inst + 1)
            df.rec("IMU", t + inst, inst, s * k, -s * k, 0.5 * s, 0.1 * k, -0.2, -9.81 + 0.01 * k)
        if k % 5 == 0:
            if redefine and k == 25:
                df.fmt(6, "ATT", "QfffH", "TimeUS,Roll,Pitch,Yaw,Extra")
                df.rec("FMTU", t, 6, "sddd-", "F000-")
            if redefine and k >= 25:
                df.rec("ATT", t + 5, 0.1 * k, 95.0 - k, 180.0, 7)
            else:
                df.rec("ATT", t + 5, 100 * k, 9000 - 10 * k, 18000 + k)
    return bytes(df.out)


TEXT_LOG = """ArduCopter V3.1

FMT, 128, 89, FMT, BBnNZ, Type,Length,Name,Format,Columns
FMT, 129, 23, PARM, Nf, Name,Value
FMT, 130, 17, ATT, Iccc, TimeMS,Roll,Pitch,Yaw
FMT, 131, 39, IMU, Iffffff, TimeMS,GyrX,GyrY,GyrZ,AccX,AccY,AccZ
PARM, RATE_RLL_P, 0.15
PARM, BAD_PARAM, NaN
"""


def make_text_log() -> str:
    lines = [TEXT_LOG]
    for k in range(20):
        t = 1000 + 20 * k
        lines.append(f"IMU, {t}, {0.01 * k:.4f}, 0.0200, -0.0100, 0.1000, -0.2000, -9.8100\n")
        if k % 4 == 0:
            lines.append(f"ATT, {t + 1}, {1.5 * k:.2f}, -2.25, 180.00\n")
    return "".join(lines)


COPTER31_HEAD = """ArduCopter V3.1

FMT, 128, 89, FMT, BBnNZ, Type,Length,Name,Format,Columns
FMT, 129, 23, PARM, Nf, Name,Value
FMT, 130, 45, GPS, BIHBcLLeeEefI, Status,TimeMS,Week,NSats,HDop,Lat,Lng,RelAlt,Alt,Spd,GCrs,VZ,T
FMT, 131, 31, IMU, Iffffff, TimeMS,GyrX,GyrY,GyrZ,AccX,AccY,AccZ
FMT, 9, 19, CURR, hIhhhf, ThrOut,ThrInt,Volt,Curr,Vcc,CurrTot
PARM, BATT_MONITOR, 4
"""


def make_copter31_log() -> str:
    """IMU at 50 Hz; GPS at 5 Hz stamped ``T`` = 3..9 ms after the IMU line before it; CURR at 10 Hz."""
    lines = [COPTER31_HEAD]
    for k in range(60):
        t = 120_000 + 20 * k
        lines.append(f"IMU, {t}, 0.0100, -0.0200, 0.0030, 0.1000, -0.2000, -9.8100\n")
        if k % 5 == 2:
            volt, amps = 1532 - k // 5, 53 + 10 * (k // 5)
            lines.append(f"CURR, {120 + k}, {100_000 + 7 * k}, {volt}, {amps}, 5010, {12.5 + 0.01 * k:.6f}\n")
        if k % 10 == 4:
            t_gps = t + 3 + (k // 10) % 7  # 3..8 ms after the IMU record above it
            tow = 130_040_800 + 200 * (k // 10)
            lines.append(f"GPS, 3, {tow}, 1769, 10, 1.52, -35.3547178, 149.1696673, 5.52, 590.45, 1.56, "
                         f"321.44, -0.250000, {t_gps}\n")
    return "".join(lines)


# ------------------------------------------------------------------------------------------ tlog
def make_tlog(v1: bool = False, signed: bool = False) -> bytes:
    if v1:
        from pymavlink.dialects.v10 import ardupilotmega as m
    else:
        from pymavlink.dialects.v20 import ardupilotmega as m
    ap = m.MAVLink(None, srcSystem=1, srcComponent=1)
    gcs = m.MAVLink(None, srcSystem=255, srcComponent=190)
    if signed:  # MAVLink 2 signing: 13 more bytes per frame; a reader without the key accepts them
        ap.signing.secret_key = bytes(range(32))
        ap.signing.sign_outgoing = True
        ap.signing.timestamp = 1
    out = bytearray()
    t0 = 1_700_000_000_000_000  # µs since the epoch

    def put(mav, msg, t_us):
        out.extend(struct.pack(">Q", t_us) + msg.pack(mav))

    for k in range(40):
        t = t0 + k * 50_000
        boot = 10_000 + k * 50
        if k % 10 == 0:
            put(ap, m.MAVLink_heartbeat_message(1, 3, 81, 0, 4, 3), t)
            if not v1:
                put(gcs, m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3), t + 1)
        pitch = math.radians(-10 + 3 * k)  # passes 90 deg
        put(ap, m.MAVLink_attitude_message(boot, 0.01 * k, pitch, 1.0, 0.1, 0.2, -0.3), t + 2)
        if v1:
            continue
        cy, sy = math.cos(0.5), math.sin(0.5)
        cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
        put(ap, m.MAVLink_attitude_quaternion_message(boot, cp * cy, -sp * sy, sp * cy, cp * sy, 0.1, 0.2,
                                                      -0.3, [0.0, 0.0, 0.0, 0.0]), t + 3)
        put(ap, m.MAVLink_raw_imu_message(boot * 1000, 10 * k, -5, -1000, 100, -200, 300, 1, 2, 3, 0, 2500), t + 4)
        put(ap, m.MAVLink_servo_output_raw_message(boot * 1000, 0, 1100 + 10 * k, 1500, 1500, 1500, 0, 0, 0, 0),
            t + 5)
        for name, val in ((b"CamTilt", 0.5), (b"Depth", -0.01 * k)):
            put(ap, m.MAVLink_named_value_float_message(boot, name, val), t + 6)
        if k == 20:  # a frame whose CRC is broken: pymavlink reports BAD_DATA
            frame = bytearray(m.MAVLink_attitude_message(boot, 9.0, 9.0, 9.0, 0, 0, 0).pack(ap))
            frame[-1] ^= 0xFF
            out.extend(struct.pack(">Q", t + 7) + frame)
    return bytes(out)


# ------------------------------------------------------------------------------------------ MCAP
TIME_DEF = "int32 sec\nuint32 nanosec"
HEADER_DEF = "builtin_interfaces/Time stamp\nstring frame_id"
SEP = "\n" + "=" * 80 + "\n"
MSGS = {
    "sensor_msgs/msg/Imu": ("std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
                            "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
                            "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
                            "float64[9] linear_acceleration_covariance",
                            ["std_msgs/Header", "geometry_msgs/Quaternion", "geometry_msgs/Vector3"]),
    "sensor_msgs/msg/JointState": ("std_msgs/Header header\nstring[] name\nfloat64[] position\n"
                                   "float64[] velocity\nfloat64[] effort", ["std_msgs/Header"]),
    "geometry_msgs/msg/PoseStamped": ("std_msgs/Header header\ngeometry_msgs/Pose pose",
                                      ["std_msgs/Header", "geometry_msgs/Pose", "geometry_msgs/Point",
                                       "geometry_msgs/Quaternion"]),
    "nav_msgs/msg/Odometry": ("std_msgs/Header header\nstring child_frame_id\n"
                              "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
                              ["std_msgs/Header", "geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose",
                               "geometry_msgs/Point", "geometry_msgs/Quaternion",
                               "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3"]),
}
DEPS = {
    "std_msgs/Header": HEADER_DEF,
    "geometry_msgs/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance",
    "geometry_msgs/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    "geometry_msgs/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance",
}


def schema_text(name: str) -> str:
    body, deps = MSGS[name]
    return body + "".join(f"{SEP}MSG: {d}\n{DEPS[d]}" for d in deps)


def make_mcap(path: Path) -> None:
    from mcap.writer import Writer
    from mcap_ros2._dynamic import serialize_dynamic

    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="suwave-analysis fixtures")
        chans = {}
        enc = {}
        for i, (name, topic) in enumerate((("sensor_msgs/msg/Imu", "/imu"),
                                           ("sensor_msgs/msg/JointState", "/joint_states"),
                                           ("geometry_msgs/msg/PoseStamped", "/pose"),
                                           ("nav_msgs/msg/Odometry", "/odom"))):
            text = schema_text(name)
            sid = w.register_schema(name=name, encoding="ros2msg", data=text.encode())
            chans[name] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
            enc[name] = serialize_dynamic(name, text)[name]
        jsid = w.register_schema(name="Mouse", encoding="jsonschema", data=b'{"type": "object"}')
        jch = w.register_channel(topic="mouse", message_encoding="json", schema_id=jsid)
        bad = w.register_channel(topic="/weird", message_encoding="wrong_format", schema_id=jsid)
        for k in range(30):
            t_ns = 1_700_000_000_000_000_000 + k * 10_000_000
            stamp = {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}
            hdr = {"stamp": stamp, "frame_id": "base_link"}
            q = {"x": 0.0, "y": math.sin(0.02 * k), "z": 0.0, "w": math.cos(0.02 * k)}
            v3 = {"x": 0.1 * k, "y": -0.2, "z": 9.81}
            msgs = {
                "sensor_msgs/msg/Imu": {"header": hdr, "orientation": q, "orientation_covariance": [0.0] * 9,
                                        "angular_velocity": {"x": 0.01, "y": 0.02 * k, "z": -0.03},
                                        "angular_velocity_covariance": [0.1] * 9, "linear_acceleration": v3,
                                        "linear_acceleration_covariance": [float(i) for i in range(9)]},
                "sensor_msgs/msg/JointState": {"header": hdr, "name": ["pivot", "elevon_l"],
                                               "position": [0.01 * k, -0.02 * k], "velocity": [0.5, -0.5],
                                               "effort": []},
                "geometry_msgs/msg/PoseStamped": {"header": hdr, "pose": {
                    "position": {"x": 0.05 * k, "y": 0.0, "z": 0.3 + 0.01 * k}, "orientation": q}},
                "nav_msgs/msg/Odometry": {"header": hdr, "child_frame_id": "body", "pose": {
                    "pose": {"position": {"x": 0.05 * k, "y": 1.0, "z": -0.5}, "orientation": q},
                    "covariance": [0.0] * 36}, "twist": {"twist": {"linear": {"x": 0.5, "y": 0.0, "z": 0.1},
                                                                    "angular": {"x": 0.0, "y": 0.2, "z": 0.0}},
                                                          "covariance": [1.0] * 36}},
            }
            for name, msg in msgs.items():
                w.add_message(channel_id=chans[name], log_time=t_ns, publish_time=t_ns, data=enc[name](msg),
                              sequence=k)
            w.add_message(channel_id=jch, log_time=t_ns, publish_time=t_ns,
                          data=json.dumps({"clientX": k, "clientY": 2 * k, "stamp": {"sec": 1, "nsec": k}}).encode())
            if k < 3:
                w.add_message(channel_id=bad, log_time=t_ns, publish_time=t_ns, data=b"\x00\x01\x02")
        w.finish()


def main() -> None:
    (HERE / "tiny.bin").write_bytes(make_dataflash())
    (HERE / "tiny_redef.bin").write_bytes(make_dataflash(redefine=True))
    (HERE / "tiny.log").write_text(make_text_log())
    (HERE / "copter31.log").write_text(make_copter31_log())
    (HERE / "tiny.tlog").write_bytes(make_tlog())
    (HERE / "tiny_v1.tlog").write_bytes(make_tlog(v1=True))
    (HERE / "tiny_signed.tlog").write_bytes(make_tlog(signed=True))
    make_mcap(HERE / "tiny.mcap")


if __name__ == "__main__":
    main()
