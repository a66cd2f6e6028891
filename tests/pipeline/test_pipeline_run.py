"""The pipeline runner on fake steps: outputs, cache, failures, ordering, atomicity, scheduler address."""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path

import pandas as pd
import pytest

from pipeline_fakes import EVENTS, FakeSteps, make_campaign, write_drop, write_pipeline
from suwave_analysis.errors import FitError, PipelineError, SchemaError
from suwave_analysis.pipeline import Step, run_pipeline
from suwave_analysis.pipeline.cache import atomic_write
from suwave_analysis.report import catalogue

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") \
            as cluster, distributed.Client(cluster) as c:
        yield c


def test_run_writes_report_results_and_params(tmp_path: Path, client) -> None:
    make_campaign(tmp_path)
    pipe = write_pipeline(tmp_path)
    with FakeSteps():
        res = run_pipeline(pipe, out=tmp_path / "reports" / "fake", client=client)
    out = tmp_path / "reports" / "fake"
    assert res.exit_code == 0 and res.failures == []
    for name in ("index.html", "results.json", "params.csv"):
        assert (out / name).is_file()
    doc = json.loads((out / "results.json").read_text())
    assert [t["name"] for t in doc["trials"]] == ["drop0", "drop1", "drop2"]
    assert all(t["kind"] == "impact" and t["status"] == "ok" for t in doc["trials"])
    assert doc["trials"][1]["notes"] == "drop 1"
    kinds = sorted((s["step"], s["scope"]) for s in doc["steps"])
    assert kinds == [("diagnose", "pooled")] + [("fit", "pooled")] + [("fit", "trial")] * 3
    assert doc["provenance"]["pipeline_sha256"] == res.results["pipeline"]["sha256"]
    roles = {Path(p["path"]).name: p["role"] for p in doc["provenance"]["inputs"]}
    assert roles["drop0.csv"] == "data" and roles["drop0.toml"] == "sidecar" and roles["campaign.toml"] == "sidecar"
    assert all(len(p["sha256"]) == 64 for p in doc["provenance"]["inputs"])
    summ = doc["summary"]
    assert summ["missing_effects"][0]["missing_effect"] == "added_mass"
    assert summ["missing_effects"][0]["reduction_pct"] == pytest.approx(79.0)
    assert summ["failing"][0]["phase"] == "peak"
    params = pd.read_csv(out / "params.csv")
    pooled = params[(params.scope == "pooled") & (params.param == "C_V")]
    assert float(pooled.value.iloc[0]) == 50.0 and float(pooled.ci95_hi.iloc[0]) == 51.0
    assert set(params[params.scope == "trial"].trial) == {"drop0", "drop1", "drop2"}
    assert "added_mass.mu_a" in set(params.param)
    # the catalogue got one part for this run
    cat = catalogue.read(tmp_path / "reports" / "catalogue.parquet")
    assert set(cat.run_id) == {doc["run"]["id"]} and len(cat) == len(params)


def test_rerun_uses_the_cache_until_inputs_or_settings_change(tmp_path: Path, client) -> None:
    camp = make_campaign(tmp_path)
    pipe = write_pipeline(tmp_path)
    out = tmp_path / "out"
    with FakeSteps():
        first = run_pipeline(pipe, out=out, client=client)
        assert first.results["run"]["cache"] == {"hits": 0, "misses": 5}
        EVENTS.clear()
        again = run_pipeline(pipe, out=out, client=client)
        assert again.results["run"]["cache"] == {"hits": 5, "misses": 0}
        assert EVENTS == []  # nothing was recomputed (nor even read)
        assert again.results["summary"]["counts"]["steps_cached"] == 5
        assert again.params.drop(columns=[]).equals(first.params)
        forced = run_pipeline(pipe, out=out, client=client, force=True)
        assert forced.results["run"]["cache"] == {"hits": 0, "misses": 5}
        # a changed sidecar re-runs that trial and the pooled steps of its campaign only
        (camp / "impact" / "drop1.toml").write_text('notes = "re-measured"\nimpact_velocity_mps = 3.1\n')
        EVENTS.clear()
        changed = run_pipeline(pipe, out=out, client=client)
        assert changed.results["run"]["cache"] == {"hits": 2, "misses": 3}
        assert sorted(w for what, w, _ in EVENTS if what == "trial") == ["drop1"]
        # changed step settings re-run every step they apply to
        pipe.write_text(pipe.read_text().replace("[impact.fit]", "[impact.fit]\noptions = {seed = 3}"))
        assert run_pipeline(pipe, out=out, client=client).results["run"]["cache"]["misses"] == 4


