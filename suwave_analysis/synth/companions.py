"""A trial recorded twice, on two clocks: a Vicon takeoff and the autopilot's DataFlash log of it.

:func:`make_takeoff_with_log` simulates one takeoff with the takeoff model and writes

* ``<name>.csv`` -- the Vicon Nexus capture of the markers (``Noise`` as for campaigns: noise, dropouts,
  markers under water unseen), frames from 0 at ``vicon_rate_hz``;
* ``<name>_ap.bin`` -- the autopilot's log on its boot clock: ``IMU`` at ``imu_rate_hz`` at the marker
  ``imu_marker`` (the specific force of that point, in axes turned by a random fixed rotation, with white
  noise), starting ``lead_s`` before the capture, and ``RCOU`` at ``rcou_rate_hz`` with channel 3 stepping
  from 1000 µs to ``step_us`` at the command;
* ``<name>.toml`` -- the sidecar: ``kind = "takeoff"``, ``companions = ["<name>_ap.bin"]``,
  ``clock_marker`` (no ``t_command_s``: it comes from the log).

The truth returned: ``clock_offset_s`` (``t_vicon = t_log + clock_offset_s``, ``-boot_s``), ``t_command_s``
on the Vicon clock, the IMU period; nothing of it is in the files.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ..markers import DEFAULT_MARKERS
from . import sensors, writers
from .campaign import marker_positions_of, kind_model
from .flight_writers import DataflashStream, write_dataflash
from .sensors import Noise

__all__ = ["make_takeoff_with_log"]

G0 = 9.80665


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _handling(t: np.ndarray, t_quiet: float, rng: np.random.Generator, n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """The vehicle set into the water by hand before the command: a rigid translation made of smooth bumps that
    are over by ``t_quiet`` (N frame [m]), and its second derivative [m/s^2]."""
    p, a = np.zeros((t.size, 3)), np.zeros((t.size, 3))
    for _ in range(n):
        w = float(rng.uniform(0.2, 0.5))
        c = float(rng.uniform(0.3, max(0.31, t_quiet - 2.0 * w)))
        amp = rng.normal(0.0, 0.05, 3)
        u = (t - c) / w
        e = np.exp(-u ** 2)
        p += amp[None, :] * e[:, None]
        a += amp[None, :] * ((4.0 * u ** 2 - 2.0) / w ** 2 * e)[:, None]
    return p, a


def make_takeoff_with_log(folder: str | PathLike[str], name: str = "takeoff", *, seed: int = 0,
                          boot_s: float | None = None, vicon_rate_hz: float = 100.0, imu_rate_hz: float = 400.0,
                          rcou_rate_hz: float = 50.0, imu_marker: str = "B1", lead_s: float = 2.0,
                          step_us: float = 1900.0, t_end_s: float = 1.2, pre_s: float = 4.0,
                          noise: Noise | None = None) -> dict[str, Any]:
    """Write the capture, the log and the sidecar of one takeoff (module docstring); return the truth.

    Parameters
    ----------
    folder : str or PathLike
        Where the files are written (created if missing).
    name : str
        Stem of the files (``<name>.csv``, ``<name>_ap.bin``, ``<name>.toml``).
    seed : int
        Seed of every random draw (the command time, the boot clock, the rotation, the noise).
    boot_s : float, optional
        The log's clock at the capture's first frame [s] (default: uniform in 5..800 s).
    vicon_rate_hz, imu_rate_hz, rcou_rate_hz : float
        Rates of the capture, of the log's ``IMU`` and of its ``RCOU`` [Hz].
    imu_marker : str
        The marker whose point's specific force the IMU reads (the sidecar's ``clock_marker``).
    lead_s : float
        How long the log starts before the capture [s].
    step_us : float
        RCOU channel 3 from the command on [µs] (1000 µs before).
    t_end_s : float
        Model time simulated after the command [s].
    pre_s : float
        Capture before the command [s]: the vehicle is set into the water by hand (a rigid translation of
        smooth bumps, over 0.5 s before the command), then still.
    noise : Noise, optional
        Default ``Noise.preset("realistic")``; the IMU noise is its ``accel_g``.

    Returns
    -------
    dict
        ``vicon``, ``log``, ``sidecar`` (paths) and the truth: ``clock_offset_s`` (``-boot_s``),
        ``t_command_s`` (Vicon clock) [s], ``imu_period_s`` [s], ``imu_marker``, ``seed``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    noise = noise or Noise.preset("realistic")
    boot = float(rng.uniform(5.0, 800.0)) if boot_s is None else float(boot_s)
    model = kind_model("takeoff", None)
    t_cmd = round(pre_s + float(rng.uniform(0.0, 0.3)), 4)
    markers = {k: dict(v) for k, v in DEFAULT_MARKERS.items()}
    t_frames, t_model = sensors.capture_frames(vicon_rate_hz, t_cmd, t_end_s)
    fine = np.arange(0.0, t_end_s + 1e-9, 0.25e-3)
    grid = np.unique(np.concatenate([fine, t_model]))
    res = model.simulate({}, t_end=t_end_s, t_eval=grid)
    t_sim = np.asarray(res.t_s, float)
    keep = t_model <= t_sim[-1] + 1e-12
    t_frames, t_model = t_frames[keep], t_model[keep]
    pos = marker_positions_of(res, markers, t_sim)
    idx = np.clip(np.searchsorted(t_sim, t_model - 1e-12), 0, t_sim.size - 1)
    hand_p, _ = _handling(t_frames, t_cmd - 0.5, np.random.default_rng(seed + 1))
    seen = sensors.capture_markers({f"SUWAVE:{m}": p[idx] + hand_p for m, p in pos.items()}, rate_hz=vicon_rate_hz,
                                   water_level_m=0.0, noise=noise, rng=rng)
    vicon = writers.write_vicon_nexus(folder / f"{name}.csv", vicon_rate_hz, seen)
    # the IMU: specific force of the marker's point (Vicon axes, Z up), zero motion before the command
    p_v = sensors.vicon_from_newtonian(pos[imu_marker])
    f_v = np.gradient(np.gradient(p_v, t_sim, axis=0), t_sim, axis=0) + np.array([0.0, 0.0, G0])
    t_end = float(t_frames[-1])
    t_imu = np.arange(-lead_s + float(rng.random()) / imu_rate_hz, t_end, 1.0 / imu_rate_hz)  # Vicon clock
    tau = np.clip(t_imu - t_cmd, 0.0, None)
    f = np.stack([np.interp(tau, t_sim, f_v[:, i]) for i in range(3)], 1)
    f += sensors.vicon_from_newtonian(_handling(t_imu, t_cmd - 0.5, np.random.default_rng(seed + 1))[1])
    f = f @ _rotation(rng).T
    f += rng.normal(0.0, noise.accel_g * G0, f.shape)
    t_out = np.arange(math.ceil((-lead_s - t_cmd) * rcou_rate_hz), math.floor((t_end - t_cmd) * rcou_rate_hz) + 1)
    t_rc = t_cmd + t_out / rcou_rate_hz  # the autopilot's output loop ticks at the command
    c3 = np.where(t_rc >= t_cmd - 1e-9, step_us, 1000.0)
    ap = write_dataflash(folder / f"{name}_ap.bin", [
        DataflashStream("IMU", t_imu + boot, {"I": 0, "AccX": f[:, 0], "AccY": f[:, 1], "AccZ": f[:, 2]}),
        DataflashStream("RCOU", t_rc + boot, {"C1": 1500, "C2": 1500, "C3": c3, "C4": 1500})])
    side = writers.write_sidecar(vicon, {"kind": "takeoff", "companions": [ap.name], "clock_marker": imu_marker,
                                         "notes": f"synthetic takeoff with its autopilot log (seed {seed})"})
    return {"vicon": vicon, "log": ap, "sidecar": side, "clock_offset_s": -boot, "t_command_s": t_cmd,
            "imu_period_s": 1.0 / imu_rate_hz, "imu_marker": imu_marker, "seed": seed}
