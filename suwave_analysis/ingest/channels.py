"""Channel mapping: a flight log's messages -> the standard analysed tables the trial kinds consume.

A flight log (DataFlash, tlog, MCAP, ULog) holds one table per message type or topic. The analysis reads
standard tables instead, in SI units and the vehicle's axes (FRD: x forward, y right, z down):

========== ===================================== ==============================================================
table      columns                               fed by default (first found wins; accel: the fastest)
========== ===================================== ==============================================================
accel      ``a_x, a_y, a_z`` [m/s^2], specific   DataFlash ``ISBH``/``ISBD`` batch sampler, ``IMU``, ``ACC``;
           force, ``meta["sensor"] == "accel"``  MAVLink ``HIGHRES_IMU``, ``SCALED_IMU*``, ``RAW_IMU`` (only
                                                 with a declared ``accel_range_g``); ROS 2 ``sensor_msgs/Imu``
                                                 (FLU, turned to FRD); PX4 ``sensor_combined``,
                                                 ``vehicle_acceleration``
velocity   ``v_x, v_y, v_z`` [m/s], ``speed``    DataFlash ``XKF1``/``NKF1`` (EKF, NED), ``GPS`` (``Spd``,
                                                 ``VZ``); MAVLink ``LOCAL_POSITION_NED``,
                                                 ``GLOBAL_POSITION_INT``; ROS 2 ``nav_msgs/Odometry``; PX4
                                                 ``vehicle_local_position``
altitude   ``alt`` [m], up, barometric           DataFlash ``BARO.Alt``; MAVLink ``SCALED_PRESSURE.press_abs``,
                                                 ROS 2 ``sensor_msgs/FluidPressure`` (pressure altitude, ISA),
                                                 ``VFR_HUD.alt``; PX4 ``vehicle_air_data.baro_alt_meter``
attitude   ``roll, pitch, yaw`` [rad]            ``ATT``, ``ATTITUDE``, PX4 ``vehicle_attitude`` (quaternion)
throttle   ``command`` [1], 0..1                 ``RCOU.C3``, ``SERVO_OUTPUT_RAW.servo3_raw`` (pulse width,
                                                 1000..2000 µs -> 0..1), PX4 ``actuator_outputs`` ``output[0]``
esc        ``speed`` [rad/s]                     DataFlash ``ESC`` telemetry (lowest instance)
thrust     ``thrust`` [N], ``command`` [1]       MAVLink ``NAMED_VALUE_FLOAT`` named ``thrust``/``force``/
                                                 ``load``; ROS 2 ``geometry_msgs/WrenchStamped`` (the force
                                                 component with the largest range); the throttle held onto its
                                                 time base
mode       ``mode`` [1]                          DataFlash ``MODE.ModeNum``, MAVLink ``HEARTBEAT.custom_mode``,
                                                 PX4 ``vehicle_status.nav_state``
poses      (MCAP ``PoseStamped``/``Odometry`` topics are read by the takeoff kind through ``wing_topic`` /
           ``body_topic``; Vicon bridges publish PoseStamped)
========== ===================================== ==============================================================

A sidecar or ``campaign.toml`` declares other sources in a ``[channels]`` table::

    [channels]
    accel_x = "IMU[1].AccX"            # TABLE.COLUMN of the log
    accel_z = "-IMU[1].AccZ"           # a leading '-' flips the sign
    thrust = { source = "NAMED_VALUE_FLOAT[LoadCell].value", scale = 9.80665 }   # kgf -> N
    accel_axes = "x,-y,-z"             # axis map of the accel source: vehicle x = +x, y = -y, z = -z

Keys: ``accel_x``, ``accel_y``, ``accel_z``, ``vel_x``, ``vel_y``, ``vel_z``, ``altitude``, ``throttle``,
``thrust``, ``mode``, ``roll``, ``pitch``, ``yaw`` and ``accel_axes``. :func:`map_channels` returns the recording
with the standard tables added and ``meta["channel_sources"]`` saying which source fed each analysed
channel (``suwave ingest --json`` shows it under ``"analysed"``).

>>> parse_spec("-IMU[0].AccZ")
('IMU[0].AccZ', -1.0, 1.0)
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Mapping

import numpy as np

from ..data import Recording, Table
from ..errors import SchemaError

__all__ = ["FLIGHT_FORMATS", "CHANNEL_KEYS", "STANDARD_TABLES", "map_channels", "parse_spec", "resolve_source",
           "validate_channels", "PWM_MIN_S", "PWM_MAX_S"]

FLIGHT_FORMATS = frozenset({"dataflash", "tlog", "mcap", "ulog"})
STANDARD_TABLES = ("accel", "velocity", "altitude", "attitude", "throttle", "esc", "thrust", "mode")
CHANNEL_KEYS = ("accel_x", "accel_y", "accel_z", "vel_x", "vel_y", "vel_z", "altitude", "throttle", "thrust",
                "mode", "roll", "pitch", "yaw")
_KEY_TABLE = {"accel_x": ("accel", "a_x", "m/s^2"), "accel_y": ("accel", "a_y", "m/s^2"),
              "accel_z": ("accel", "a_z", "m/s^2"), "vel_x": ("velocity", "v_x", "m/s"),
              "vel_y": ("velocity", "v_y", "m/s"), "vel_z": ("velocity", "v_z", "m/s"),
              "altitude": ("altitude", "alt", "m"), "throttle": ("throttle", "command", "1"), "thrust": ("thrust", "thrust", "N"),
              "mode": ("mode", "mode", "1"), "roll": ("attitude", "roll", "rad"),
              "pitch": ("attitude", "pitch", "rad"), "yaw": ("attitude", "yaw", "rad")}
PWM_MIN_S = 1000e-6  #: pulse width of zero throttle [s] (RC convention)
PWM_MAX_S = 2000e-6  #: pulse width of full throttle [s]
_THRUST_NAMES = ("thrust", "force", "load")
_FLU_TO_FRD = (1.0, -1.0, -1.0)


def parse_spec(spec: Any, where: str = "channels") -> tuple[str, float, float]:
    """``"[-]TABLE.COLUMN"`` or ``{source, sign, scale}`` -> ``(source, sign, scale)``."""
    if isinstance(spec, str):
        s = spec.strip()
        sign = -1.0 if s.startswith("-") else 1.0
        return s.lstrip("+-").strip(), sign, 1.0
    if isinstance(spec, Mapping) and isinstance(spec.get("source"), str):
        extra = set(spec) - {"source", "sign", "scale"}
        if extra:
            raise SchemaError(where, "key 'channels'", found=f"keys {sorted(extra)}", expected="source, sign, scale")
        src, sign, _ = parse_spec(spec["source"], where)
        try:
            sign *= float(spec.get("sign", 1.0))
            scale = float(spec.get("scale", 1.0))
        except (TypeError, ValueError):
            raise SchemaError(where, "key 'channels'", found=repr(spec), expected="numbers for sign and scale") from None
        if sign not in (-1.0, 1.0) or not math.isfinite(scale) or scale == 0:
            raise SchemaError(where, "key 'channels'", found=repr(spec), expected="sign 1 or -1 and a non-zero scale")
        return src, sign, scale
    raise SchemaError(where, "key 'channels'", found=repr(spec),
                      expected="'TABLE.COLUMN', '-TABLE.COLUMN' or {source = 'TABLE.COLUMN', sign = -1, scale = 1}")


def _parse_axes(spec: Any, where: str) -> list[tuple[int, float]]:
    parts = [p.strip().lower() for p in str(spec).split(",")] if isinstance(spec, str) else []
    out = []
    for p in parts:
        sign = -1.0 if p.startswith("-") else 1.0
        ax = p.lstrip("+-")
        if ax not in ("x", "y", "z"):
            break
        out.append(("xyz".index(ax), sign))
    if len(out) != 3 or len({i for i, _ in out}) != 3:
        raise SchemaError(where, "key 'channels.accel_axes'", found=repr(spec),
                          expected="three signed axes, each once, e.g. 'x,-y,-z'")
    return out


def validate_channels(doc: Any, where: str) -> dict[str, Any]:
    """Check a ``[channels]`` table (sidecar/campaign schema); returns it as a plain dict."""
    if not isinstance(doc, Mapping):
        raise SchemaError(where, "key 'channels'", found=type(doc).__name__, expected="a table")
    out: dict[str, Any] = {}
    for key, spec in doc.items():
        if key == "accel_axes":
            _parse_axes(spec, where)
        elif key in CHANNEL_KEYS:
            parse_spec(spec, where)
        else:
            raise SchemaError(where, f"key 'channels.{key}'", found="an unknown channel",
                              expected=f"one of {', '.join(CHANNEL_KEYS + ('accel_axes',))}")
        out[key] = dict(spec) if isinstance(spec, Mapping) else spec
    return out


def resolve_source(rec: Recording, source: str) -> tuple[Table, str]:
    """The table and column named by ``"TABLE.COLUMN"`` (table names may hold dots: the longest match wins).

    Raises
    ------
    SchemaError
        No table/column of the recording matches.
    """
    best = None
    for name, tab in rec.tables.items():
        if source.startswith(name + ".") and source[len(name) + 1:] in tab.columns:
            if best is None or len(name) > len(best[0].name):
                best = (tab, source[len(name) + 1:])
    if best is None:
        close = [n for n in rec.tables if source.split(".")[0].split("[")[0] in n][:8]
        raise SchemaError(str(rec.path), f"channel source {source!r}", found="no such TABLE.COLUMN",
                          expected=f"a column of a table of the log (tables like {', '.join(close) or 'none'})")
    return best


# ------------------------------------------------------------------------------------------------- defaults
def _tab(rec: Recording, *names: str) -> Table | None:
    for n in names:
        if n in rec.tables and len(rec.tables[n]):
            return rec.tables[n]
    return None


def _by_schema(rec: Recording, schema: str) -> list[Table]:
    return [t for t in rec.tables.values() if t.meta.get("schema") == schema and len(t)]


def _isbd(rec: Recording) -> tuple[np.ndarray, np.ndarray] | None:
    """Accelerometer samples of the DataFlash batch sampler (ISBH headers + ISBD data), instance 0."""
    h, d = _tab(rec, "ISBH"), _tab(rec, "ISBD")
    if h is None or d is None or not {"N", "type", "mul", "SampleUS", "smp_rate"} <= set(h.columns):
        return None
    typ = np.asarray(h.columns["type"])
    inst = np.asarray(h.columns["instance"]) if "instance" in h.columns else np.zeros(len(h))
    sel = (typ == 0) & (inst == 0)
    if not sel.any():
        return None
    hdr = {int(n): (float(us), float(mul), float(r)) for n, us, mul, r in
           zip(np.asarray(h.columns["N"])[sel], np.asarray(h.columns["SampleUS"])[sel],
               np.asarray(h.columns["mul"])[sel], np.asarray(h.columns["smp_rate"])[sel])}
    dn, seq = np.asarray(d.columns["N"]).astype(int), np.asarray(d.columns["seqno"]).astype(int)
    xs, ys, zs = (np.asarray(d.columns[c], float) for c in ("x", "y", "z"))
    ts, vals = [], []
    for k in range(dn.size):
        info = hdr.get(int(dn[k]))
        if info is None:
            continue
        us, mul, rate = info
        n = xs.shape[1]
        t0 = us * (1e-6 if us > 1e3 else 1.0)  # SampleUS is µs unless the reader already scaled it to s
        ts.append(t0 + (seq[k] * n + np.arange(n)) / rate)
        vals.append(np.stack([xs[k], ys[k], zs[k]], axis=1) / mul)
    if not ts:
        return None
    t, v = np.concatenate(ts), np.concatenate(vals)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def _accel_candidates(rec: Recording, range_g: float | None) -> list[tuple[str, np.ndarray, np.ndarray, str]]:
    """(source, t, (n, 3) FRD specific force, how) for every default accelerometer source present."""
    out = []
    b = _isbd(rec)
    if b is not None:
        out.append(("ISBD.x,y,z", b[0], b[1], "DataFlash batch sampler ISBH/ISBD, instance 0 (FRD)"))
    plain = [("IMU[0]", ("AccX", "AccY", "AccZ")), ("IMU", ("AccX", "AccY", "AccZ")),
             ("ACC[0]", ("AccX", "AccY", "AccZ")), ("ACC", ("AccX", "AccY", "AccZ")),
             ("HIGHRES_IMU", ("xacc", "yacc", "zacc")), ("SCALED_IMU", ("xacc", "yacc", "zacc")),
             ("SCALED_IMU2", ("xacc", "yacc", "zacc")), ("SCALED_IMU3", ("xacc", "yacc", "zacc")),
             ("sensor_combined", ("accelerometer_m_s2[0]", "accelerometer_m_s2[1]", "accelerometer_m_s2[2]")),
             ("vehicle_acceleration", ("xyz[0]", "xyz[1]", "xyz[2]")),
             ("sensor_accel[0]", ("x", "y", "z")), ("sensor_accel", ("x", "y", "z"))]
    for name, cols in plain:
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and set(cols) <= set(tab.columns):
            a = np.stack([np.asarray(tab.columns[c], float) for c in cols], axis=1)
            out.append((f"{name}.{','.join(cols)}", np.asarray(tab.t_s, float), a, f"{rec.format} {name} (FRD)"))
    raw = rec.tables.get("RAW_IMU")
    if raw is not None and len(raw) and range_g:
        # the ingester read the raw counts as mG; a count is range_g / 32768 g
        a = np.stack([np.asarray(raw.columns[c], float) for c in ("xacc", "yacc", "zacc")], axis=1)
        a = a / (9.80665e-3) * (range_g * 9.80665 / 32768.0)
        out.append(("RAW_IMU.xacc,yacc,zacc", np.asarray(raw.t_s, float), a,
                    f"MAVLink RAW_IMU counts scaled by accel_range_g = {range_g:g} (FRD)"))
    for tab in _by_schema(rec, "sensor_msgs/msg/Imu"):
        cols = ("linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z")
        if set(cols) <= set(tab.columns):
            a = np.stack([np.asarray(tab.columns[c], float) * s for c, s in zip(cols, _FLU_TO_FRD)], axis=1)
            out.append((f"{tab.name}.{','.join(cols)}", np.asarray(tab.t_s, float), a,
                        "ROS 2 sensor_msgs/Imu, REP 103 FLU turned to FRD (y, z negated)"))
    return out


def _rate(t: np.ndarray) -> float:
    dt = np.diff(t)
    dt = dt[dt > 0]
    return float(1.0 / np.median(dt)) if dt.size else 0.0


def _velocity(rec: Recording) -> tuple[str, np.ndarray, np.ndarray, str] | None:
    for name, cols, how in [("XKF1[0]", ("VN", "VE", "VD"), "EKF3 velocity (NED)"),
                            ("XKF1", ("VN", "VE", "VD"), "EKF3 velocity (NED)"),
                            ("NKF1[0]", ("VN", "VE", "VD"), "EKF2 velocity (NED)"),
                            ("NKF1", ("VN", "VE", "VD"), "EKF2 velocity (NED)"),
                            ("LOCAL_POSITION_NED", ("vx", "vy", "vz"), "MAVLink LOCAL_POSITION_NED (NED)"),
                            ("GLOBAL_POSITION_INT", ("vx", "vy", "vz"), "MAVLink GLOBAL_POSITION_INT (NED)"),
                            ("vehicle_local_position", ("vx", "vy", "vz"), "PX4 vehicle_local_position (NED)")]:
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and set(cols) <= set(tab.columns):
            v = np.stack([np.asarray(tab.columns[c], float) for c in cols], axis=1)
            return f"{name}.{','.join(cols)}", np.asarray(tab.t_s, float), v, how
    for tab in _by_schema(rec, "nav_msgs/msg/Odometry"):
        cols = ("linear.x", "linear.y", "linear.z")
        if set(cols) <= set(tab.columns):
            v = np.stack([np.asarray(tab.columns[c], float) for c in cols], axis=1)
            return f"{tab.name}.{','.join(cols)}", np.asarray(tab.t_s, float), v, "ROS 2 Odometry twist (child frame)"
    gps = _tab(rec, "GPS[0]", "GPS")
    if gps is not None and {"Spd", "VZ"} <= set(gps.columns):
        spd, vz = np.asarray(gps.columns["Spd"], float), np.asarray(gps.columns["VZ"], float)
        v = np.stack([spd, np.zeros_like(spd), vz], axis=1)
        return f"{gps.name}.Spd,VZ", np.asarray(gps.t_s, float), v, "GPS ground speed and vertical rate"
    return None


P_ISA_PA = 101325.0  #: ISA sea-level pressure [Pa]


def pressure_altitude(p_pa: np.ndarray) -> np.ndarray:
    """ISA pressure altitude of an absolute pressure (troposphere: 44330.8 (1 - (p/p0)^0.190263)).

    Parameters
    ----------
    p_pa : array_like
        Absolute pressure [Pa].

    Returns
    -------
    ndarray
        Pressure altitude above the ISA sea-level pressure ``P_ISA_PA`` [m].
    """
    return 44330.8 * (1.0 - np.power(np.asarray(p_pa, float) / P_ISA_PA, 0.190263))


def _altitude(rec: Recording) -> tuple[str, np.ndarray, np.ndarray, str] | None:
    """Barometric altitude (up) [m]: the raw sensor first, the fused altitudes last."""
    for name in ("BARO[0]", "BARO"):
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and "Alt" in tab.columns:
            return f"{name}.Alt", np.asarray(tab.t_s, float), np.asarray(tab.columns["Alt"], float), \
                "DataFlash barometer altitude"
    tab = rec.tables.get("SCALED_PRESSURE")
    if tab is not None and len(tab) and "press_abs" in tab.columns:
        p = np.asarray(tab.columns["press_abs"], float)
        p = p * 100.0 if tab.units.get("press_abs") == "hPa" else p
        return "SCALED_PRESSURE.press_abs", np.asarray(tab.t_s, float), pressure_altitude(p), \
            "MAVLink absolute pressure -> ISA pressure altitude"
    for t in _by_schema(rec, "sensor_msgs/msg/FluidPressure"):
        if "fluid_pressure" in t.columns:
            return f"{t.name}.fluid_pressure", np.asarray(t.t_s, float), \
                pressure_altitude(np.asarray(t.columns["fluid_pressure"], float)), \
                "ROS 2 FluidPressure [Pa] -> ISA pressure altitude"
    for name, col, how in (("vehicle_air_data", "baro_alt_meter", "PX4 barometric altitude"),
                           ("VFR_HUD", "alt", "MAVLink VFR_HUD altitude (the autopilot's, MSL)")):
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and col in tab.columns:
            return f"{name}.{col}", np.asarray(tab.t_s, float), np.asarray(tab.columns[col], float), how
    return None


def _pwm_to_unit(x: np.ndarray) -> np.ndarray:
    return (np.asarray(x, float) - PWM_MIN_S) / (PWM_MAX_S - PWM_MIN_S)


def _throttle(rec: Recording) -> tuple[str, np.ndarray, np.ndarray, str] | None:
    for name, col in [("RCOU", "C3"), ("SERVO_OUTPUT_RAW", "servo3_raw")]:
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and col in tab.columns:
            return (f"{name}.{col}", np.asarray(tab.t_s, float), _pwm_to_unit(tab.columns[col]),
                    f"output 3 pulse width, {PWM_MIN_S * 1e6:g}..{PWM_MAX_S * 1e6:g} µs -> 0..1")
    tab = _tab(rec, "actuator_outputs[0]", "actuator_outputs")
    if tab is not None and "output[0]" in tab.columns:
        x = np.asarray(tab.columns["output[0]"], float)
        if x.size and np.nanmax(np.abs(x)) > 10:  # a pulse width in µs
            return (f"{tab.name}.output[0]", np.asarray(tab.t_s, float), _pwm_to_unit(x * 1e-6),
                    "PX4 actuator_outputs output[0] pulse width [µs] -> 0..1")
        return f"{tab.name}.output[0]", np.asarray(tab.t_s, float), x, "PX4 actuator_outputs output[0] (0..1)"
    return None


def _thrust(rec: Recording) -> tuple[str, np.ndarray, np.ndarray, str] | None:
    for name, tab in rec.tables.items():
        if name.startswith("NAMED_VALUE_FLOAT[") and "value" in tab.columns and len(tab):
            label = name[len("NAMED_VALUE_FLOAT["):].split("]")[0].lower()
            if label.startswith(_THRUST_NAMES) and "@" not in name.split("]")[0]:
                return (f"{name}.value", np.asarray(tab.t_s, float), np.asarray(tab.columns["value"], float),
                        "MAVLink NAMED_VALUE_FLOAT, N")
    for tab in _by_schema(rec, "geometry_msgs/msg/WrenchStamped"):
        cols = [c for c in ("wrench.force.x", "wrench.force.y", "wrench.force.z", "force.x", "force.y", "force.z")
                if c in tab.columns]
        if cols:
            rng = [float(np.nanmax(tab.columns[c]) - np.nanmin(tab.columns[c])) for c in cols]
            c = cols[int(np.argmax(rng))]
            return (f"{tab.name}.{c}", np.asarray(tab.t_s, float), np.asarray(tab.columns[c], float),
                    "ROS 2 WrenchStamped, the force component with the largest range")
    return None


def _mode(rec: Recording) -> tuple[str, np.ndarray, np.ndarray, str] | None:
    for name, col in [("MODE", "ModeNum"), ("HEARTBEAT", "custom_mode"), ("vehicle_status", "nav_state")]:
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and col in tab.columns:
            return f"{name}.{col}", np.asarray(tab.t_s, float), np.asarray(tab.columns[col], float), "flight mode"
    return None


def _attitude(rec: Recording) -> tuple[str, np.ndarray, np.ndarray, str] | None:
    for name, cols in [("ATT", ("Roll", "Pitch", "Yaw")), ("ATTITUDE", ("roll", "pitch", "yaw"))]:
        tab = rec.tables.get(name)
        if tab is not None and len(tab) and set(cols) <= set(tab.columns):
            return (f"{name}.{','.join(cols)}", np.asarray(tab.t_s, float),
                    np.stack([np.asarray(tab.columns[c], float) for c in cols], axis=1), "Euler angles")
    tab = rec.tables.get("vehicle_attitude")
    qc = ("q[0]", "q[1]", "q[2]", "q[3]")
    if tab is not None and len(tab) and set(qc) <= set(tab.columns):
        w, x, y, z = (np.asarray(tab.columns[c], float) for c in qc)
        roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return "vehicle_attitude.q", np.asarray(tab.t_s, float), np.stack([roll, pitch, yaw], axis=1), \
            "PX4 quaternion -> Euler angles"
    return None


# ------------------------------------------------------------------------------------------------- assembly
def _declared(rec: Recording, spec: Any, where: str) -> tuple[str, np.ndarray, np.ndarray, str, float, float]:
    src, sign, scale = parse_spec(spec, where)
    tab, col = resolve_source(rec, src)
    return src, np.asarray(tab.t_s, float), np.asarray(tab.columns[col], float) * sign * scale, \
        f"declared in {where}", sign, scale


def _on(t_to: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y(t)`` held (last value at or before) onto ``t_to``; NaN before the first sample."""
    i = np.searchsorted(t, t_to, side="right") - 1
    out = np.where(i >= 0, y[np.clip(i, 0, None)], np.nan)
    return out.astype(float)


