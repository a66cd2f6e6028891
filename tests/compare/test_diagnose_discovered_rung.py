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


def test_discovered_term_supersedes_a_partial_catalogue_explanation(hidden_quad_hinge):
    # surface_drag is the only catalogue effect offered: it helps a little, the hinge term is missing;
    # the discovered term alone explains the data better, so it replaces the catalogue ladder
    d = diagnose(hidden_quad_hinge, "takeoff", fit=[], candidates=["surface_drag"]).to_dict()
    base = d["baseline"]["rmse"]
    rungs = [s["model"] for s in d["ladder"]]
    assert rungs == ["base", "base + discovered: Q_qB = c qB_dot|qB_dot|"], rungs
    last = d["ladder"][-1]
    assert last["rmse"] < 0.3 * base and last["rms_over_noise"] < 1.2 and last["delta_bic"] < -10.0
    top = d["discovered"][0]
    assert top["depends_on"] == "qB_dot" and top["significant"] is True
    assert top["rmse_refit"] == pytest.approx(last["rmse"])
    assert top["delta_bic_alone"] < -10.0  # better than base + surface_drag
    # the truth: Q = -1e-4 |qB_dot| qB_dot
    assert top["coefficient_refit"] == pytest.approx(-1e-4, rel=0.1)
    assert 0 < top["coefficient_stderr"] < abs(top["coefficient_refit"]) / 3
    (cname,) = [k for k in last["params"] if k.endswith(".c")]
    assert last["params"][cname]["value"] == pytest.approx(top["coefficient_refit"])
    # no catalogue effect is named: the surface_drag candidate is still listed as significant
    assert d["verdict"]["missing_effect"] is None
    assert "no catalogue effect explains the residual as well as a discovered term" in d["verdict"]["explanation"]
    assert any(c["effect"] == "surface_drag" and c["significant"] for c in d["candidates"])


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
