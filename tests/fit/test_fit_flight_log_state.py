"""Entry speed from the flight log's own state (issue 16): the EKF velocity or the barometric rate.

Powered dives ending in a free fall of 0.14 s, too short for the free-fall estimate (0.2 s needed) and
too short for ``g t`` anyway (the vehicle was already moving at release): the speed must come from the log's
EKF velocity (DataFlash ``XKF1`` at 25 Hz, ROS 2 ``Odometry``) or its barometer (DataFlash ``BARO`` at 20 Hz,
ROS 2 ``FluidPressure`` at 50 Hz, 0.1 m noise), and every result says which (``v0_source``).

Stated tolerances (of the estimate against the true entry speed): EKF 0.15 m/s, barometer 0.35 m/s (its
standard error is 0.1-0.2 m/s at these rates); the global fit carries either on by g over its entry-time
correction and refines a barometric speed within ±15 %, and then has every entry speed within 0.1 m/s and
C_B, C_V within 3 % with intervals that cover.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from suwave_analysis.cli import main
from suwave_analysis.synth.flight import make_dive_log

FALL_S = 0.14
TOLERANCE_MPS = {"ekf": 0.15, "baro": 0.35}
CASES = [("dataflash", "ekf", 51), ("dataflash", "baro", 52), ("mcap", "ekf", 53), ("mcap", "baro", 54)]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("log_state")
    out = {}
    for fmt, state, seed in CASES:
        ext = "bin" if fmt == "dataflash" else "mcap"
        out[fmt, state] = make_dive_log(d / f"{state}.{ext}", fmt, 8, seed=seed, fall_s=FALL_S, state=(state,))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("fmt,state", [c[:2] for c in CASES])
def test_short_falls_take_the_entry_speed_from_the_logs_state(logs, fmt, state, tmp_path):
    truth = logs[fmt, state]
    assert all(d["t_entry_s"] - d["t_release_s"] < 0.2 for d in truth["dives"])
    out = tmp_path / "fit.json"
    assert main(["fit", "impact", truth["path"], "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert len(d["drops"]) == 8 and not d["failures"]
    true_v = np.array([x["v_impact_mps"] for x in truth["dives"]])
    est = np.array([x["impact_velocity_mps"] for x in d["drops"]])
    assert [x["v0_source"] for x in d["drops"]] == [state] * 8
    assert np.max(np.abs(est - true_v)) < TOLERANCE_MPS[state], est - true_v
    fitted = np.array([x["v0_fitted_mps"] for x in d["drops"]])
    assert np.max(np.abs(fitted - true_v)) < 0.1, fitted - true_v
    for name in ("C_B", "C_V"):
        true = truth["values"][name]
        assert d[name]["value"] == pytest.approx(true, rel=0.03), (name, d[name])
        lo, hi = d[name]["ci95"]
        assert lo <= true <= hi, (name, d[name])


@pytest.mark.slow
def test_compare_says_where_the_entry_speed_came_from(logs, tmp_path, capsys):
    path = logs["mcap", "baro"]["path"]
    out = tmp_path / "c.json"
    assert main(["compare", path + "#impact5", "--model", "impact", "--json", str(out)]) == 0
    t = json.loads(out.read_text())["trials"][0]
    assert t["v0_source"] == "baro" and t["v0_label"].startswith("barometer rate (/baro.fluid_pressure")
    assert main(["compare", path + "#impact5", "--model", "impact"]) == 0
    assert "entry speed from: baro (barometer rate" in capsys.readouterr().out


@pytest.mark.slow
def test_a_short_fall_without_log_state_is_refused_naming_every_source(tmp_path, capsys):
    make_dive_log(tmp_path / "bare.bin", "dataflash", 2, seed=55, fall_s=FALL_S, state=())
    assert main(["fit", "impact", str(tmp_path / "bare.bin")]) == 2
    err = capsys.readouterr().err
    assert "no EKF velocity or barometer in the log" in err and "< 0.2 s needed" in err
