"""Synthetic ROS 2 MCAP recordings: motion-capture poses, IMU, odometry and load-cell wrenches (CDR, zstd).

:func:`write_mcap_ros2` writes what a motion-capture bridge and an IMU driver record; the file is read back by
the ``mcap`` reference library in the tests.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["write_mcap_ros2"]


_SEP = "\n" + "=" * 80 + "\n"
#: the ROS 2 message definitions the recordings use, each once (its fields; dependencies follow it in a schema)
_DEFS = {
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation",
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance",
    "geometry_msgs/Twist": "Vector3  linear\nVector3  angular",
    "geometry_msgs/Wrench": "Vector3  force\nVector3  torque",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
}
_STAMPED = ("std_msgs/Header", "builtin_interfaces/Time")


def _schema(fields: str, *deps: str) -> str:
    """A message's schema text (ros2msg): its fields, then the definition of every message it uses."""
    return _SEP.join([fields, *(f"MSG: {d}\n{_DEFS[d]}" for d in deps)])


_FLOAT64 = "float64 data"
_FLUID_PRESSURE = _schema("std_msgs/Header header\nfloat64 fluid_pressure\nfloat64 variance", *_STAMPED)


_POSE_STAMPED = _schema("std_msgs/Header header\ngeometry_msgs/Pose pose", *_STAMPED, "geometry_msgs/Pose",
                        "geometry_msgs/Point", "geometry_msgs/Quaternion")
_IMU = _schema("std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
               "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
               "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance",
               *_STAMPED, "geometry_msgs/Quaternion", "geometry_msgs/Vector3")
_ODOMETRY = _schema("std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
                    "geometry_msgs/TwistWithCovariance twist", *_STAMPED, "geometry_msgs/PoseWithCovariance",
                    "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
                    "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3")
_WRENCH = _schema("std_msgs/Header header\ngeometry_msgs/Wrench wrench", *_STAMPED, "geometry_msgs/Wrench",
                  "geometry_msgs/Vector3")


def _stamp(t_ns: int) -> dict[str, int]:
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


