"""Every real flight log is segmented or refused with a reason (none of them holds dives or a thrust stand)."""

from __future__ import annotations

import pytest

from suwave_analysis.errors import InputError
from suwave_analysis.ingest.campaign import is_flight_log, iter_data_files, segment_trials


def test_real_flight_logs_are_segmented_or_refused_with_a_reason(real_logs):
    logs = [f for f in iter_data_files([real_logs]) if is_flight_log(f)]
    assert len(logs) == 18
    outcome = {}
    for f in logs:
        try:
            outcome[f.name] = [t.name for t in segment_trials(f)]
        except InputError as exc:
            assert "refused: no segment" in str(exc) and str(f) in str(exc)
            outcome[f.name] = str(exc)
    refused = {k: v for k, v in outcome.items() if isinstance(v, str)}
    assert len(refused) == 18  # normal flights and ROS demo bags: no dives, no stand
    assert "no free fall" in refused["jn89b_00000013.BIN"]
    assert "no thrust and no pose" in refused["uavlogviewer_vtol.tlog"]  # throttle steps, nothing to fit them to
    assert "no accelerometer and no throttle" in refused["rosbag2_talker.mcap"]


def test_real_log_channel_sources(real_logs):
    from suwave_analysis.ingest.campaign import read_recording

    rec = read_recording(real_logs / "dataflash_bin" / "jn89b_00000013.BIN", {})
    src = rec.meta["channel_sources"]
    assert src["accel/a_x"]["source"] == "IMU[0].AccX" and src["velocity/v_z"]["source"] == "XKF1[0].VD"
    assert src["throttle/command"]["source"] == "RCOU.C3" and src["esc/speed"]["source"] == "ESC[2].RPM"
    rec = read_recording(real_logs / "ulog" / "pyulog_sample_log_small.ulg", {})
    assert rec.meta["channel_sources"]["accel/a_z"]["source"] == "sensor_combined.accelerometer_m_s2[2]"
    assert rec.tables["accel"].columns["a_z"].mean() == pytest.approx(-9.8, abs=0.5)  # FRD: -g at rest
