"""``suwave plot``: plot definitions, channel addressing, several files, every real log and the sample campaign."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from realdata import REAL_LOGS, ROOT

from suwave_analysis.cli import main
from suwave_analysis.data import Defect, Recording, Table
from suwave_analysis.errors import ChannelNotFoundError, UnknownFormatError
from suwave_analysis.report.quicklook import (PLOTS, plot_specs, quicklook_html, resolve_channel, wanted_tables,
                                              write_quicklook)

SAMPLE = ROOT / "sample_logs"


def _rec(name: str = "fake.BIN") -> Recording:
    t = np.linspace(10.0, 20.0, 500)
    half = 0.5 * math.radians(30.0)  # a 30 deg roll as a quaternion
    q = {"q[0]": np.full(t.size, math.cos(half)), "q[1]": np.full(t.size, math.sin(half)),
         "q[2]": np.zeros(t.size), "q[3]": np.zeros(t.size)}
    tables = {
        "vehicle_attitude": Table("vehicle_attitude", t, q, {k: "1" for k in q}),
        "IMU[0]": Table("IMU[0]", t, {"AccX": np.sin(t), "AccY": np.cos(t), "GyrX": 0.1 * t},
                        {"AccX": "m/s^2", "AccY": "m/s^2", "GyrX": "rad/s"}),
        "RCOU": Table("RCOU", t, {"C1": np.full(t.size, 1.5e-3), "C3": 1e-3 + 1e-4 * np.sin(t)},
                      {"C1": "s", "C3": "s"}),
        "GPS[0]": Table("GPS[0]", t, {"Lat": 45.0 + 1e-5 * t, "Alt": 100.0 + t}, {"Lat": "deg", "Alt": "m"}),
        "MODE": Table("MODE", t[[0, 200]], {"Mode": np.array([0, 13])}, {"Mode": "1"}),
        "a.b/odd.name": Table("a.b/odd.name", t, {"x.y": t}, {"x.y": "m"}),
    }
    return Recording(path=Path(name), format="dataflash", tables=tables, sha256="0" * 64,
                     defects=(Defect("gap", "a 0.5 s gap <b>", channel="IMU[0]", t_start_s=12.0, t_end_s=12.5),))


def test_standard_panels_come_from_the_plot_definitions() -> None:
    spec = plot_specs([_rec()])
    titles = [p["title"] for p in spec["panels"]]
    assert any("Attitude: vehicle_attitude" in t for t in titles)
    assert any("Accelerations: IMU[0]" in t for t in titles) and any("Angular rates: IMU[0]" in t for t in titles)
    att = next(p for p in spec["panels"] if "Attitude" in p["title"])
    roll = next(s for s in att["series"] if s["name"] == "roll")
    assert att["unit"] == "rad" and abs(roll["y"][0] - math.radians(30.0)) < 1e-9
    out = next(p for p in spec["panels"] if "Outputs" in p["title"])
    assert out["unit"] == "µs" and [s["name"] for s in out["series"]] == ["C3"]  # the constant C1 is left out
    gps = [p for p in spec["panels"] if "GPS" in p["title"]]
    assert sorted(p["unit"] for p in gps) == ["deg", "m"]  # one panel per unit
    assert all(s["x"][0] == 0.0 for p in spec["panels"] for s in p["series"])  # time since the file's start
    assert {p.key for p in PLOTS} >= {"attitude", "rates", "accel", "vibration", "battery", "outputs", "position"}


def test_channels_are_found_by_table_and_column_with_dots_and_slashes() -> None:
    rec = _rec()
    assert resolve_channel(rec, "IMU[0].AccX") == ("IMU[0]", "AccX")
    assert resolve_channel(rec, "IMU[0]/AccY") == ("IMU[0]", "AccY")
    assert resolve_channel(rec, "a.b/odd.name.x.y") == ("a.b/odd.name", "x.y")
    with pytest.raises(ChannelNotFoundError, match=r"IMU\[0\]\.AccX"):
        resolve_channel(rec, "IMU[0].AcX")
    spec = plot_specs([rec], channels=["IMU[0].AccX"])
    assert spec["panels"][0]["title"].endswith("IMU[0].AccX")


def test_several_files_share_one_spec_and_the_page_escapes_data() -> None:
    page = quicklook_html([_rec("one.BIN"), _rec("two<i>.BIN")])
    assert page.count("<h2 id=") >= 3 and "two&lt;i&gt;.BIN" in page and "two<i>" not in page
    assert "a 0.5 s gap &lt;b&gt;" in page  # a defect's message, as text
    assert page.count('class="bkfig"') == 1  # every panel of both files in one linked figure
    spec = plot_specs([_rec("one.BIN"), _rec("two.BIN")])
    att = [p["title"] for p in spec["panels"] if "Attitude" in p["title"]]
    assert att == ["one.BIN · Attitude: vehicle_attitude", "two.BIN · Attitude: vehicle_attitude"]


def test_the_table_filter_names_what_the_panels_use() -> None:
    wanted = wanted_tables(["XKF1[0].PN"])
    assert wanted("ATT") and wanted("IMU") and wanted("RCOU") and wanted("XKF1") and not wanted("PARM2")


def test_plot_on_the_sample_campaign_stacks_files(tmp_path: Path) -> None:
    files = sorted(SAMPLE.glob("takeoff/*.csv"))[:2] + sorted(SAMPLE.glob("impact/*.csv"))[:1]
    if len(files) < 3:
        pytest.skip("sample_logs/ is not there")
    out = tmp_path / "plot.html"
    assert main(["plot", *map(str, files), "-o", str(out)]) == 0
    page = out.read_text(encoding="utf-8")
    assert all(f.name in page for f in files) and "Panels" in page and "Bokeh" in page


def test_plot_says_what_is_wrong_with_an_unknown_channel(tmp_path: Path) -> None:
    f = sorted(SAMPLE.glob("impact/*.csv"))[:1]
    if not f:
        pytest.skip("sample_logs/ is not there")
    assert main(["plot", str(f[0]), "-o", str(tmp_path / "x.html"), "--channel", "accel.a_q"]) == 2


def _real_files() -> list[Path]:
    return sorted(p for p in REAL_LOGS.glob("*/*") if p.is_file() and p.name != "PROVENANCE.md"
                  and not p.name.startswith(".")) if REAL_LOGS.is_dir() else []


@pytest.mark.real_logs
@pytest.mark.slow
@pytest.mark.parametrize("path", _real_files(), ids=lambda p: p.name)
def test_plot_works_on_every_real_log(path: Path, tmp_path: Path) -> None:
    try:
        out = write_quicklook([path], tmp_path / "plot.html")
    except UnknownFormatError:
        assert main(["plot", str(path), "-o", str(tmp_path / "x.html")]) == 2  # not a log: one-line error
        return
    page = out.read_text(encoding="utf-8")
    assert path.name in page and "Messages per type" in page


@pytest.mark.real_logs
def test_selective_dataflash_read_counts_every_type() -> None:
    from suwave_analysis.ingest.dataflash import read_dataflash

    path = REAL_LOGS / "dataflash_bin" / "ardusub_small.BIN"
    if not path.is_file():
        pytest.skip(f"{path} absent")
    full = read_dataflash(path)
    part = read_dataflash(path, tables=lambda name: name == "ATT")
    assert part.messages == full.messages and part.sha256 == full.sha256
    assert "ATT" in part.tables and "IMU[0]" in full.tables and not any(t.startswith("IMU") for t in part.tables)
    np.testing.assert_array_equal(part.tables["ATT"].columns["Roll"], full.tables["ATT"].columns["Roll"])
    np.testing.assert_array_equal(part.tables["ATT"].t_s, full.tables["ATT"].t_s)
