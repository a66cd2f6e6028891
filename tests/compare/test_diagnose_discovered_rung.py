"""A discovered term is added back to the model and refitted as a ladder rung (issue 6: "show the error
fall"): a synthetic takeoff campaign whose hidden effect (quadratic hinge damping, test-only) is in no
catalogue the diagnosis is given."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_diagnose_matrix as M  # noqa: E402

from suwave_analysis.compare.diagnose import diagnose  # noqa: E402
from suwave_analysis.ingest.campaign import load_trials  # noqa: E402
from suwave_analysis.synth import make_campaign  # noqa: E402


@pytest.fixture(scope="module")
def hidden_quad_hinge(tmp_path_factory):
    d = tmp_path_factory.mktemp("quad_hinge")
    make_campaign(d, "takeoff", 3, hidden_effect=M.QuadraticHingeDamping(c=1e-4), seed=311)
    return load_trials([d])


def test_discovered_hinge_term_is_refitted_to_the_noise_floor(hidden_quad_hinge):
    # surface_drag is the only catalogue effect offered; the hinge term is missing. The per-trial
    # nuisances (thrust level, angle at rest) absorb much of it, what remains is discovered from the
    # basis and refitted: the true monomial qB_dot|qB_dot| among the refitted terms, at its true strength,
    # and the ladder's discovered rung at the noise floor (|qB_dot| is as good on these one-signed rates)
    d = diagnose(hidden_quad_hinge, "takeoff", fit=[], candidates=["surface_drag"]).to_dict()
    last = d["ladder"][-1]
    assert last["model"].startswith("base + discovered: Q_qB = c "), last["model"]
    assert last["rms_over_noise"] < 1.05 < d["baseline"]["rms_over_noise"] and last["delta_bic"] < -10.0
    refit = {t["term"]: t for t in d["discovered"] if t["significant"]}
    truth = refit["Q_qB = c qB_dot|qB_dot|"]
    assert truth["coefficient_refit"] == pytest.approx(-1e-4, rel=0.1)  # Q = -1e-4 |qB_dot| qB_dot
    assert 0 < truth["coefficient_stderr"] < abs(truth["coefficient_refit"]) / 3
    assert truth["rmse_refit"] == pytest.approx(last["rmse"], rel=0.01)
    assert d["verdict"]["missing_effect"] is None and d["status"] == "explained"


def test_discovered_resonance_is_refitted_as_a_mode():
    """Thrust (direct discovery): a 23 Hz stand mode, only battery_sag offered: the discovered mode is
    refitted (frequency, damping, strength) and the error falls to the noise floor."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        make_campaign(tmp, "thrust", 3, hidden_effect=M.StandResonance23(g=0.6), seed=300, write_t_command=True)
        d = diagnose(load_trials([tmp]), "thrust", fit=["T_ss", "tau"], candidates=["battery_sag"]).to_dict()
    top = d["discovered"][0]
    assert top["depends_on"].startswith("resonance 2") and top["significant"] is True
    last = d["ladder"][-1]
    assert last["model"].endswith("discovered: " + top["term"])
    assert last["rms_over_noise"] < 1.1 < d["baseline"]["rmse"] / d["noise_rms"]
    f_n = [v["value"] for k, v in last["params"].items() if k.endswith(".f_n")]
    assert f_n and f_n[0] == pytest.approx(23.0, rel=0.03)
    assert top["coefficient_refit"] == pytest.approx(0.6, rel=0.15)  # the mode's strength g


@pytest.mark.slow
def test_discovered_impact_force_is_refitted_in_the_dynamics(tmp_path):
    """Impact: a laminar drag F = -c x v (in no catalogue, not a library term either) is discovered
    as the wetted-length-times-velocity term and refitted as a force, to the noise floor."""
    make_campaign(tmp_path, "impact", 4, hidden_effect=M.WettedViscousDrag(c=4.0), seed=300)
    d = diagnose(load_trials([tmp_path]), "impact", fit=["C_B", "C_V"], candidates=["skin_friction"]).to_dict()
    top = d["discovered"][0]
    assert top["depends_on"] == "x*v", [t["term"] for t in d["discovered"]]
    assert d["ladder"][-1]["model"].endswith("discovered: x*v")
    assert d["ladder"][-1]["rms_over_noise"] < 1.1 < d["baseline"]["rmse"] / d["noise_rms"]
    # F = -c m x v with c = 4 N s/m^2 / m (the drops' mass, from the campaign's manifest)
    m = json.loads((tmp_path / "manifest.json").read_text())["trials"][0]["params"]["m"]
    assert top["coefficient_refit"] == pytest.approx(4.0 / m, rel=0.25)


def test_clean_takeoff_campaign_stays_clean(tmp_path):
    make_campaign(tmp_path, "takeoff", 3, hidden_effect=None, seed=312)
    d = diagnose(load_trials([tmp_path]), "takeoff", fit=[]).to_dict()
    assert d["verdict"]["missing_effect"] is None
    assert [s["model"] for s in d["ladder"]] == ["base"]
    assert d["discovered"] == []
