"""A Vicon takeoff with its autopilot's DataFlash log (companion) on an unknown clock: compare aligns them.

Without any offset given, the comparison must reach the result it reaches with the true offset declared
(``clock_offset_s`` in the log's sidecar), the estimated offset must be within one capture frame of the truth
and within its reported uncertainty, and the offset must be reported as a typed record (unit s, source).
"""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare import compare
from suwave_analysis.errors import InputError, ParameterError
from suwave_analysis.ingest.campaign import load_trials
from suwave_analysis.kinds.clocks import align_trial
from suwave_analysis.synth.companions import make_takeoff_with_log
from suwave_analysis.synth.writers import write_sidecar

VICON_FRAME_S = 0.01  #: the capture's frame period (100 Hz)


@pytest.mark.parametrize("seed", [1, 2])
def test_companion_offset_unknown_equals_declared(tmp_path, seed):
    truth = make_takeoff_with_log(tmp_path / "auto", seed=seed)
    rep = compare([tmp_path / "auto"], model="takeoff")  # the directory: the log is the capture's companion
    assert [t.name for t in rep.trials] == ["takeoff"] and rep.failures == []
    t = rep.trials[0]
    clk = t.clocks[truth["log"].name]
    err = clk["value"] - truth["clock_offset_s"]
    assert abs(err) < VICON_FRAME_S, clk
    assert clk["unit"] == "s" and 0 < clk["stderr"] and abs(err) < 2.5 * clk["stderr"] + 1e-3
    assert "|p'' + g|" in clk["source"] and "SUWAVE:B1" in clk["source"]
    rec = [p for p in rep.to_dict()["records"]["parameters"] if p["name"] == "clock_offset"]
    assert len(rec) == 1 and rec[0]["unit"] == "s" and rec[0]["stderr"] == clk["stderr"]
    # the same trial with the true offset declared in the log's sidecar
    decl = make_takeoff_with_log(tmp_path / "declared", seed=seed)
    write_sidecar(decl["log"], {"clock_offset_s": truth["clock_offset_s"]})
    rep_d = compare([decl["vicon"]], model="takeoff")
    td = rep_d.trials[0]
    assert td.clocks[decl["log"].name]["stderr"] is None  # declared: no uncertainty known
    tc, tc_d = t.nuisance["t_cmd"]["value"], td.nuisance["t_cmd"]["value"]
    assert abs(tc_d - truth["t_command_s"]) < 1e-6  # the log's throttle step on the declared clock
    assert abs(tc - tc_d) < 1e-3  # fitted within the clock's uncertainty: the comparison refines it
    assert "fitted within" in t.nuisance["t_cmd"]["source"]
    # the fitted command time against the log's throttle step refines the offset: within one IMU sample
    ref = clk["refined"]
    assert abs(ref["value"] - truth["clock_offset_s"]) < truth["imu_period_s"], ref
    assert 0 < ref["stderr"] < truth["imu_period_s"]
    assert any(p["name"] == "clock_offset_refined" for p in rep.to_dict()["records"]["parameters"])
    assert t.weighted_rmse == pytest.approx(td.weighted_rmse, rel=0.15)
    for c in t.channels:
        assert t.channels[c].rmse == pytest.approx(td.channels[c].rmse, rel=0.2, abs=1e-3)


def test_companion_without_a_shared_signal_is_refused(tmp_path):
    truth = make_takeoff_with_log(tmp_path, seed=4)
    write_sidecar(truth["vicon"], {"kind": "takeoff", "companions": ["takeoff.csv"]})  # itself: no accelerometer
    trial = load_trials([truth["vicon"]])[0]
    with pytest.raises(ParameterError, match="no shared signal"):
        align_trial(trial)
    write_sidecar(truth["vicon"], {"kind": "takeoff", "companions": ["missing.bin"]})
    with pytest.raises(InputError, match="companion not found"):
        align_trial(load_trials([truth["vicon"]])[0])


