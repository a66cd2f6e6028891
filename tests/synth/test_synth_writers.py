"""Writers: byte layout against the real exports, number formatting, TOML and MCAP round trips."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from suwave_analysis.synth import writers, writers_mcap
from realdata import real_log


def _markers(n: int = 5) -> dict[str, np.ndarray]:
    t = np.arange(n) / 100.0
    a = np.column_stack([0.1 + t, -0.02 * t, 0.5 + t ** 2])
    b = a + 0.05
    b[1, :] = np.nan  # a gap
    return {"SUWAVE:W1": a, "SUWAVE:B1": b}


def test_nexus_layout(tmp_path):
    path = writers.write_vicon_nexus(tmp_path / "t.csv", 100.0, _markers())
    raw = path.read_bytes()
    assert raw.endswith(b"\r\n") and b"\n" not in raw.replace(b"\r\n", b"")
    rows = raw.decode("ascii").split("\r\n")[:-1]
    width = 2 + 3 * 2
    assert rows[0] == "Trajectories" + "," * (width - 1)
    assert rows[1] == "100" + "," * (width - 1)
    assert rows[2] == ",,SUWAVE:W1,,,SUWAVE:B1,,"
    assert rows[3] == "Frame,Sub Frame,X,Y,Z,X,Y,Z"
    assert rows[4] == ",,mm,mm,mm,mm,mm,mm"
    assert all(len(r.split(",")) == width for r in rows)
    assert rows[5].startswith("1,0,100,-0,500,150,50,550") or rows[5].startswith("1,0,100,0,500,150,50,550")
    assert rows[6].split(",")[5:8] == ["", "", ""]  # the gap: empty cells
    assert rows[6].split(",")[2] == "110"
    assert len(rows) == 5 + 5


def test_nexus_header_matches_real_export(tmp_path):
    real = real_log("vicon_nexus", "pyomeca_markers.csv").read_bytes().split(b"\r\n")
    names = real[2].decode().split(",")[2::3]
    mk = {n: np.zeros((3, 3)) for n in names}
    ours = writers.write_vicon_nexus(tmp_path / "t.csv", 100, mk).read_bytes().split(b"\r\n")
    assert ours[:5] == real[:5]  # the five header rows, byte for byte


def test_nexus_devices_section(tmp_path):
    sub = 10
    mk = _markers(4)
    dev = {"Trigger": {"Voltage": ("V", np.linspace(0, 1e-5, 4 * sub))}}
    rows = writers.write_vicon_nexus(tmp_path / "d.csv", 100, mk, devices=dev, device_rate_hz=1000
                                     ).read_bytes().decode("ascii").split("\r\n")
    assert rows[0] == "Devices,,"  # padded to the section's width (2 + 1 channel)
    assert rows[1] == "1000,,"
    assert rows[3] == "Frame,Sub Frame,Voltage"
    assert rows[5] == "1,0,0" and rows[6].startswith("1,1,2.5641E-07")
    blank = rows.index("")
    assert blank == 5 + 4 * sub and rows[blank + 1].startswith("Trajectories")
    with pytest.raises(ValueError):
        writers.write_vicon_nexus(tmp_path / "e.csv", 100, mk, devices=dev, device_rate_hz=1050)


def test_nexus_rejects_bad_shapes(tmp_path):
    with pytest.raises(ValueError):
        writers.write_vicon_nexus(tmp_path / "x.csv", 100, {"S:M": np.zeros((3, 2))})
    with pytest.raises(ValueError):
        writers.write_vicon_nexus(tmp_path / "x.csv", 100, {})


@pytest.mark.parametrize("x, js", [
    (0.0, "0"), (1.0, "1"), (-2.0, "-2"), (1000.5, "1000.5"), (0.1, "0.1"), (1e-6, "0.000001"),
    (1.5e-7, "1.5e-7"), (123456789012345680000.0, "123456789012345680000"), (1e21, "1e+21"),
    (0.0002949143088962883, "0.0002949143088962883"), (-0.00003113364513870329, "-0.00003113364513870329"),
    (float("nan"), "NaN"),
])
def test_js_number(x, js):
    assert writers.js_number(x) == js


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_js_number_round_trips(x):
    assert float(writers.js_number(x)) == x


def test_rcbenchmark_header_matches_real_export(tmp_path):
    real = real_log("thrust_stand", "rcb1580_StepsTest20230615_2023-06-15_174003.csv").read_bytes()
    head = real.split(b"\n")[0]
    t = np.array([0.0, 0.02, 0.04])
    ours = writers.write_thrust_rcbenchmark(tmp_path / "r.csv", t, np.array([1000, 1000, 2000.0]),
                                            np.array([0.0, 0.1, 5.0])).read_bytes()
    assert ours.split(b"\n")[0] == head  # BOM, 21 names, trailing comma
    rows = ours.decode("utf-8-sig").split("\n")
    assert rows[-1] == "" and all(r.endswith(",") for r in rows[:-1])
    cells = rows[3].split(",")
    assert len(cells) == 22 and cells[1] == "2000" and cells[2:5] == ["", "", ""]
    assert math.isclose(float(cells[9]), 5.0 / 9.80665e-3, rel_tol=1e-15)  # gf
    n_real = real.split(b"\n")[1].decode().count(",")
    assert rows[1].count(",") == n_real


def test_rcbenchmark_units(tmp_path):
    for unit, div in (("N", 1.0), ("kgf", 9.80665), ("gf", 9.80665e-3)):
        p = writers.write_thrust_rcbenchmark(tmp_path / f"{unit}.csv", np.array([0.0]), np.array([1500.0]),
                                             np.array([2.0]), thrust_unit=unit)
        lines = p.read_text("utf-8-sig").split("\n")
        assert f"Thrust ({unit})" in lines[0]
        assert math.isclose(float(lines[1].split(",")[9]), 2.0 / div, rel_tol=1e-15)
    with pytest.raises(ValueError):
        writers.write_thrust_rcbenchmark(tmp_path / "x.csv", np.zeros(1), np.zeros(1), np.zeros(1), thrust_unit="lb")


def test_plain_thrust_and_accel(tmp_path):
    t = np.arange(4) / 1000.0
    p = writers.write_thrust_plain(tmp_path / "p.csv", t, np.array([0, 0, 1, 1.0]), np.array([-1e-7, 0.1, 2.0, 8.5]))
    text = p.read_text("ascii")
    assert text.startswith("t_s,command,thrust_N\n0.000000,0.0000,0.00000\n")  # no "-0.00000"
    data = np.loadtxt(p, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 2], [0, 0.1, 2.0, 8.5], atol=1e-5)

    a = np.column_stack([np.zeros(4), np.full(4, 9.80665), np.array([1, 2, 3, 4.0])])
    p = writers.write_accel_csv(tmp_path / "a.csv", t, a, sample_rate_hz=512, metadata={"device": "x"})
    lines = p.read_text("ascii").split("\n")
    assert lines[1] == "# sample_rate_hz: 512" and lines[2] == "# device: x"
    assert lines[3] == "t_s,a_x [g],a_y [g],a_z [g]"
    back = np.loadtxt(p, delimiter=",", comments="#", skiprows=4)
    np.testing.assert_allclose(back[:, 1:] * 9.80665, a, atol=1e-5 * 9.80665)


_keys = st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), min_size=1, max_size=8)
_scalars = st.one_of(st.booleans(), st.integers(-2**62, 2**62), st.floats(allow_nan=False),
                     st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12))
_docs = st.recursive(st.dictionaries(_keys, _scalars, max_size=4),
                     lambda inner: st.dictionaries(_keys, st.one_of(_scalars, inner), max_size=4), max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(_docs)
def test_toml_round_trip(doc):
    assert tomllib.loads(writers.toml_dumps(doc)) == doc


def test_sidecar_and_campaign(tmp_path):
    side = writers.write_sidecar(tmp_path / "drop_01.csv", {
        "kind": "impact", "impact_velocity_mps": 4.0,
        "hidden_effect": {"name": "added_mass", "params": {"added_mass.mu_a": 0.3}}})
    assert side.name == "drop_01.toml"
    doc = tomllib.loads(side.read_text())
    assert doc["hidden_effect"]["params"] == {"added_mass.mu_a": 0.3}
    camp = writers.write_campaign_toml(tmp_path, {"name": "c", "water_level_mm": 0.0})
    assert tomllib.loads(camp.read_text()) == {"name": "c", "water_level_mm": 0.0}


def test_mcap_round_trip(tmp_path):
    from mcap_ros2.reader import read_ros2_messages

    t = np.arange(5) / 100.0
    pos = np.column_stack([t, np.zeros(5), 0.1 + t])
    quat = np.tile([0.0, -0.0998, 0.0, 0.995], (5, 1))
    imu = ("/imu", t[::2], np.tile([0, 0, 0, 1.0], (3, 1)), np.zeros((3, 3)), np.tile([0, 0, 9.81], (3, 1)))
    p = writers_mcap.write_mcap_ros2(tmp_path / "r.mcap", {"/vicon/wing": (t, pos, quat)}, imu)
    msgs = list(read_ros2_messages(str(p)))
    assert [m.channel.topic for m in msgs].count("/vicon/wing") == 5
    assert [m.channel.topic for m in msgs].count("/imu") == 3
    assert all(a.log_time_ns <= b.log_time_ns for a, b in zip(msgs, msgs[1:]))
    last = [m for m in msgs if m.channel.topic == "/vicon/wing"][-1].ros_msg
    assert last.pose.position.x == pytest.approx(0.04) and last.pose.orientation.w == pytest.approx(0.995)
    assert last.header.stamp.nanosec == 40_000_000
