"""`validate` takes the range and rate a file declares (defaults only otherwise, saying so); clipping is a flat top.

Fixtures reproduce the real-file patterns of issue 14: a 4 kHz MATLAB drop with a smooth 19 g peak and no
declaration, the same with declared ``fs``/``accel_range_g`` variables, an enDAQ-style CSV whose header declares
a 100 g sensor, and a genuine flat top (three equal samples at the extreme).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from realdata import real_log

from suwave_analysis.validate import validate

G0 = 9.80665
RATE = 4032.258  # the cone-drop rig's rate


def _pulse(n: int = 4000, peak_g: float = 19.05, width_s: float = 0.025, seed: int = 0) -> tuple[np.ndarray, ...]:
    """1 g at rest, free fall, then a smooth (raised-cosine) water-entry peak; distinct values everywhere."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    t0 = 0.6
    a = np.where(t < 0.2, 1.0, 0.0)
    inside = (t >= t0) & (t < t0 + width_s)
    a = a + np.where(inside, peak_g * 0.5 * (1 - np.cos(2 * np.pi * (t - t0) / width_s)), 0.0)
    a = a + np.where(t >= t0 + width_s, 1.0, 0.0)
    return t, a + rng.normal(0, 0.003, n), rng.normal(0, 0.003, n), rng.normal(0, 0.003, n)


def _write_mat(path: Path, ax: np.ndarray | None = None, **scalars: float) -> Path:
    import scipy.io

    t, x, y, z = _pulse()
    if ax is not None:
        x = ax
    path.parent.mkdir(parents=True, exist_ok=True)
    scipy.io.savemat(path, {"drop1": np.column_stack([t, x, y, z]), **{k: np.array([[v]]) for k, v in scalars.items()}})
    path.with_suffix(".toml").write_text('kind = "impact"\nimpact_velocity_mps = 4.4\n')
    return path


def _status(report, check: str) -> list:
    return [f for f in report.findings if f.check == check and f.status in ("fail", "warn")]


def test_smooth_peak_above_the_default_range_is_not_clipping(tmp_path: Path) -> None:
    t, x, _, _ = _pulse()
    assert np.count_nonzero(x > 16.0) >= 20 and np.unique(x[x > 16.0]).size == np.count_nonzero(x > 16.0)
    rep = validate([_write_mat(tmp_path / "drop.mat")])
    assert not _status(rep, "clipping"), rep.text()
    (rng,) = _status(rep, "range")  # 19 g beyond the assumed 16 g: a warning that names the default
    assert rng.status == "warn" and "default" in rng.message and "declares no range" in rng.message
    (rate,) = [f for f in _status(rep, "sampling_rate") if f.unit == "Hz"]
    assert rate.status == "warn" and rate.limit == 512.0 and "declares no rate" in rate.message
    assert rep.exit_code == 0, rep.text()


def test_matlab_declared_rate_and_range_are_used(tmp_path: Path) -> None:
    rep = validate([_write_mat(tmp_path / "drop.mat", fs=RATE, accel_range_g=50.0)])
    assert not _status(rep, "sampling_rate") and not _status(rep, "range") and not _status(rep, "clipping")
    (rate,) = [f for f in rep.findings if f.check == "sampling_rate" and f.unit == "Hz"]
    assert rate.limit == pytest.approx(RATE) and "MATLAB variable 'fs'" in rate.message
    (rng,) = [f for f in rep.findings if f.check == "range"]
    assert rng.limit == pytest.approx(50.0 * G0) and "MATLAB variable 'accel_range_g'" in rng.message
    low = validate([_write_mat(tmp_path / "low" / "drop.mat", fs=RATE, accel_range_g=16.0)])
    (bad,) = _status(low, "range")  # a declared range: beyond it fails
    assert bad.status == "fail" and low.exit_code == 1


def test_a_flat_top_is_clipping_at_an_inferred_rail(tmp_path: Path) -> None:
    t, x, _, _ = _pulse(peak_g=44.0)
    i = int(np.argmax(x))
    x = np.minimum(x, 0.995 * x[i])  # a rail just under the peak: a few equal samples, like the real SR451005
    assert np.count_nonzero(x == x.max()) >= 3
    rep = validate([_write_mat(tmp_path / "drop.mat", ax=x)])
    bad = [f for f in _status(rep, "clipping") if f.status == "fail"]
    assert bad and "flat" in bad[0].message and "inferred rail" in bad[0].message
    assert bad[0].channel == "drop1/a_x" and rep.exit_code == 1


def test_endaq_csv_header_declares_the_range(tmp_path: Path) -> None:
    t, x, y, z = _pulse(peak_g=45.0)
    lines = ["Time (s),X (100g),Y (100g),Z (100g)"] + [f"{a:.7f},{b:.5f},{c:.5f},{d:.5f}" for a, b, c, d in
                                                    zip(t, x, y, z)]
    f = tmp_path / "impact" / "endaq.csv"
    f.parent.mkdir(parents=True)
    f.write_text("\n".join(lines) + "\n")
    f.with_suffix(".toml").write_text("impact_velocity_mps = 4.0\n")
    rep = validate([f])
    assert not _status(rep, "clipping") and not _status(rep, "range"), rep.text()
    (rng,) = [x for x in rep.findings if x.check == "range"]
    assert rng.limit == pytest.approx(100 * G0) and "X (100g)" in rng.message


def test_real_endaq_100g_channel_is_judged_against_100g() -> None:
    rep = validate([real_log("accel_imu", "impack_endaq_4mps_sphere_1.ide")])
    assert not [f for f in _status(rep, "clipping") if f.channel.startswith("accel/")], rep.text()
    ranges = {f.channel: f for f in rep.findings if f.check == "range"}
    assert ranges["accel"].status == "pass" and ranges["accel"].limit == pytest.approx(100 * G0)
    assert "100g PR Acceleration" in ranges["accel"].message
    # the 40 g DC channel does sit flat at 42 g: genuine clipping, at its declared rail
    (dc,) = [f for f in _status(rep, "clipping") if f.channel.startswith("accel_dc/")]
    assert "declared full scale" in dc.message


def test_real_matlab_smooth_19g_peak_is_not_clipped() -> None:
    rep = validate([real_log("accel_imu", "cone_water_impact_SR45100.mat")])
    clipped = {f.channel for f in _status(rep, "clipping")}
    assert "SR451006/a_x" not in clipped and "SR451002/a_x" not in clipped  # smooth peaks of 19 g and 30 g
    assert "SR451005/a_x" in clipped  # three equal samples at 41.66 g: a flat top
    assert all(f.status == "warn" for f in _status(rep, "sampling_rate") + _status(rep, "range"))
