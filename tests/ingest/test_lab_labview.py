"""The LabVIEW-style accelerometer export (issue 14): ``Key - value`` preamble, TAB names, a units row, E notation.

The fixture ``tests/data/ingest/labview_shock_5kHz.txt`` is written by ``tests/ingest/labview_fixture.py``
(committed; not compared bit for bit).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from suwave_analysis import ingest
from suwave_analysis.validate import validate

DATA = Path(__file__).resolve().parents[1] / "data" / "ingest"
LV = DATA / "labview_shock_5kHz.txt"
G0 = 9.80665


def _raw() -> np.ndarray:
    lines = LV.read_text().splitlines()
    return np.array([[float(c) for c in line.split("\t")] for line in lines[7:]])


def test_labview_export_reads_into_the_accel_model() -> None:
    rec = ingest.read(LV)
    assert rec.format == "accel_csv" and rec.kind == "impact"
    tab = rec.tables["accel"]
    raw = _raw()
    assert len(tab) == 400 == raw.shape[0]
    np.testing.assert_allclose(tab.t_s, raw[:, 0], rtol=0, atol=1e-12)
    for j, col in enumerate(("a_x", "a_y", "a_z"), start=1):
        assert tab.units[col] == "m/s^2" and tab.meta["source_units"][col] == "g"
        np.testing.assert_allclose(tab.columns[col], raw[:, j] * G0, rtol=1e-12)
    assert tab.meta["declared_rate_hz"] == 5000.0 and "sampling_frequency" in tab.meta["declared_rate_source"]
    assert rec.meta["comments"]["test_name"] == "Shock pulse 07"
    assert tab.rate_hz == pytest.approx(5000.0) and not rec.defects


def test_labview_without_time_column_uses_the_declared_rate(tmp_path: Path) -> None:
    lines = LV.read_text().splitlines()
    keep = lines[:5] + ["\t".join(c.split("\t")[1:]) for c in lines[5:]]
    f = tmp_path / "no_time.txt"
    f.write_text("\n".join(keep) + "\n")
    tab = ingest.read(f).tables["accel"]
    np.testing.assert_allclose(tab.t_s, np.arange(400) / 5000.0, rtol=0, atol=1e-12)


def test_labview_export_validates_against_its_own_rate(tmp_path: Path) -> None:
    f = tmp_path / "impact" / LV.name
    f.parent.mkdir()
    shutil.copyfile(LV, f)
    f.with_suffix(".toml").write_text("impact_velocity_mps = 3.0\naccel_range_g = 50.0\n")
    rep = validate([f])
    (rate,) = [x for x in rep.findings if x.check == "sampling_rate" and x.unit == "Hz"]
    assert rate.status == "pass" and rate.limit == 5000.0
    assert rep.exit_code == 0, rep.text()


def test_a_units_row_with_an_unknown_unit_is_not_taken_for_units(tmp_path: Path) -> None:
    f = tmp_path / "odd.txt"
    f.write_text("Sampling Frequency - 5000\nTime\tAccel X\ns\tparsecs\n0\t1\n")
    with pytest.raises(Exception) as info:
        ingest.read(f)
    assert "line 2" in str(info.value) and "no unit" in str(info.value)  # refused, not read with wrong units

