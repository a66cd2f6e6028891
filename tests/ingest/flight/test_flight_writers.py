"""The flight-log writers, read back by the reference libraries (pymavlink, pyulog, mcap) and by ours."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.ingest import read
from suwave_analysis.synth.flight_writers import DataflashStream, ulog_stream, write_dataflash, write_tlog, write_ulog
from suwave_analysis.synth.writers_mcap import write_mcap_ros2


def test_dataflash_writer_reads_with_pymavlink_and_ours(tmp_path):
    from pymavlink import mavutil

    t = np.arange(0.0, 1.0, 1 / 400)
    acc = np.sin(7 * t) - 9.8
    path = write_dataflash(tmp_path / "a.bin", [
        DataflashStream("IMU", t, {"I": 0, "AccX": acc, "AccY": 0.25, "AccZ": -0.5}),
        DataflashStream("XKF1", t[::16], {"C": 0, "Roll": 12.34, "VD": t[::16]}),
        DataflashStream("RCOU", t[::8], {"C3": np.where(t[::8] > 0.5, 1900, 1100)})], params={"LOG_BITMASK": 7.0})
    log = mavutil.mavlink_connection(str(path))
    counts: dict[str, int] = {}
    imu = []
    while (m := log.recv_match()) is not None:
        counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
        if m.get_type() == "IMU":
            imu.append((m.TimeUS, m.AccX))
        if m.get_type() == "XKF1" and counts["XKF1"] == 2:
            assert m.Roll == pytest.approx(12.34) and m.VD == pytest.approx(t[16], abs=1e-6)
    assert counts["IMU"] == 400 and counts["XKF1"] == 25 and counts["RCOU"] == 50 and counts["PARM"] == 1
    assert {"FMT", "FMTU", "UNIT", "MULT"} <= set(counts)
    us, ax = np.array(imu).T
    assert np.array_equal(us, np.round(t * 1e6)) and np.allclose(ax, acc.astype(np.float32))
    rec = read(path)
    assert rec.tables["XKF1[0]"].units["Roll"] == "rad"  # FMTU/MULT: centi-degrees -> deg -> rad
    assert float(rec.tables["XKF1[0]"].columns["Roll"][0]) == pytest.approx(np.radians(12.34))
    assert rec.tables["RCOU"].units["C3"] == "s" and float(rec.tables["RCOU"].columns["C3"][-1]) == pytest.approx(1.9e-3)


def test_tlog_writer_reads_with_pymavlink(tmp_path):
    from pymavlink import mavutil

    msgs = [(0.01 * i, "SCALED_IMU", {"time_boot_ms": 10 * i, "xacc": i, "yacc": -i, "zacc": -1000}) for i in range(50)]
    msgs += [(0.5, "NAMED_VALUE_FLOAT", {"time_boot_ms": 500, "name": b"thrust", "value": 3.5})]
    path = write_tlog(tmp_path / "a.tlog", msgs, start_s=1.7e9)
    log = mavutil.mavlink_connection(str(path))
    got = []
    while (m := log.recv_match()) is not None:
        got.append((m.get_type(), m._timestamp, m.to_dict()))
    assert [g[0] for g in got].count("SCALED_IMU") == 50
    nvf = [g for g in got if g[0] == "NAMED_VALUE_FLOAT"][0]
    assert nvf[2]["name"] == "thrust" and nvf[2]["value"] == pytest.approx(3.5) and nvf[1] == pytest.approx(1.7e9 + 0.5)
    rec = read(path)
    assert np.allclose(rec.tables["SCALED_IMU"].columns["zacc"], -9.80665)


def test_ulog_writer_reads_with_pyulog(tmp_path):
    from pyulog import ULog

    t = np.arange(0.0, 2.0, 0.004)
    acc = np.stack([np.cos(t), np.zeros_like(t), np.full_like(t, -9.81)], 1).astype(np.float32)
    path = write_ulog(tmp_path / "a.ulg", [
        ulog_stream("sensor_combined", [("float", "gyro_rad", 3), ("float", "accelerometer_m_s2", 3)], t,
                    {"accelerometer_m_s2": acc}),
        ulog_stream("vehicle_local_position", [("float", "vx", 0), ("float", "vz", 0)], t[::10], {"vz": t[::10]})])
    ul = ULog(str(path))
    sc = ul.get_dataset("sensor_combined").data
    assert sc["timestamp"].size == t.size and np.allclose(sc["accelerometer_m_s2[0]"], acc[:, 0])
    lp = ul.get_dataset("vehicle_local_position").data
    assert np.allclose(lp["vz"], t[::10].astype(np.float32))
    rec = read(path)
    assert "accel" in rec.tables or "sensor_combined" in rec.tables


def test_mcap_writer_imu_odometry_wrench_read_with_mcap(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    t = np.arange(0.0, 0.5, 0.01)
    n = t.size
    path = write_mcap_ros2(tmp_path / "a.mcap", {}, imu=("/imu", t, np.tile([0, 0, 0, 1.0], (n, 1)), np.zeros((n, 3)),
                                                         np.tile([0.1, 0.2, 9.8], (n, 1))),
                           odometry=("/odom", t, np.tile([1.0, 0, 0], (n, 1))),
                           wrench=("/stand/wrench", t, np.stack([np.zeros(n), np.zeros(n), t], 1)))
    with open(path, "rb") as fh:
        seen: dict[str, int] = {}
        for _, channel, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == "/stand/wrench" and seen[channel.topic] == 3:
                assert msg.wrench.force.z == pytest.approx(t[2])
            if channel.topic == "/odom" and seen[channel.topic] == 1:
                assert msg.twist.twist.linear.x == 1.0 and msg.child_frame_id == "base_link"
    assert seen == {"/imu": n, "/odom": n, "/stand/wrench": n}
    rec = read(path)
    assert rec.tables["/stand/wrench"].meta["schema"] == "geometry_msgs/msg/WrenchStamped"


def test_barometer_and_throttle_streams_read_with_the_reference_libraries(tmp_path):
    """BARO (DataFlash), FluidPressure and Float64 (MCAP): what the log-state entry speed and the takeoff
    segment read, checked by pymavlink and mcap; the altitude table is the same height either way."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from pymavlink import mavutil

    from suwave_analysis.ingest.channels import map_channels, pressure_altitude

    t = np.arange(0.0, 2.0, 0.05)
    h = 3.0 - 1.5 * t
    df = write_dataflash(tmp_path / "b.bin", [DataflashStream("BARO", t, {"I": 0, "Alt": h, "Press": 1e5, "Health": 1})])
    log = mavutil.mavlink_connection(str(df))
    alts = []
    while (m := log.recv_match(type="BARO")) is not None:
        alts.append(m.Alt)
    assert np.allclose(alts, h.astype(np.float32))
    p = 101325.0 * (1.0 - (h + 35.0) / 44330.8) ** (1.0 / 0.190263)
    assert np.allclose(pressure_altitude(p), h + 35.0)
    mc = write_mcap_ros2(tmp_path / "b.mcap", {}, pressure=("/baro", t, p), scalars={"/throttle": (t, t > 1.0)})
    with open(mc, "rb") as fh:
        got = {}
        for _, ch, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            got.setdefault(ch.topic, []).append(getattr(msg, "fluid_pressure", getattr(msg, "data", None)))
    assert np.allclose(got["/baro"], p) and got["/throttle"] == [float(x > 1.0) for x in t]
    for path, src in ((df, "BARO[0].Alt"), (mc, "/baro.fluid_pressure")):
        rec = map_channels(read(path))
        assert rec.meta["channel_sources"]["altitude/alt"]["source"] == src
        alt = np.asarray(rec.tables["altitude"].columns["alt"])
        assert np.allclose(alt - alt[0], h - h[0], atol=1e-3)