def test_a_failing_trial_is_reported_and_the_rest_completes(tmp_path: Path, client) -> None:
    camp = make_campaign(tmp_path)
    write_drop(camp / "impact" / "drop_bad.csv", seed=9)  # the fake fit refuses it with a FitError
    (camp / "impact" / "garbage.csv").write_bytes(b"\x00\x01binary garbage\xff" * 10)  # cannot be read
    with FakeSteps():
        res = run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out", client=client)
    assert res.exit_code == 1
    fails = {(f["step"], f["trial"]): f["error"] for f in res.failures}
    assert fails[("fit", "drop_bad")]["type"] == "FitError"
    assert "no water entry" in fails[("fit", "drop_bad")]["message"]
    assert "garbage.csv" in fails[("load", "garbage")]["message"]
    status = {t["name"]: t["status"] for t in res.results["trials"]}
    assert status == {"drop0": "ok", "drop1": "ok", "drop2": "ok", "drop_bad": "failed", "garbage": "failed"}
    pooled = [s for s in res.results["steps"] if s["scope"] == "pooled" and s["step"] == "fit"][0]
    assert pooled["status"] == "ok" and "drop_bad" in pooled["trials"] and "garbage" not in pooled["trials"]
    html = res.index_html.read_text()
    assert "FitError" in html and "no water entry" in html
    # failures are not cached: the rerun tries them again
    with FakeSteps():
        again = run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out", client=client)
    assert again.results["run"]["cache"]["misses"] == 1


def test_pooled_steps_run_after_the_per_trial_tasks(tmp_path: Path, client) -> None:
    make_campaign(tmp_path, n=4)
    pipe = write_pipeline(tmp_path, body="[impact.fit.options]\nsleep_s = 0.05\n")
    with FakeSteps():
        run_pipeline(pipe, out=tmp_path / "out", client=client)
    last_trial = max(t for what, _, t in EVENTS if what == "trial")
    first_pooled = min(t for what, _, t in EVENTS if what in ("pooled", "diagnose"))
    assert sum(what == "trial" for what, _, _ in EVENTS) == 4
    assert first_pooled > last_trial