def _sorted(t: np.ndarray, *ys: np.ndarray) -> tuple[np.ndarray, ...]:
    ok = np.isfinite(t)
    order = np.argsort(t[ok], kind="stable")
    return (t[ok][order],) + tuple(np.asarray(y)[ok][order] for y in ys)


def map_channels(rec: Recording, channels: Mapping[str, Any] | None = None, *, where: str = "channels",
                 accel_range_g: float | None = None) -> Recording:
    """Add the standard analysed tables to a flight-log recording.

    Parameters
    ----------
    rec : Recording
        A flight log (other formats are returned unchanged).
    channels : mapping, optional
        The ``[channels]`` declarations of the sidecar/campaign (they win over the defaults).
    where : str
        Where the declarations come from (``"sidecar:<path>"``), for the sources and error messages.
    accel_range_g : float, optional
        Declared accelerometer full scale [g]: scales ``RAW_IMU`` counts.

    Returns
    -------
    Recording
        A copy with tables among :data:`STANDARD_TABLES` added (an existing table of that name is kept)
        and ``meta["channel_sources"]``: ``{"accel/a_x": {"source", "how", "sign", "scale"}, ...}``.
    """
    if rec.format not in FLIGHT_FORMATS:
        return rec
    decl = dict(channels or {})
    sources: dict[str, dict[str, Any]] = {}
    tables: dict[str, Table] = {}

    def note(ch: str, src: str, how: str, sign: float = 1.0, scale: float = 1.0) -> None:
        sources[ch] = {"source": src, "how": how, "sign": sign, "scale": scale}

    # acceleration: declared axes, else the fastest default source, then the axis map
    keys = ("accel_x", "accel_y", "accel_z")
    if any(k in decl for k in keys):
        missing = [k for k in keys if k not in decl]
        if missing:
            raise SchemaError(where, "key 'channels'", found=f"no {', '.join(missing)}",
                              expected="all of accel_x, accel_y, accel_z when one is declared")
        got = [_declared(rec, decl[k], where) for k in keys]
        t = got[0][1]
        a = np.stack([g[2] if g[1] is t or np.array_equal(g[1], t) else np.interp(t, g[1], g[2]) for g in got], 1)
        names = [g[0] for g in got]
        hows = [(g[3], g[4], g[5]) for g in got]
    else:
        cands = _accel_candidates(rec, accel_range_g)
        if cands:
            src, t, a, how = max(cands, key=lambda c: (_rate(c[1]), -cands.index(c)))
            cols = src.split(".", 1)[1].split(",") if "," in src else [src] * 3
            base = src.split(".", 1)[0]
            names = [f"{base}.{c}" for c in cols]
            hows = [(f"default: {how}", 1.0, 1.0)] * 3
        else:
            t = None
    if t is not None:
        if "accel_axes" in decl:
            amap = _parse_axes(decl["accel_axes"], where)
            a = np.stack([a[:, i] * s for i, s in amap], axis=1)
            names = [names[i] for i, _ in amap]
            hows = [(h + f"; axis map {decl['accel_axes']!r} ({where})", h2 * s, sc)
                    for (i, s), (h, h2, sc) in zip(amap, [hows[i] for i, _ in amap])]
        t, ax, ay, az = _sorted(t, a[:, 0], a[:, 1], a[:, 2])
        tables["accel"] = Table("accel", t, {"a_x": ax, "a_y": ay, "a_z": az},
                                dict.fromkeys(("a_x", "a_y", "a_z"), "m/s^2"),
                                {"sensor": "accel", "frame": "FRD", "rate_hz": _rate(t)})
        for c, n, (h, s, sc) in zip(("a_x", "a_y", "a_z"), names, hows):
            note(f"accel/{c}", n, h, s, sc)

    _vector_table(rec, decl, where, tables, note, "velocity", ("vel_x", "vel_y", "vel_z"), ("v_x", "v_y", "v_z"),
                  "m/s", _velocity)
    _vector_table(rec, decl, where, tables, note, "attitude", ("roll", "pitch", "yaw"), ("roll", "pitch", "yaw"),
                  "rad", _attitude)
    if "velocity" in tables:
        v = tables["velocity"]
        spd = np.sqrt(sum(np.square(np.asarray(v.columns[c], float)) for c in ("v_x", "v_y", "v_z")))
        tables["velocity"] = Table("velocity", v.t_s, {**v.columns, "speed": spd}, {**v.units, "speed": "m/s"},
                                   v.meta)
    thr = _scalar(rec, decl, where, "throttle", _throttle)
    if thr is not None:
        t, y = _sorted(thr[1], thr[2])
        tables["throttle"] = Table("throttle", t, {"command": y}, {"command": "1"})
        note("throttle/command", thr[0], thr[3], thr[4], thr[5])
    esc = _tab(rec, "ESC", *sorted((n for n in rec.tables if n.startswith("ESC[")),
                                   key=lambda n: int(n[4:-1]) if n[4:-1].isdigit() else 99))
    if esc is not None and "RPM" in esc.columns:
        t, y = _sorted(np.asarray(esc.t_s, float), np.asarray(esc.columns["RPM"], float))
        tables["esc"] = Table("esc", t, {"speed": y}, {"speed": esc.units.get("RPM", "rad/s")})
        note("esc/speed", f"{esc.name}.RPM", "default: DataFlash ESC telemetry")
    f = _scalar(rec, decl, where, "thrust", _thrust)
    if f is not None:
        t, y = _sorted(f[1], f[2])
        cols, units = {"thrust": y}, {"thrust": "N"}
        if "throttle" in tables:
            th = tables["throttle"]
            cols["command"] = _on(t, np.asarray(th.t_s), np.asarray(th.columns["command"], float))
            units["command"] = "1"
            note("thrust/command", sources["throttle/command"]["source"], "the throttle held onto the thrust samples")
        tables["thrust"] = Table("thrust", t, cols, units)
        note("thrust/thrust", f[0], f[3], f[4], f[5])
    alt = _scalar(rec, decl, where, "altitude", _altitude)
    if alt is not None:
        t, y = _sorted(alt[1], alt[2])
        tables["altitude"] = Table("altitude", t, {"alt": y}, {"alt": "m"})
        note("altitude/alt", alt[0], alt[3], alt[4], alt[5])
    md = _scalar(rec, decl, where, "mode", _mode)
    if md is not None:
        t, y = _sorted(md[1], md[2])
        tables["mode"] = Table("mode", t, {"mode": y}, {"mode": "1"})
        note("mode/mode", md[0], md[3], md[4], md[5])
    new = {k: v for k, v in tables.items() if k not in rec.tables}
    meta = dict(rec.meta)
    meta["channel_sources"] = {k: v for k, v in sources.items() if k.split("/")[0] in new}
    return replace(rec, tables={**rec.tables, **new}, meta=meta)