def write_mcap_ros2(
    path: str | PathLike[str],
    poses: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    imu: tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    *,
    odometry: tuple[str, np.ndarray, np.ndarray] | None = None,
    wrench: tuple[str, np.ndarray, np.ndarray] | None = None,
    pressure: tuple[str, np.ndarray, np.ndarray] | None = None,
    scalars: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
    start_ns: int = 1_700_000_000_000_000_000,
    frame_id: str = "world",
) -> Path:
    """Write a ROS 2 MCAP (CDR, zstd chunks) as a motion-capture bridge and an IMU driver record it.

    Parameters
    ----------
    poses : mapping
        ``topic -> (t_s, position_m (n, 3), quaternion_xyzw (n, 4))``, one ``geometry_msgs/msg/PoseStamped``
        per sample (the header stamp and the log time are ``start_ns + t_s``).
    imu : tuple, optional
        ``(topic, t_s, orientation_xyzw (n, 4), angular_velocity_radps (n, 3), linear_acceleration_mps2
        (n, 3))`` as ``sensor_msgs/msg/Imu`` (linear acceleration is specific force, as ROS's REP 145 says).
    odometry : tuple, optional
        ``(topic, t_s, linear_velocity_mps (n, 3))`` as ``nav_msgs/msg/Odometry`` (twist in the child frame
        ``base_link``, pose at the origin): an estimator's state.
    wrench : tuple, optional
        ``(topic, t_s, force_N (n, 3))`` as ``geometry_msgs/msg/WrenchStamped`` (a load cell).
    pressure : tuple, optional
        ``(topic, t_s, pressure_Pa (n,))`` as ``sensor_msgs/msg/FluidPressure`` (a barometer).
    scalars : mapping, optional
        ``topic -> (t_s, values (n,))`` as ``std_msgs/msg/Float64`` (a throttle command, a setpoint).
    start_ns : int
        Epoch of ``t_s = 0`` [ns since the UNIX epoch].
    frame_id : str
        Header frame of the poses.
    path : str or PathLike
        The recording to write.

    Returns
    -------
    Path
        The written recording.
    """
    from mcap_ros2.writer import Writer  # heavy import, only when MCAP is written

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    events: list[tuple[int, int, str, Any, dict[str, Any]]] = []
    with open(path, "wb") as fh:
        writer = Writer(fh)
        pose_schema = writer.register_msgdef("geometry_msgs/msg/PoseStamped", _POSE_STAMPED)
        for order, (topic, (t, pos, quat)) in enumerate(poses.items()):
            t_ns = start_ns + np.round(np.asarray(t, float) * 1e9).astype(np.int64)
            for i in range(t_ns.size):
                p, q = pos[i], quat[i]
                msg = {"header": {"stamp": _stamp(int(t_ns[i])), "frame_id": frame_id},
                       "pose": {"position": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
                                "orientation": {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]),
                                                "w": float(q[3])}}}
                events.append((int(t_ns[i]), order, topic, pose_schema, msg))
        if imu is not None:
            topic, t, quat, gyro, acc = imu
            imu_schema = writer.register_msgdef("sensor_msgs/msg/Imu", _IMU)
            t_ns = start_ns + np.round(np.asarray(t, float) * 1e9).astype(np.int64)
            cov = [0.0] * 9
            for i in range(t_ns.size):
                msg = {"header": {"stamp": _stamp(int(t_ns[i])), "frame_id": "imu_link"},
                       "orientation": dict(zip("xyzw", map(float, quat[i]))),
                       "orientation_covariance": cov,
                       "angular_velocity": dict(zip("xyz", map(float, gyro[i]))),
                       "angular_velocity_covariance": cov,
                       "linear_acceleration": dict(zip("xyz", map(float, acc[i]))),
                       "linear_acceleration_covariance": cov}
                events.append((int(t_ns[i]), len(poses), topic, imu_schema, msg))
        zero3 = {"x": 0.0, "y": 0.0, "z": 0.0}
        if odometry is not None:
            topic, t, vel = odometry
            od_schema = writer.register_msgdef("nav_msgs/msg/Odometry", _ODOMETRY)
            t_ns = start_ns + np.round(np.asarray(t, float) * 1e9).astype(np.int64)
            cov36 = [0.0] * 36
            for i in range(t_ns.size):
                msg = {"header": {"stamp": _stamp(int(t_ns[i])), "frame_id": "odom"}, "child_frame_id": "base_link",
                       "pose": {"pose": {"position": zero3, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                                "covariance": cov36},
                       "twist": {"twist": {"linear": dict(zip("xyz", map(float, vel[i]))), "angular": zero3},
                                 "covariance": cov36}}
                events.append((int(t_ns[i]), len(poses) + 1, topic, od_schema, msg))
        if wrench is not None:
            topic, t, force = wrench
            w_schema = writer.register_msgdef("geometry_msgs/msg/WrenchStamped", _WRENCH)
            t_ns = start_ns + np.round(np.asarray(t, float) * 1e9).astype(np.int64)
            for i in range(t_ns.size):
                msg = {"header": {"stamp": _stamp(int(t_ns[i])), "frame_id": "load_cell"},
                       "wrench": {"force": dict(zip("xyz", map(float, force[i]))), "torque": zero3}}
                events.append((int(t_ns[i]), len(poses) + 2, topic, w_schema, msg))
        if pressure is not None:
            topic, t, p_pa = pressure
            p_schema = writer.register_msgdef("sensor_msgs/msg/FluidPressure", _FLUID_PRESSURE)
            t_ns = start_ns + np.round(np.asarray(t, float) * 1e9).astype(np.int64)
            for i in range(t_ns.size):
                msg = {"header": {"stamp": _stamp(int(t_ns[i])), "frame_id": "baro"},
                       "fluid_pressure": float(p_pa[i]), "variance": 0.0}
                events.append((int(t_ns[i]), len(poses) + 3, topic, p_schema, msg))
        for k, (topic, (t, vals)) in enumerate((scalars or {}).items()):
            f_schema = writer.register_msgdef("std_msgs/msg/Float64", _FLOAT64)
            t_ns = start_ns + np.round(np.asarray(t, float) * 1e9).astype(np.int64)
            for i in range(t_ns.size):
                events.append((int(t_ns[i]), len(poses) + 4 + k, topic, f_schema, {"data": float(vals[i])}))
        events.sort(key=lambda e: (e[0], e[1]))
        seq: dict[str, int] = {}
        for t_ns_i, _, topic, schema, msg in events:
            seq[topic] = seq.get(topic, 0) + 1
            writer.write_message(topic, schema, msg, log_time=t_ns_i, publish_time=t_ns_i, sequence=seq[topic])
        writer.finish()
    return path
