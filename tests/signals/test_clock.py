"""Clock alignment: a Vicon takeoff and an autopilot log of the same trial, unknown offsets, within one sample."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.errors import ParameterError
from suwave_analysis.ingest import read
from suwave_analysis.ingest.campaign import read_recording
from suwave_analysis.signals.clock import (align_imu_to_positions, align_throttle_to_thrust, clock_offset,
                                           system_time_offset)
from suwave_analysis.synth.flight_writers import DataflashStream, write_dataflash
from suwave_analysis.synth.writers import write_vicon_nexus


def _trajectory(t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A takeoff: rest, a climb out of the water with lateral manoeuvres, hover (Z up) [m]."""
    p = np.zeros((t.size, 3))
    for _ in range(12):  # smooth bumps of acceleration
        c, w = rng.uniform(2.0, 13.0), rng.uniform(0.15, 0.5)
        amp = rng.normal(0.0, 0.15, 3)
        p += amp[None, :] * np.exp(-((t[:, None] - c) / w) ** 2)
    p[:, 2] += 1.5 / (1 + np.exp(-(t - 5.0) / 0.25))
    return p


def _specific_force(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    acc = np.gradient(np.gradient(p, t, axis=0), t, axis=0)
    acc[:, 2] += 9.81
    return acc


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_vicon_and_autopilot_log_align_within_one_sample(tmp_path, seed):
    rng = np.random.default_rng(seed)
    true_offset = float(rng.uniform(-400.0, 400.0))  # t_vicon = t_autopilot + offset
    t_fine = np.arange(0.0, 15.0, 1e-4)
    p_fine = _trajectory(t_fine, rng)
    f_fine = _specific_force(t_fine, p_fine)
    vicon_rate, imu_rate = 100.0, 400.0
    tv = np.arange(0.0, 15.0, 1 / vicon_rate)
    pv = np.stack([np.interp(tv, t_fine, p_fine[:, i]) for i in range(3)], 1) + rng.normal(0, 0.5e-3, (tv.size, 3))
    write_vicon_nexus(tmp_path / "takeoff.csv", vicon_rate, {"SUWAVE:B1": pv})
    # the autopilot boots before the capture starts; its IMU is rotated with respect to the lab
    t_boot = np.arange(0.0, 15.0 - 0.5, 1 / imu_rate) + 0.5 - true_offset  # autopilot clock
    tf = t_boot + true_offset
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    acc = np.stack([np.interp(tf, t_fine, f_fine[:, i]) for i in range(3)], 1) @ rot.T
    acc += rng.normal(0.0, 0.02 * 9.80665, acc.shape)
    write_dataflash(tmp_path / "ap.bin", [DataflashStream("IMU", t_boot - t_boot[0] + 30.0,
                                                          {"I": 0, "AccX": acc[:, 0], "AccY": acc[:, 1],
                                                           "AccZ": acc[:, 2]})])
    shift = 30.0 - t_boot[0]  # the log's TimeUS starts at 30 s: the autopilot clock is log time - shift
    vic = read(tmp_path / "takeoff.csv")
    ap = read_recording(tmp_path / "ap.bin", {})
    traj = vic.tables["trajectories"]
    p = np.stack([traj.columns[f"SUWAVE:B1.{c}"] for c in "xyz"], 1)
    accel = ap.tables["accel"]
    a = np.stack([accel.columns[c] for c in ("a_x", "a_y", "a_z")], 1)
    off = align_imu_to_positions(traj.t_s, p, accel.t_s, a)
    expected = true_offset - shift  # t_vicon = t_log + expected
    assert abs(off.offset_s - expected) < 1.0 / imu_rate, off
    assert 0 < off.stderr_s < 1.0 / imu_rate
    assert abs(off.offset_s - expected) < 4 * off.stderr_s + 2e-4
    assert off.correlation > 0.9


def test_throttle_against_thrust_and_system_time():
    t = np.arange(0.0, 20.0, 0.005)
    cmd = ((t % 4.0) > 2.0).astype(float)
    resp = np.zeros_like(t)
    for k in range(1, t.size):  # first-order motor with a 50 ms delay
        drive = np.interp(t[k] - 0.05, t, cmd)
        resp[k] = resp[k - 1] + (drive - resp[k - 1]) * 0.005 / 0.1
    off = align_throttle_to_thrust(t + 1000.0, 8.0 * resp, t, cmd)
    assert 1000.0 + 0.05 < off.offset_s < 1000.0 + 0.2 and "response delay" in off.method
    tb = np.arange(0.0, 60.0, 1.0)
    st = system_time_offset(tb, tb + 1.7e9 + np.round(np.random.default_rng(0).uniform(0, 1e-3, tb.size), 6))
    assert st.offset_s == pytest.approx(1.7e9, abs=1e-3) and st.stderr_s < 1e-3
    with pytest.raises(ParameterError, match="no SYSTEM_TIME pair"):
        system_time_offset(tb, np.zeros_like(tb))
    with pytest.raises(ParameterError, match="at least 10"):
        clock_offset(t[:5], cmd[:5], t[:5], cmd[:5])


def test_boot_clock_on_a_real_tlog(real_logs):
    from suwave_analysis.signals.clock import boot_to_log_offset

    rec = read(real_logs / "tlog" / "ardusub_small.tlog")
    off = boot_to_log_offset(rec)
    st = rec.tables["SYSTEM_TIME"]
    d = np.asarray(st.t_s) - np.asarray(st.columns["time_boot_ms"])
    # the first messages arrive late (the link starts buffered, 1.15 s); after that the delay is 0-25 ms
    assert np.all(d >= off.offset_s - 1e-9) and np.median(d) - off.offset_s < 0.02
    assert off.offset_s == pytest.approx(1683219851.592, abs=2e-3)
    assert 0 < off.stderr_s < 0.02 and "TIMESYNC (27)" in off.method