def test_an_interrupted_run_leaves_no_report_that_looks_complete(tmp_path: Path, client, monkeypatch) -> None:
    make_campaign(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "index.html").write_text("<html>an old report</html>")
    import suwave_analysis.pipeline.run as run_mod

    def boom(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(run_mod, "render_report", boom)
    with FakeSteps(), pytest.raises(KeyboardInterrupt):
        run_pipeline(write_pipeline(tmp_path), out=out, client=client)
    assert not (out / "index.html").exists()
    assert (out / "results.json").exists()
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path: Path, monkeypatch) -> None:
    target = atomic_write(tmp_path / "r.json", "old")
    def fail(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        atomic_write(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_a_step_whose_module_is_missing_is_skipped_with_the_reason(tmp_path: Path, client) -> None:
    make_campaign(tmp_path, n=1)
    missing = Step("impact", "compare", trial=lambda t, s: None, requires=("suwave_analysis.no_such_module",))
    pipe = write_pipeline(tmp_path, body="[impact.compare]\n")
    with FakeSteps(extra=[missing]):
        res = run_pipeline(pipe, out=tmp_path / "out", client=client)
    skipped = [s for s in res.results["steps"] if s["status"] == "skipped"]
    assert len(skipped) == 1 and "no_such_module" in skipped[0]["error"]["message"]
    assert res.exit_code == 0


def test_same_results_through_a_tcp_scheduler_with_worker_processes(tmp_path: Path) -> None:
    make_campaign(tmp_path)
    pipe = write_pipeline(tmp_path)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, protocol="tcp://",
                                  dashboard_address=":0") as cluster, FakeSteps():
        assert cluster.scheduler_address.startswith("tcp://")
        res = run_pipeline(pipe, out=tmp_path / "out", scheduler=cluster.scheduler_address)
    assert res.results["run"]["scheduler"] == cluster.scheduler_address
    assert res.exit_code == 0 and len(res.results["steps"]) == 5


def test_no_data_is_a_pipeline_error(tmp_path: Path) -> None:
    (tmp_path / "camp").mkdir()
    (tmp_path / "camp" / "README.md").write_text("notes only")
    with pytest.raises(PipelineError, match="found no data files"):
        run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out")


@pytest.mark.slow
def test_an_unreachable_scheduler_is_a_pipeline_error(tmp_path: Path) -> None:
    make_campaign(tmp_path)
    with pytest.raises(PipelineError, match="cannot connect"):
        run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    with pytest.raises(PipelineError, match="notaurl: cannot connect"):  # not an address at all
        run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out", scheduler="notaurl")


def test_step_errors_pickle_for_workers() -> None:
    err = FitError("drop1.csv: no water entry", trial="drop1")
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is FitError and back.trial == "drop1" and str(back) == str(err)
    s = SchemaError("p.toml", "impact.fit.x", found="unknown key 'x'", expected="one of ...")
    assert str(pickle.loads(pickle.dumps(s))) == str(s)


def test_the_progress_bar_counts_every_task(tmp_path: Path, client, capsys) -> None:
    make_campaign(tmp_path, n=2)
    with FakeSteps():
        res = run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out", client=client, progress=True)
    err = capsys.readouterr().err
    assert res.exit_code == 0
    assert "4/4" in err  # 2 trial tasks + pooled fit + diagnosis


def test_records_a_library_result_lists_as_failures_are_reported(tmp_path: Path, client) -> None:
    camp = make_campaign(tmp_path, n=1)
    write_drop(camp / "impact" / "drop_nofit.csv", seed=3)
    write_drop(camp / "impact" / "drop_partial.csv", seed=4)
    with FakeSteps():
        res = run_pipeline(write_pipeline(tmp_path), out=tmp_path / "out", client=client)
    assert res.exit_code == 1
    by_trial = {f["trial"]: f for f in res.failures}
    assert by_trial["drop_nofit"]["error"]["message"] == "drop_nofit: no free fall found"
    assert by_trial["drop_partial"]["partial"] and "record ends" in by_trial["drop_partial"]["error"]["message"]
    status = {t["name"]: t["status"] for t in res.results["trials"]}
    assert status == {"drop0": "ok", "drop_nofit": "failed", "drop_partial": "ok"}
    assert "record ends 0.1 s after the command" in res.index_html.read_text()


def test_a_pipeline_names_a_flight_log_and_segment_selectors(tmp_path: Path, client) -> None:
    from suwave_analysis.synth.flight import make_dive_log

    make_dive_log(tmp_path / "dives.bin", "dataflash", 4, seed=7)
    pipe = tmp_path / "p.toml"
    pipe.write_text('[pipeline]\nname = "flight"\n[inputs]\npaths = ["dives.bin#impact2-3"]\n[impact.fit]\n',
                    encoding="utf-8")
    with FakeSteps():
        res = run_pipeline(pipe, out=tmp_path / "out", client=client)
    assert res.exit_code == 0 and res.failures == []
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert [t["name"] for t in doc["trials"]] == ["dives#impact2", "dives#impact3"]
    assert all(t["kind"] == "impact" and t["status"] == "ok" for t in doc["trials"])
    assert [Path(p["path"]).name for p in doc["provenance"]["inputs"] if p["role"] == "data"] == ["dives.bin"]
