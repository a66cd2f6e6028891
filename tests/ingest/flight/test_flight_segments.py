"""Channel mapping and segmentation of flight logs: defaults, declarations, selectors, refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from suwave_analysis.cli import main
from suwave_analysis.errors import InputError, SchemaError
from suwave_analysis.ingest.campaign import load_trials, read_recording, segment_trials
from suwave_analysis.ingest.segments import find_dives, find_up_steps, parse_selector
from suwave_analysis.kinds.impact import drop_entry_speed
from suwave_analysis.synth.flight import make_dive_log
from suwave_analysis.synth.flight_writers import DataflashStream, write_dataflash
from suwave_analysis.synth.writers import write_toml


@pytest.fixture(scope="module")
def dive_logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("dives")
    out = {}
    for fmt, name in [("dataflash", "d.bin"), ("mcap", "m.mcap"), ("tlog", "t.tlog"), ("ulog", "u.ulg"),
                      ("dataflash_isbd", "isbd.bin")]:
        out[fmt] = make_dive_log(d / name, fmt, n_dives=3, seed=5, velocities=[2.5, 5.0, 8.0])
    return out


@pytest.mark.parametrize("fmt", ["dataflash", "mcap", "tlog", "ulog", "dataflash_isbd"])
def test_every_format_gives_its_dives_with_entry_speed_from_the_log(dive_logs, fmt):
    truth = dive_logs[fmt]
    trials = load_trials(truth["path"])
    assert [t.name.split("#")[1] for t in trials] == ["impact1", "impact2", "impact3"]
    rec = read_recording(__import__("pathlib").Path(truth["path"]), {})
    t_first = float(rec.tables["accel"].t_s[0])
    first_truth = 0.0 if fmt not in ("dataflash", "dataflash_isbd") else 0.8
    for tr, dv in zip(trials, truth["dives"]):
        seg = tr.segment
        off = t_first - first_truth if fmt in ("mcap", "tlog") else 0.0
        entry = dv["t_entry_s"] + (0.8 if fmt.startswith("dataflash") else 0.0) + off
        assert seg.t0_s < entry < seg.t1_s
        assert tr.kind == "impact" and tr.get("decel_axis") == "-x"
        assert tr.get("impact_velocity_mps") is None  # the log's state is the kind's step 5, not a sidecar key
        assert tr.segment.info["entry_speed_mps"] == pytest.approx(dv["v_impact_mps"], rel=0.06)
        speed = drop_entry_speed(tr)
        assert speed.source == "ekf" and speed.label.startswith("log state")
        assert speed.v0_mps == pytest.approx(dv["v_impact_mps"], rel=0.06)
        assert tr.recording.tables["accel"].meta["sensor"] == "accel"
        assert tr.recording.tables["accel"].t_s[0] >= seg.t0_s


def test_isbd_batch_sampler_is_preferred_for_its_rate(dive_logs):
    from pathlib import Path

    rec = read_recording(Path(dive_logs["dataflash_isbd"]["path"]), {})
    assert rec.meta["channel_sources"]["accel/a_x"]["source"].startswith("ISBD")
    assert rec.tables["accel"].meta["rate_hz"] == pytest.approx(1000.0, rel=1e-3)


def test_declared_channels_with_sign_and_axis_map(tmp_path):
    t = np.arange(0.0, 2.0, 0.01)
    path = write_dataflash(tmp_path / "x.bin", [
        DataflashStream("IMU", t, {"I": 0, "AccX": 1.0, "AccY": 2.0, "AccZ": -9.0}),
        DataflashStream("ESC", t, {"Instance": 0, "RPM": 600.0})])
    write_toml(path.with_suffix(".toml"), {"channels": {"accel_x": "-IMU[0].AccZ", "accel_y": "IMU[0].AccY",
                                                        "accel_z": {"source": "IMU[0].AccX", "scale": 2.0},
                                                        "accel_axes": "y,-x,z"}})
    from suwave_analysis.ingest.campaign import resolve_config

    res = resolve_config(path, require_kind=False)
    rec = read_recording(path, res.config, sources=res.sources)
    acc = rec.tables["accel"]
    # declared: (x, y, z) = (9, 2, 2); axis map y,-x,z -> (2, -9, 2)
    assert np.allclose([acc.columns[c][0] for c in ("a_x", "a_y", "a_z")], [2.0, -9.0, 2.0])
    src = rec.meta["channel_sources"]
    assert src["accel/a_x"]["source"] == "IMU[0].AccY" and src["accel/a_y"]["source"] == "IMU[0].AccZ"
    assert "sidecar:" in src["accel/a_x"]["how"]
    assert rec.tables["esc"].units["speed"] == "rad/s"
    with pytest.raises(SchemaError, match="accel_y, accel_z"):
        write_toml(path.with_suffix(".toml"), {"channels": {"accel_x": "IMU[0].AccX"}})
        res = resolve_config(path, require_kind=False)
        read_recording(path, res.config, sources=res.sources)
    write_toml(path.with_suffix(".toml"), {"channels": {"thrust": "IMU[0].Nope"}})
    with pytest.raises(SchemaError, match="no such TABLE.COLUMN"):
        res = resolve_config(path, require_kind=False)
        read_recording(path, res.config, sources=res.sources)
    write_toml(path.with_suffix(".toml"), {"channels": {"acel_x": "IMU[0].AccX"}})
    with pytest.raises(SchemaError, match="unknown channel"):
        resolve_config(path, require_kind=False)


def test_a_log_without_events_is_refused_with_a_reason(tmp_path):
    t = np.arange(0.0, 3.0, 0.01)
    path = write_dataflash(tmp_path / "quiet.bin", [DataflashStream("IMU", t, {"I": 0, "AccZ": -9.8})])
    with pytest.raises(InputError, match="refused: no segment.*no free fall"):
        segment_trials(path)
    path2 = write_dataflash(tmp_path / "none.bin", [DataflashStream("MODE", [0.1], {"Mode": 1, "ModeNum": 1})])
    with pytest.raises(InputError, match="no accelerometer and no throttle"):
        segment_trials(path2)


def test_detectors_on_arrays():
    t = np.arange(0.0, 4.0, 0.002)
    mag = np.full(t.size, 9.81)
    mag[(t > 1.0) & (t < 1.3)] = 0.1
    mag[(t > 2.0) & (t < 2.05)] = 0.1  # too short: not a dive
    mag[(t >= 1.3) & (t < 1.4)] = 30.0
    dives = find_dives(t, mag)
    assert len(dives) == 1 and dives[0][0] == pytest.approx(1.0, abs=0.003)
    assert 1.297 <= dives[0][1] <= 1.301
    cmd = np.where((t > 1) & (t < 2), 1.0, 0.0) + np.where(t > 3, 0.5, 0.0)
    assert [round(s[0], 3) for s in find_up_steps(t, cmd)] == [1.002, 3.002]


def test_selectors():
    assert parse_selector("impact2,thrust1-3,all") == [("impact", 2, 2), ("thrust", 1, 3), (None, None, None)]
    with pytest.raises(SchemaError, match="segment selector"):
        parse_selector("dive2")


def test_cli_ingest_segments_json_and_log_selector(dive_logs, tmp_path, capsys):
    path = dive_logs["dataflash"]["path"]
    out = tmp_path / "i.json"
    assert main(["ingest", path, "--segments", "--json", str(out)]) == 0
    rec = json.loads(out.read_text())["files"][0]
    assert [s["name"] for s in rec["segments"]] == ["d#impact1", "d#impact2", "d#impact3"]
    assert rec["analysed"]["accel/a_x"]["source"] == "IMU[0].AccX"
    assert "log state" in rec["segments"][0]["entry_speed_source"]
    assert main(["ingest", path + "#impact2", "--json", str(out)]) == 0
    assert [s["name"] for s in json.loads(out.read_text())["files"][0]["segments"]] == ["d#impact2"]
    capsys.readouterr()
    assert main(["ingest", path, "--segment", "impact1,impact3"]) == 0
    text = capsys.readouterr().out
    assert "d#impact1" in text and "d#impact3" in text and "d#impact2 " not in text
    assert [t.name for t in load_trials([path + "#impact3"])] == ["d#impact3"]


def test_clock_offset_key_moves_the_log_and_its_segments(dive_logs, tmp_path):
    import shutil

    src = dive_logs["dataflash"]["path"]
    path = tmp_path / "shifted.bin"
    shutil.copy(src, path)
    before = [t.segment for t in load_trials(path)]
    write_toml(path.with_suffix(".toml"), {"clock_offset_s": -100.25})
    after = [t.segment for t in load_trials(path)]
    assert [a.t0_s for a in after] == pytest.approx([b.t0_s - 100.25 for b in before])
    assert after[0].info["entry_speed_mps"] == pytest.approx(before[0].info["entry_speed_mps"])


def test_segment_timeline_figure(dive_logs, tmp_path):
    from pathlib import Path

    from suwave_analysis.ingest.segments import find_segments
    from suwave_analysis.report.figures_segments import segment_timeline_figure

    rec = read_recording(Path(dive_logs["dataflash"]["path"]), {})
    segs = find_segments(rec, "d")
    fig = segment_timeline_figure(rec, segs, max_points=500)
    ax = fig.axes[0]
    assert len(ax.patches) == len(segs) == 3
    assert [t.get_text() for t in ax.texts] == ["d#impact1", "d#impact2", "d#impact3"]
    assert len(ax.lines[0].get_xdata()) <= 500
    assert main(["ingest", dive_logs["dataflash"]["path"], "--plot", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "d_segments.png").stat().st_size > 1000


@pytest.mark.parametrize("chunk", [50_000, 300_001])
def test_streamed_segmentation_equals_the_whole_file(dive_logs, chunk):
    from pathlib import Path

    from suwave_analysis.ingest.segments import find_segments
    from suwave_analysis.ingest.segments_stream import stream_segments

    for fmt in ("dataflash", "dataflash_isbd"):
        path = Path(dive_logs[fmt]["path"])
        whole = find_segments(read_recording(path, {}), "d")
        streamed, light = stream_segments(path, "d", chunk_bytes=chunk)
        assert [s.to_dict() for s in streamed] == [s.to_dict() for s in whole]
        full = read_recording(path, {}).tables["accel"]
        for s in streamed:  # the accel kept covers every window, sample for sample
            sel = (full.t_s >= s.t0_s) & (full.t_s <= s.t1_s)
            kept = (light.tables["accel"].t_s >= s.t0_s) & (light.tables["accel"].t_s <= s.t1_s)
            assert np.array_equal(full.columns["a_x"][sel], light.tables["accel"].columns["a_x"][kept])


def test_raw_imu_needs_a_declared_range_and_wrench_gives_thrust(tmp_path):
    from pathlib import Path

    from suwave_analysis.synth.flight_writers import write_tlog
    from suwave_analysis.synth.writers_mcap import write_mcap_ros2

    counts = 2048  # 1 g on a +-16 g sensor
    msgs = [(0.01 * i, "RAW_IMU", {"time_usec": 10_000 * i, "xacc": 0, "yacc": 0, "zacc": -counts}) for i in range(40)]
    path = write_tlog(tmp_path / "raw.tlog", msgs)
    assert "accel" not in read_recording(path, {}).tables  # counts without a range are not an acceleration
    acc = read_recording(path, {"accel_range_g": 16.0}).tables["accel"]
    assert float(acc.columns["a_z"][0]) == pytest.approx(-9.80665, rel=1e-9)
    t = np.arange(0.0, 1.0, 0.01)
    n = t.size
    mc = write_mcap_ros2(tmp_path / "stand.mcap", {}, wrench=("/loadcell", t, np.stack([0.01 * np.ones(n), np.zeros(n),
                                                                                         5.0 * t], 1)))
    rec = read_recording(Path(mc), {})
    assert np.allclose(rec.tables["thrust"].columns["thrust"], 5.0 * t)
    assert rec.meta["channel_sources"]["thrust/thrust"]["source"].endswith("force.z")


def test_takeoff_segments_from_a_throttle_step_or_a_mode_change():
    from suwave_analysis.data import Recording, Table
    from suwave_analysis.ingest.segments import crop, find_segments

    t = np.arange(0.0, 30.0, 0.01)
    pose = Table("/vicon/body/pose", t, {"position.z": np.zeros(t.size)}, {"position.z": "m"},
                 {"schema": "geometry_msgs/msg/PoseStamped"})
    thr = Table("throttle", t, {"command": np.where((t >= 5) & (t < 9), 0.9, 0.0) + np.where(t >= 20, 0.9, 0.0)},
                {"command": "1"})
    rec = Recording(path="log.mcap", format="mcap", tables={"throttle": thr, pose.name: pose}, sha256="0" * 64)
    segs = find_segments(rec, "log")
    assert [(s.name, round(s.t_event_s, 2)) for s in segs] == [("log#takeoff1", 5.0), ("log#takeoff2", 20.0)]
    cut = crop(rec, segs[0].t0_s, segs[0].t1_s, (pose.name,))
    assert set(cut.tables) == {"throttle", pose.name} and cut.tables[pose.name].t_s[0] >= 4.0
    mode = Table("mode", t[::100], {"mode": np.where(t[::100] >= 12, 4.0, 0.0)}, {"mode": "1"})
    rec2 = Recording(path="log.mcap", format="mcap", tables={"mode": mode, pose.name: pose,
                                                              "throttle": Table("throttle", t, {"command": np.zeros(t.size)},
                                                                                {"command": "1"})}, sha256="0" * 64)
    segs2 = find_segments(rec2, "log")
    assert [(s.name, s.t_event_s, s.info["trigger"]) for s in segs2] == [("log#takeoff1", 12.0, "mode change 0 -> 4")]