def _scalar(rec: Recording, decl: Mapping[str, Any], where: str, key: str, default: Any):
    if key in decl:
        return _declared(rec, decl[key], where)
    got = default(rec)
    return None if got is None else (got[0], got[1], got[2], f"default: {got[3]}", 1.0, 1.0)


def _vector_table(rec: Recording, decl: Mapping[str, Any], where: str, tables: dict[str, Table], note: Any,
                  name: str, keys: tuple[str, ...], cols: tuple[str, ...], unit: str, default: Any) -> None:
    if any(k in decl for k in keys):
        got = {k: _declared(rec, decl[k], where) for k in keys if k in decl}
        t = next(iter(got.values()))[1]
        data = {c: (np.interp(t, got[k][1], got[k][2]) if k in got else np.full(t.size, np.nan))
                for k, c in zip(keys, cols)}
        for k, c in zip(keys, cols):
            if k in got:
                note(f"{name}/{c}", got[k][0], got[k][3], got[k][4], got[k][5])
    else:
        d = default(rec)
        if d is None:
            return
        src, t, v, how = d
        base, _, names = src.partition(".")
        parts = names.split(",") if "," in names else [names] * len(cols)
        data = {c: v[:, i] for i, c in enumerate(cols)}
        for c, p in zip(cols, parts):
            note(f"{name}/{c}", f"{base}.{p}", f"default: {how}")
    t_sorted, *vals = _sorted(t, *data.values())
    tables[name] = Table(name, t_sorted, dict(zip(data, vals)), dict.fromkeys(data, unit))
