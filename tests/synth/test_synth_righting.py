"""Synthetic righting campaigns (docs/model.md §8): Nexus trajectories read back, truth, hidden effects."""

from __future__ import annotations

import hashlib
import json
import math
import tomllib

import numpy as np
import pytest

from suwave_analysis import ingest
from suwave_analysis.errors import ModelError
from suwave_analysis.models.righting import RightingModel
from suwave_analysis.synth.righting import make_righting_campaign


def _table(path):
    return ingest.read(path).table("trajectories")


def test_trajectories_read_back_equal_the_model(tmp_path):
    man = make_righting_campaign(tmp_path, 1, seed=5, noise="none", t_end_s=2.0)
    tr = man.trials[0]
    assert tr.path == tmp_path / "righting" / "righting_01.csv" and tr.kind == "righting"
    side = tomllib.loads(tr.sidecar.read_text())
    assert side["kind"] == "righting" and side["motor_angle_deg"] == tr.truth["motor_angle_deg"]
    assert "hidden_effect" not in side and "outcome" not in side
    tab = _table(tr.path)
    t_cmd = tr.truth["t_command_s"]
    res = RightingModel().simulate({"qC": math.radians(tr.truth["motor_angle_deg"])}, t_end=2.0)
    t_file = np.asarray(tab.t_s)
    ref = res.marker_positions(None, np.clip(t_file - t_cmd, 0.0, None), frame="vicon")
    for m in ("W1", "W2", "B1", "B3"):
        got = np.column_stack([tab.columns[f"SUWAVE:{m}.{c}"] for c in "xyz"])
        want = ref[[f"{m}.x", f"{m}.y", f"{m}.z"]].to_numpy()
        seen = ~np.isnan(got[:, 0])
        assert seen.sum() > 100, m
        np.testing.assert_allclose(got[seen], want[seen], atol=6e-6)   # 6 significant digits in mm (0.01 mm at 1 m)
        # markers are gaps exactly while they are under water
        np.testing.assert_array_equal(~seen, want[:, 2] < 0.0)
    # the inverted wing carries its upper-side markers under water until the nose lifts
    assert np.isnan(tab.columns["SUWAVE:W1.x"][0]) and not np.isnan(tab.columns["SUWAVE:B1.x"][0])
    assert tr.truth["outcome"] == "righted" and tr.truth["latch_face"] == "lower"
    assert tr.truth["t_righted_s"] == pytest.approx(t_cmd + res.t_righted_s, abs=1e-9)


def test_deterministic_and_varied(tmp_path):
    a = make_righting_campaign(tmp_path / "a", 2, seed=9)
    b = make_righting_campaign(tmp_path / "b", 2, seed=9)
    for ta, tb in zip(a.trials, b.trials):
        assert hashlib.sha256(ta.path.read_bytes()).digest() == hashlib.sha256(tb.path.read_bytes()).digest()
    assert a.trials[0].truth["motor_angle_deg"] != a.trials[1].truth["motor_angle_deg"]
    m = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert [t["kind"] for t in m["trials"]] == ["righting", "righting"] and m["seed"] == 9


def test_hidden_effect_changes_the_trajectories_and_stays_hidden(tmp_path):
    kw = dict(seed=2, noise="none", t_end_s=3.0)
    clean = make_righting_campaign(tmp_path / "c", 1, **kw)
    hid = make_righting_campaign(tmp_path / "h", 1, hidden_effect=("wing_skin_friction", {"C_f": 0.01}), **kw)
    rec = hid.hidden_effect["righting"]
    assert rec["name"] == "wing_skin_friction" and rec["in_catalogue"] is True
    assert rec["params"]["wing_skin_friction.C_f"] == 0.01
    side = tomllib.loads(hid.trials[0].sidecar.read_text())
    assert side["hidden_effect"]["name"] == "wing_skin_friction"
    xc, xh = (_table(m.trials[0].path).columns["SUWAVE:B1.x"] for m in (clean, hid))
    assert np.nanmax(np.abs(xc - xh)) > 0.1  # the floating vehicle slows down: decimetres by 3 s
    # takeoff effects apply to the righting model; impact effects do not
    make_righting_campaign(tmp_path / "a", 1, hidden_effect="wing_aero", seed=2, t_end_s=1.0)
    with pytest.raises(ModelError, match="not righting"):
        make_righting_campaign(tmp_path / "x", 1, hidden_effect="added_mass")


def test_variation_and_errors(tmp_path):
    man = make_righting_campaign(tmp_path, 1, seed=1, throttle_cut_s=0.26, noise="none", t_end_s=4.0)
    side = tomllib.loads(man.trials[0].sidecar.read_text())
    assert side["vehicle"]["t_c"] == 0.26 and man.trials[0].params["t_c"] == 0.26
    assert man.trials[0].truth["outcome"] == "not_righted"
    with pytest.raises(ValueError, match="unknown variation"):
        make_righting_campaign(tmp_path / "e", 1, velocities=[3.0])


def test_docstring_example_runs():
    import doctest

    import suwave_analysis.synth.righting as mod

    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0
