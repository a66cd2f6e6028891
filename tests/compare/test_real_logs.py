"""Real public logs through the comparison (read-only; skipped when ../shared/real_logs is absent)."""

from __future__ import annotations

import numpy as np
import pytest
from realdata import real_log

from suwave_analysis.compare import compare
from suwave_analysis.signals.noise import noise_floor
from suwave_analysis.ingest.campaign import load_trials

pytestmark = pytest.mark.real_logs


@pytest.mark.parametrize("name", ["rcb_xNova-SR-steps.csv", "rcb1580_StepsTest20230615_2023-06-15_174003.csv"])
def test_real_thrust_stand_exports_compare_end_to_end(name) -> None:
    """RCbenchmark exports (BOM, trailing commas, a non-monotonic first row) run through compare.

    These are multi-step throttle tests, not the single full-throttle step of docs/model.md §1, so the
    fit is not expected to be good: the test checks where the command time comes from,
    the noise floor is positive and every metric is finite.
    """
    path = real_log("thrust_stand", name)
    trials = load_trials([path], overrides={"kind": "thrust"})
    rep = compare(trials, "thrust", fit=["T_ss", "tau"])
    t = rep.trials[0]
    # xNova's steps are jumps; rcb1580's staircase starts with a ramp, which is not a step (kinds.thrust,
    # as for ``fit thrust``): its command time is estimated against the model
    expected = "esc column" if name.startswith("rcb_xNova") else "estimated"
    assert t.nuisance["t_cmd"]["source"].startswith(expected)
    ch = t.channels["thrust"]
    # a ramp has no step to place the model's: the estimated command may leave only the record's last samples
    assert ch.n > (10 if expected == "esc column" else 2)
    assert ch.noise_floor > 0 and np.isfinite(ch.rmse) and np.isfinite(ch.fit_percent)
    assert np.isfinite(rep.fit_summary["rss"])
    lb = t.residual_tests["thrust"]["ljung_box"]
    assert np.isfinite(lb["q"]) and lb["df"] >= 1


def test_noise_floor_of_a_real_accelerometer() -> None:
    """PicoQuake at 2 kHz on a car: the differencing estimate sits between the quantum and the total spread."""
    path = real_log("accel_imu", "picoquake_car_vibration_2000Hz.csv")
    from suwave_analysis.ingest import read

    rec = read(path)
    tab = next(t for t in rec.tables.values() if "a_z" in t.columns)
    a = np.asarray(tab.columns["a_z"], dtype=float)
    s = noise_floor(a)
    assert 0 < s < np.nanstd(a)


@pytest.mark.parametrize("sub,name,model", [("thrust_stand", "rcb_xNova-SR-steps.csv", "thrust"),
                                            ("accel_imu", "cone_water_impact_SR45100.mat", "impact")])
def test_real_file_without_sidecar_is_read_as_the_models_kind(sub, name, model, capsys) -> None:
    """No sidecar, no kind-named directory: ``suwave compare FILE --model KIND`` reads it as KIND."""
    from suwave_analysis.cli import main

    path = real_log(sub, name)
    assert main(["compare", str(path), "--model", model, "--json", "-"]) == 0
    import json

    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == model and d["trials"] and d["failures"] == []