def test_drop_logger_with_the_autopilot_log_gets_its_entry_speed(tmp_path):
    """A 512 Hz drop logger and the autopilot's DataFlash log of the same dive: accelerometer against
    accelerometer gives the offset, the log's EKF velocity the entry speed."""
    from suwave_analysis.ingest.campaign import read_recording
    from suwave_analysis.synth.flight import make_dive_log
    from suwave_analysis.synth.writers import write_accel_csv

    truth = make_dive_log(tmp_path / "ap.bin", "dataflash", 1, seed=5)
    dive = truth["dives"][0]
    acc = read_recording(tmp_path / "ap.bin", {}).tables["accel"]
    t0 = dive["t_release_s"] - 1.5 + 0.37e-3  # the logger's clock starts here (log clock), off the IMU grid
    rng = np.random.default_rng(3)
    t_file = np.arange(0.0, 2.8, 1.0 / 512.0)
    a = np.stack([np.interp(t_file + t0, acc.t_s, -np.asarray(acc.columns[c])) for c in ("a_x", "a_y", "a_z")], 1)
    write_accel_csv(tmp_path / "drop.csv", t_file, a + rng.normal(0.0, 0.1, a.shape), sample_rate_hz=512.0)
    write_sidecar(tmp_path / "drop.csv", {"kind": "impact", "companions": ["ap.bin"]})
    (trial,) = load_trials([tmp_path])  # the log is the drop's companion, not a trial of its own
    aligned = align_trial(trial)
    (off,) = aligned.clocks
    assert abs(off.offset_s - (-t0)) < 1.0 / truth["rate_hz"], off
    assert "both accelerometers" in off.method and abs(off.offset_s + t0) < off.stderr_s  # conservative
    from suwave_analysis.ingest.segments import find_segments

    # the log's own state at the entry, as its own segment reads it (ingest.segments.entry_speed)
    own = find_segments(read_recording(tmp_path / "ap.bin", {}), "ap")[0].info["entry_speed_mps"]
    assert aligned.config["impact_velocity_mps"] == pytest.approx(own, rel=0.01)
    assert aligned.config["impact_velocity_mps"] == pytest.approx(dive["v_impact_mps"], rel=0.08)
    assert aligned.sources["impact_velocity_mps"].startswith("companion ap.bin, clock offset")


def test_a_boot_clock_log_beside_a_tlog_is_aligned_by_system_time(tmp_path):
    """A stand streaming over MAVLink (tlog with SYSTEM_TIME) and the autopilot's DataFlash log (boot clock):
    the tlog's own boot times give the offset, no correlation needed."""
    from suwave_analysis.ingest.campaign import read_recording
    from suwave_analysis.kinds.clocks import companion_offset
    from suwave_analysis.signals.clock import boot_to_log_offset
    from suwave_analysis.synth.flight import make_thrust_log
    from suwave_analysis.synth.flight_writers import DataflashStream, write_dataflash

    truth = make_thrust_log(tmp_path / "stand.tlog", 2, seed=1)
    t_rc = np.arange(0.0, 10.0, 0.02)
    c3 = np.where(np.any([(t_rc >= s) & (t_rc < s + 2.0) for s in truth["t_steps_s"]], axis=0), 2000.0, 1000.0)
    write_dataflash(tmp_path / "ap.bin", [DataflashStream("RCOU", t_rc, {"C1": 1500, "C3": c3})])
    stand = read_recording(tmp_path / "stand.tlog", {})
    ap = read_recording(tmp_path / "ap.bin", {})
    off = companion_offset(stand, {}, ap, ("ap.bin", "stand"))
    boot = boot_to_log_offset(stand)
    assert off.offset_s == boot.offset_s and off.stderr_s == boot.stderr_s and "SYSTEM_TIME" in off.method
    back = companion_offset(ap, {}, stand, ("stand.tlog", "ap"))  # the other way round
    assert back.offset_s == -boot.offset_s


def test_a_stand_and_the_autopilot_throttle_align_with_the_motor_delay(tmp_path):
    """Throttle against thrust: the offset found includes the motor's response (and says so)."""
    from suwave_analysis.ingest.campaign import read_recording
    from suwave_analysis.kinds.clocks import companion_offset
    from suwave_analysis.synth.flight_writers import DataflashStream, write_dataflash
    from suwave_analysis.synth.writers import write_thrust_plain

    t = np.arange(0.0, 16.0, 0.002)
    cmd = ((t % 4.0) > 2.0).astype(float)
    resp = np.zeros_like(t)
    for k in range(1, t.size):  # first-order motor, 50 ms dead time, 0.1 s time constant
        resp[k] = resp[k - 1] + (np.interp(t[k] - 0.05, t, cmd) - resp[k - 1]) * 0.002 / 0.1
    write_thrust_plain(tmp_path / "stand.csv", t, np.zeros_like(t), 8.0 * resp)  # no command column in use
    boot = 321.5  # the autopilot's clock at the stand's first sample
    t_rc = np.arange(0.0, 16.0, 0.02)
    write_dataflash(tmp_path / "ap.bin", [DataflashStream("RCOU", t_rc + boot,
                                                          {"C1": 1500, "C3": 1000 + 1000 * ((t_rc % 4.0) > 2.0)})])
    off = companion_offset(read_recording(tmp_path / "stand.csv", {"kind": "thrust"}), {},
                           read_recording(tmp_path / "ap.bin", {}), ("ap.bin", "stand"))
    assert -boot + 0.05 < off.offset_s < -boot + 0.2 and "response delay" in off.method
