"""Campaigns: sidecar schema, precedence, sources of every key, kind resolution, batch errors."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from suwave_analysis.errors import InputError, SchemaError, SuwaveError
from suwave_analysis.ingest.campaign import Trial, iter_data_files, load_trials, resolve_config
from suwave_analysis.ingest.sidecar import DEFAULT_MARKERS, SCHEMA, validate

ACCEL = "# sample_rate_hz: 512\nt_s,a_x [g],a_y [g],a_z [g]\n0,0,0,1\n0.001953125,0,0,1\n0.00390625,0.5,0,1\n"
THRUST = "t_s,command,thrust_N\n0,0,0\n0.001,1,0.1\n0.002,1,0.3\n"


@pytest.fixture
def campaign(tmp_path: Path) -> Path:
    root = tmp_path / "camp"
    (root / "impact").mkdir(parents=True)
    (root / "thrust").mkdir()
    (root / "campaign.toml").write_text('name = "tank week"\nmass_kg = 0.6\nmotor_angle_deg = -6\n'
                                        '[vehicle]\nT_ss = 8.3\nC_B = 0.55\n')
    (root / "impact" / "d1.csv").write_text(ACCEL)
    (root / "impact" / "d1.toml").write_text('impact_velocity_mps = 3.5\nnotes = "first drop"\ndecel_axis = "-Z"\n'
                                             '[vehicle]\nC_B = 0.5\n[markers.W1]\nu_mm = -35\n'
                                             '[markers.X9]\nbody = "B"\nu_mm = 1\nv_mm = 2\nz_mm = 3\n'
                                             '[hidden_effect]\nname = "added_mass"\nmu_a = 0.3\n')
    (root / "impact" / "d2.csv").write_text(ACCEL)
    (root / "thrust" / "s1.csv").write_text(THRUST)
    (root / "README.md").write_text("not data\n")
    (root / "impact" / "notes.txt").write_text("also not data\n")
    return root


def test_load_trials_resolves_everything(campaign):
    trials = load_trials(campaign)
    assert [t.name for t in trials] == ["d1", "d2", "s1"]
    d1, d2, s1 = trials
    assert isinstance(d1, Trial) and d1.kind == "impact" and s1.kind == "thrust"
    assert d1.recording.format == "accel_csv" and s1.recording.format == "thrust_stand"
    # sidecar > campaign > defaults
    assert d1.vehicle == {"T_ss": 8.3, "C_B": 0.5} and d2.vehicle == {"T_ss": 8.3, "C_B": 0.55}
    assert d1.get("mass_kg") == 0.6 and d1.get("motor_angle_deg") == -6.0
    assert d1.get("impact_velocity_mps") == 3.5 and d2.get("impact_velocity_mps") is None
    assert d1.get("decel_axis") == "-z" and d2.get("decel_axis") == "+x"
    assert d1.get("water_level_mm") == 0.0 and d1.get("subject") == "SUWAVE"
    assert d1.notes == "first drop" and d2.notes == ""
    assert d1.get("missing", 42) == 42
    assert d1.get("hidden_effect") == {"name": "added_mass", "mu_a": 0.3}
    # markers: defaults, a partial replacement and an addition
    m = d1.get("markers")
    assert m["W1"] == {"body": "W", "u_mm": -35.0, "v_mm": 12.0, "z_mm": 0.0}
    assert m["X9"] == {"body": "B", "u_mm": 1.0, "v_mm": 2.0, "z_mm": 3.0}
    assert d2.get("markers") == {k: dict(v) for k, v in DEFAULT_MARKERS.items()}


def test_sources_record_where_each_key_came_from(campaign):
    d1, d2, _ = load_trials(campaign, overrides={"mass_kg": 0.7, "vehicle": {"T_ss": 9.0}})
    src = d1.sources
    assert src["mass_kg"] == "override" and d1.get("mass_kg") == 0.7
    assert src["vehicle.T_ss"] == "override" and d1.vehicle["T_ss"] == 9.0
    assert src["vehicle.C_B"].startswith("sidecar:") and src["impact_velocity_mps"].startswith("sidecar:")
    assert src["motor_angle_deg"].startswith("campaign:") and src["water_level_mm"] == "default"
    assert src["kind"].startswith("directory:") and src["markers.W1"].startswith("sidecar:")
    assert d2.sources["vehicle.C_B"].startswith("campaign:")


def test_kind_precedence_sidecar_over_directory(tmp_path):
    (tmp_path / "impact").mkdir()
    f = tmp_path / "impact" / "x.csv"
    f.write_text(THRUST)
    (tmp_path / "impact" / "x.toml").write_text('kind = "thrust"\n')
    t = load_trials(f)[0]
    assert t.kind == "thrust" and t.sources["kind"].startswith("sidecar:")
    assert load_trials(f, overrides={"kind": "impact"})[0].kind == "impact"


def test_kind_unknown_is_refused(tmp_path):
    f = tmp_path / "lonely.csv"
    f.write_text(THRUST)
    with pytest.raises(InputError, match=r"lonely\.csv: trial kind unknown.*takeoff/, impact/ or thrust/"):
        load_trials(f)
    assert resolve_config(f, require_kind=False).kind is None


@pytest.mark.parametrize("text,match", [
    ('colour = "red"\n', r"x\.toml: key 'colour': unknown key"),
    ('mass_kg = "heavy"\n', r"key 'mass_kg': found 'heavy' \(str\), expected a positive number"),
    ("mass_kg = -1\n", r"key 'mass_kg'.*expected a positive number"),
    ("motor_angle_deg = true\n", r"key 'motor_angle_deg'.*\(bool\), expected a number"),
    ('kind = "landing"\n', r"key 'kind'.*expected 'takeoff' or 'impact' or 'thrust'"),
    ('decel_axis = "up"\n', r"key 'decel_axis'.*expected a signed axis"),
    ('nose = "round"\n', r"key 'nose'.*'wedge' or 'cone'"),
    ('[vehicle]\nT_ss = "fast"\n', r"key 'vehicle\.T_ss'.*expected a number"),
    ('[markers.W1]\nbody = "Q"\n', r"key 'markers\.W1\.body'"),
    ('[markers.W1]\ncolour = 1\n', r"key 'markers\.W1\.colour': unknown key"),
    ('[markers.NEW]\nbody = "W"\n', r"markers\.NEW.*u_mm, v_mm, z_mm"),
    ("notes = 3\n", r"key 'notes'.*expected a string"),
    ("mass_kg = \n", r"invalid TOML"),
])
def test_sidecar_schema_errors(tmp_path, text, match):
    (tmp_path / "impact").mkdir()
    f = tmp_path / "impact" / "x.csv"
    f.write_text(ACCEL)
    (tmp_path / "impact" / "x.toml").write_text(text)
    with pytest.raises(SchemaError, match=match) as info:
        load_trials(f)
    assert "x.toml" in str(info.value)
    assert pickle.loads(pickle.dumps(info.value)).message == info.value.message


def test_campaign_toml_schema_error_names_the_campaign_file(campaign):
    (campaign / "campaign.toml").write_text("bogus = 1\n")
    with pytest.raises(SchemaError, match=r"campaign\.toml: key 'bogus'"):
        load_trials(campaign)


def test_on_error_collect_continues(campaign):
    (campaign / "impact" / "bad.csv").write_text("t_s,a_x [g],a_y [g],a_z [g]\n0,0,0,1\n0.1,abc,0,1\n")
    with pytest.raises(SuwaveError):
        load_trials(campaign)
    trials, failures = load_trials(campaign, on_error="collect")
    assert [t.name for t in trials] == ["d1", "d2", "s1"]
    assert len(failures) == 1 and failures[0][0].name == "bad.csv"
    assert "line 3, column 'a_x [g]'" in str(failures[0][1])


def test_non_data_files_are_skipped(campaign):
    names = [p.name for p in iter_data_files(campaign)]
    assert names == ["d1.csv", "d2.csv", "s1.csv"]


def test_sidecar_feeds_ingester_options(tmp_path):
    (tmp_path / "impact").mkdir()
    f = tmp_path / "impact" / "r.csv"
    f.write_text("a_x [g],a_y [g],a_z [g]\n" + "0,0,1\n" * 5)
    (tmp_path / "impact" / "r.toml").write_text("sample_rate_hz = 200\n")
    t = load_trials(f)[0]
    assert t.recording.table("accel").t_s[1] == pytest.approx(0.005)


def test_validate_converts_ints_and_documents_every_key():
    out = validate({"mass_kg": 1, "motor_angle_deg": -5}, "s.toml")
    assert out == {"mass_kg": 1.0, "motor_angle_deg": -5.0} and all(isinstance(v, float) for v in out.values())
    for key in ("kind", "notes", "motor_angle_deg", "t_command_s", "water_level_mm", "subject", "wing_topic",
                "body_topic", "decel_axis", "impact_velocity_mps", "drop_height_m", "mass_kg", "e_m", "phi_deg",
                "nose", "cone_half_angle_deg", "format", "sample_rate_hz", "accel_range_g", "thrust_capacity_N"):
        assert key in SCHEMA and SCHEMA[key][1]


def test_trial_is_frozen(campaign):
    t = load_trials(campaign)[0]
    with pytest.raises(Exception):
        t.kind = "thrust"  # type: ignore[misc]
    assert t.to_dict()["config"]["mass_kg"] == 0.6


def test_trial_and_recording_pickle(campaign):
    import pickle

    t = load_trials(campaign)[0]
    u = pickle.loads(pickle.dumps(t))
    assert (u.name, u.kind, u.path, dict(u.vehicle), dict(u.sources)) == (t.name, t.kind, t.path, dict(t.vehicle),
                                                                         dict(t.sources))
    assert u.get("markers") == t.get("markers") and u.recording.defects == t.recording.defects
    assert (u.recording.table("accel").columns["a_x"] == t.recording.table("accel").columns["a_x"]).all()
    with pytest.raises(TypeError):
        u.config["mass_kg"] = 1.0  # still read-only after the round trip


def test_one_key_through_every_level(tmp_path):
    root = tmp_path / "c"
    (root / "impact").mkdir(parents=True)
    f = root / "impact" / "d.csv"
    f.write_text(ACCEL)
    assert resolve_config(f).config["mass_kg"] == 0.584  # docs/model.md default
    (root / "campaign.toml").write_text("mass_kg = 0.6\n")
    assert resolve_config(f).config["mass_kg"] == 0.6
    (root / "impact" / "d.toml").write_text("mass_kg = 0.65\n")
    res = resolve_config(f)
    assert res.config["mass_kg"] == 0.65 and res.sidecar == root / "impact" / "d.toml"
    res = resolve_config(f, {"mass_kg": 0.7})
    assert res.config["mass_kg"] == 0.7 and res.sources["mass_kg"] == "override"
    with pytest.raises(SchemaError, match=r"overrides: key 'mass_kg'"):
        resolve_config(f, {"mass_kg": "x"})


def test_sidecar_format_key_forces_the_ingester(tmp_path):
    (tmp_path / "thrust").mkdir()
    f = tmp_path / "thrust" / "s.dat"
    f.write_text(THRUST)
    (tmp_path / "thrust" / "s.toml").write_text('format = "accel_csv"\n')
    with pytest.raises(SuwaveError, match="expected accelerometer columns"):
        load_trials(f)
    (tmp_path / "thrust" / "s.toml").write_text('format = "thrust_stand"\n')
    assert load_trials(f)[0].recording.format == "thrust_stand"
