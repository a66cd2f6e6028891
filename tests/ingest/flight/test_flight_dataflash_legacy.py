"""Old DataFlash formats (before FMTU/MULT): legacy units keyed by message and format, GPS time from ``T``.

Issue 14: in ArduCopter 3.1-era logs ``CURR.Volt`` = 1532 is centivolts (15.32 V) and ``CURR.Curr`` = 53 is
0.53 A, and GPS ``t_s`` took the stamp of the record before it instead of the GPS's own ``T`` (errors up to
9 ms). ``copter31.log`` (tests/data/flight/make_fixtures.py) has the 3.1 formats; pymavlink gives the raw
values to compare with.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest
from flight_test_helpers import DATA, pymavlink_dataflash
from realdata import real_log

from suwave_analysis import ingest
from suwave_analysis.ingest.dataflash import LEGACY_FORMATS


def _pymavlink_text(path: Path) -> list:
    from pymavlink import DFReader

    quiet = io.StringIO()
    with contextlib.redirect_stderr(quiet), contextlib.redirect_stdout(quiet):
        r = DFReader.DFReader_text(str(path))
        out = []
        while (m := r.recv_msg()) is not None:
            out.append(m)
    return out


def test_copter31_curr_is_centivolts_and_centiamps() -> None:
    rec = ingest.read(DATA / "copter31.log")
    curr = rec.tables["CURR"]
    raw = [m for m in _pymavlink_text(DATA / "copter31.log") if m.get_type() == "CURR"]
    assert len(raw) == len(curr) > 5
    assert curr.units["Volt"] == "V" and curr.units["Curr"] == "A" and curr.units["Vcc"] == "V"
    np.testing.assert_allclose(curr.columns["Volt"], [m.Volt / 100 for m in raw], rtol=1e-12)
    np.testing.assert_allclose(curr.columns["Curr"], [m.Curr / 100 for m in raw], rtol=1e-12)
    np.testing.assert_allclose(curr.columns["Vcc"], [m.Vcc / 1000 for m in raw], rtol=1e-12)
    assert curr.columns["Volt"][0] == pytest.approx(15.32) and curr.columns["Curr"][0] == pytest.approx(0.53)


def test_copter31_gps_time_is_its_own_t_field() -> None:
    path = DATA / "copter31.log"
    rec = ingest.read(path)
    gps = rec.tables["GPS"]
    msgs = _pymavlink_text(path)
    raw_t = np.array([m.T for m in msgs if m.get_type() == "GPS"], dtype=float) / 1e3
    np.testing.assert_allclose(gps.t_s, raw_t, rtol=0, atol=1e-9)
    # the record before each GPS line is 3-8 ms earlier: that stamp is not the GPS's time
    before = []
    for prev, m in zip(msgs, msgs[1:]):
        if m.get_type() == "GPS":
            before.append(prev.TimeMS / 1e3)
    lag = gps.t_s - np.array(before)
    assert lag.min() >= 0.003 - 1e-9 and lag.max() <= 0.009
    assert gps.units["TimeMS"] == "s" and gps.columns["TimeMS"][0] == pytest.approx(130040.8)  # time of week


def test_a_later_curr_format_is_not_rescaled(tmp_path: Path) -> None:
    """Legacy scaling is keyed by the old format string: a float-volt CURR with no FMTU stays in volts."""
    log = tmp_path / "float_curr.log"
    log.write_text("FMT, 128, 89, FMT, BBnNZ, Type,Length,Name,Format,Columns\n"
                   "FMT, 141, 31, CURR, Qffffff, TimeUS,Volt,VoltR,Curr,CurrTot,EnrgTot,Temp\n"
                   + "".join(f"CURR, {1000 * k}, 15.32, 15.4, 0.53, 1.0, 0.0, 25.0\n" for k in range(1, 6)))
    curr = ingest.read(log).tables["CURR"]
    assert ("CURR", "Qffffff") not in LEGACY_FORMATS
    assert curr.units["Volt"] == "V" and curr.columns["Volt"][0] == pytest.approx(15.32)


def test_real_pre_fmtu_copter_log() -> None:
    """APM:Copter 3.3-dev (2015, no FMTU): GPS on its own ``T``, CURR/NTUN in SI from the old formats."""
    path = real_log("dataflash_bin", "erle_pxf_copter_2015-04-19_8.BIN")
    rec = ingest.read(path)
    ref = pymavlink_dataflash(path)
    gps = rec.tables["GPS"]
    np.testing.assert_allclose(gps.t_s, [m.T / 1e3 for m in ref if m.get_type() == "GPS"], atol=1e-9)
    assert rec.tables["CURR"].meta["format"] == "IhhhHfh" and rec.tables["CURR"].units["Volt"] == "V"
    ntun = rec.tables["NTUN"]
    raw = [m for m in ref if m.get_type() == "NTUN"]
    assert ntun.units["PosX"] == "m" and ntun.units["VelX"] == "m/s"
    np.testing.assert_allclose(ntun.columns["PosX"], [m.PosX / 100 for m in raw], rtol=1e-6)
