"""The takeoff's motion-capture recording in ROS 2 (MCAP): marker positions of a result, wing and body poses
from a motion-capture bridge, the body IMU and the throttle command (``synth.campaign``'s takeoff writer)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import ModelError
from . import sensors
from .sensors import Noise
from .writers_mcap import write_mcap_ros2

__all__ = ["MCAP_START_NS", "THROTTLE_TOPIC", "marker_positions_of", "write_takeoff_mcap"]

MCAP_START_NS = 1_700_000_000_000_000_000  #: log time of the first message of a synthetic MCAP [ns]
THROTTLE_TOPIC = "/throttle"  #: topic of the takeoff MCAP's throttle command (std_msgs/Float64, 0..1)


def marker_positions_of(result: Any, marker_set: Mapping[str, Mapping[str, Any]], t: np.ndarray) -> dict[str, np.ndarray]:
    """``{name: (n, 3)}`` N-frame positions [m] from the takeoff result's ``marker_positions``.

    Parameters
    ----------
    result : takeoff result
        A simulation result with ``marker_positions(marker_set, t)`` (a mapping or a DataFrame).
    marker_set : mapping
        ``name -> {body, u_mm, v_mm, z_mm}`` of the markers wanted.
    t : ndarray
        Times [s] of the result's clock.

    Returns
    -------
    dict of str to ndarray
        Each marker's positions, shape ``(len(t), 3)`` [m].

    Raises
    ------
    ModelError
        A marker's three columns are not in the result's table.
    """
    pos = result.marker_positions(marker_set, t)
    out: dict[str, np.ndarray] = {}
    if isinstance(pos, Mapping):
        for name in marker_set:
            out[name] = np.asarray(pos[name], dtype=float).reshape(-1, 3)
        return out
    cols = list(pos.columns)  # a DataFrame: "<name>.x" ... or "<name>.x_m" ...
    for name in marker_set:
        sel = [c for c in cols if str(c).startswith(f"{name}.") or str(c).startswith(f"{name}_")]
        if len(sel) != 3:
            raise ModelError(f"marker_positions: columns of {name!r} not found among {cols[:8]}")
        out[name] = np.asarray(pos[sel].to_numpy(), dtype=float)
    return out


def write_takeoff_mcap(path: Path, res: Any, t_sim: np.ndarray, idx: np.ndarray, t_file: np.ndarray, sub: int,
                       markers: Mapping[str, Mapping[str, Any]], seen: Mapping[str, np.ndarray], subject: str,
                       water: float, noise: Noise, rng: np.random.Generator, throttle: Any = None,
                       g: float = 9.81) -> dict[str, str]:
    """A ROS 2 recording of the takeoff: PoseStamped of wing and body from a motion-capture bridge (published
    only while >= 3 markers of the body are seen), the body IMU (sensor_msgs/Imu) at twice the rate, and the
    throttle command when given (std_msgs/Float64 on :data:`THROTTLE_TOPIC`).

    Parameters
    ----------
    path : Path
        The MCAP file to write.
    res : takeoff result
        The simulation (its ``marker_positions``).
    t_sim : ndarray
        The simulation's times [s].
    idx : ndarray
        Index into ``t_sim`` of each IMU sample.
    t_file : ndarray
        File time of each IMU sample [s] (from ``MCAP_START_NS``).
    sub : int
        IMU samples per capture frame (a pose every ``sub``-th IMU sample).
    markers : mapping
        The marker set, ``name -> {body, u_mm, v_mm, z_mm}``.
    seen : mapping
        ``"<subject>:<marker>" -> (n_frames, 3)`` captured positions, NaN where the marker is unseen.
    subject : str
        The Vicon subject (names the topics).
    water : float
        Lab height of the water surface [m].
    noise : Noise
        Its ``mocap_m`` [m] perturbs the poses, its ``accel_g`` [g] the IMU.
    rng : numpy.random.Generator
        Source of the noise.
    throttle : (ndarray, ndarray), optional
        ``(t [s], value)`` of the throttle command, file clock.
    g : float
        The model's gravity [m/s²] (the IMU reads the specific force).

    Returns
    -------
    dict
        ``{"wing_topic", "body_topic"}``: the pose topics written.
    """
    # pivot and unit-axis points of each body give positions and angles without relying on state names
    probe = {"_Wo": {"body": "W", "u_mm": 0.0, "v_mm": 0.0, "z_mm": 0.0},
             "_Wx": {"body": "W", "u_mm": 1000.0, "v_mm": 0.0, "z_mm": 0.0},
             "_Bx": {"body": "B", "u_mm": 1000.0, "v_mm": 0.0, "z_mm": 0.0},
             "_IMU": {"body": "B", "u_mm": 15.0, "v_mm": 0.0, "z_mm": 0.0}}
    pr = {k: v[idx] for k, v in marker_positions_of(res, probe, t_sim).items()}
    q_w = np.arctan2(pr["_Wx"][:, 1] - pr["_Wo"][:, 1], pr["_Wx"][:, 0] - pr["_Wo"][:, 0])
    th_b = np.unwrap(np.arctan2(pr["_Bx"][:, 1] - pr["_Wo"][:, 1], pr["_Bx"][:, 0] - pr["_Wo"][:, 0]))
    th_b_cap = th_b[::sub]
    q_w_cap = np.unwrap(q_w)[::sub]
    t_cap = t_file[::sub]

    def quat(angle: np.ndarray) -> np.ndarray:  # rotation by angle about ẑN = -Y (Vicon), as x, y, z, w
        return np.column_stack([np.zeros_like(angle), -np.sin(angle / 2), np.zeros_like(angle), np.cos(angle / 2)])

    wo = sensors.vicon_from_newtonian(pr["_Wo"][::sub], water)
    poses = {}
    topics = {"wing_topic": f"/vicon/{subject}_wing/pose", "body_topic": f"/vicon/{subject}_body/pose"}
    for body, angle, topic in (("W", q_w_cap, topics["wing_topic"]), ("B", th_b_cap, topics["body_topic"])):
        names = [f"{subject}:{m}" for m, d in markers.items() if d["body"] == body]
        n_seen = np.sum([~np.isnan(seen[m][:, 0]) for m in names], axis=0)
        ok = n_seen >= 3
        p = wo + (rng.normal(0.0, noise.mocap_m * 0.6, wo.shape) if noise.mocap_m else 0.0)
        a = angle + (rng.normal(0.0, noise.mocap_m * 4.0, angle.shape) if noise.mocap_m else 0.0)
        poses[topic] = (t_cap[ok], p[ok], quat(a[ok]))
    dt = float(t_file[1] - t_file[0])  # the IMU period
    acc_n = np.gradient(np.gradient(pr["_IMU"], dt, axis=0), dt, axis=0)
    f_n = acc_n + np.array([0.0, g, 0.0])
    f_b = np.column_stack([f_n[:, 0] * np.cos(th_b) + f_n[:, 1] * np.sin(th_b),
                           -f_n[:, 0] * np.sin(th_b) + f_n[:, 1] * np.cos(th_b), np.zeros_like(th_b)])
    gyro = np.column_stack([np.zeros_like(th_b), np.zeros_like(th_b), np.gradient(th_b, dt)])
    if noise.accel_g:
        f_b = f_b + rng.normal(0.0, noise.accel_g * 9.80665, f_b.shape)
        gyro = gyro + rng.normal(0.0, 0.005, gyro.shape)
    write_mcap_ros2(path, poses, (f"/{subject.lower()}/imu", t_file, quat(th_b), gyro, f_b),
                    start_ns=MCAP_START_NS, scalars={THROTTLE_TOPIC: throttle} if throttle else None)
    return topics
