"""The README's first command: `suwave run pipelines/default.toml --out <tmp>` on sample_logs/."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd
import pytest

from suwave_analysis.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from browser import embed_all, need_browser, open_page, shot  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def sample_run(tmp_path_factory) -> tuple[Path, int]:
    if not any(SAMPLE.glob("*/*.csv")):
        pytest.skip("sample_logs/ is not there (tools/make_sample_logs.py generates it)")
    out = tmp_path_factory.mktemp("sample") / "default"
    code = main(["run", str(ROOT / "pipelines" / "default.toml"), "--out", str(out), "--workers", "2",
                 "--no-progress"])
    return out, code


def test_the_sample_run_writes_the_report_results_and_params(sample_run) -> None:
    out, code = sample_run
    doc = json.loads((out / "results.json").read_text())
    assert code == (1 if doc["failures"] or doc["summary"]["flags"] else 0)
    assert not doc["summary"]["flags"]  # the sample data is clean: no fitted value may be flagged on it
    kinds = {t["kind"] for t in doc["trials"]}
    assert kinds == {"takeoff", "impact", "thrust", "righting"}
    n_files = sum(1 for p in SAMPLE.rglob("*") if p.is_file() and p.suffix in (".csv", ".mcap"))
    assert len(doc["trials"]) == n_files
    assert all(t["status"] == "ok" or t["error"] for t in doc["trials"])
    # every step the pipeline names produced an outcome for each trial / campaign
    steps = {(s["kind"], s["step"], s["scope"]) for s in doc["steps"]}
    for kind, step in [("thrust", "fit"), ("impact", "fit"), ("takeoff", "compare"), ("impact", "compare"),
                       ("righting", "compare")]:
        assert (kind, step, "trial") in steps
    for kind in ("thrust", "impact", "takeoff", "righting"):
        assert (kind, "diagnose", "pooled") in steps
    assert ("all", "validate", "pooled") in steps
    # provenance: every input file with its sha256
    files = {Path(p["path"]).name for p in doc["provenance"]["inputs"]}
    assert {"campaign.toml", "drop_01.csv", "drop_01.toml"} <= files
    params = pd.read_csv(out / "params.csv")
    assert {"kind", "param", "value", "stderr", "ci95_lo", "ci95_hi"} <= set(params.columns)
    thrust = params[(params.kind == "thrust") & (params.scope == "pooled") & (params.param == "T_ss_N")]
    assert len(thrust) == 1  # docs/model.md §1: the stand logs are simulated with T_ss = 8.5 N
    assert abs(float(thrust.value.iloc[0]) - 8.5) < 0.05
    per_log = params[(params.kind == "thrust") & (params.scope == "trial") & (params.param == "T_ss_N")]
    assert len(per_log) == len([t for t in doc["trials"] if t["kind"] == "thrust"])
    assert not (params.step == "validate").any()  # validation findings are not parameters
    page = (out / "index.html").read_text()
    assert "What was fitted" in page and "Provenance" in page
    assert (out.parent / "catalogue.parquet").is_dir()


def test_the_sample_report_tells_the_takeoff_story(sample_run) -> None:
    out, _ = sample_run
    doc = json.loads((out / "results.json").read_text())
    diag = [s for s in doc["steps"] if s["kind"] == "takeoff" and s["step"] == "diagnose"][0]
    assert diag["status"] == "ok", diag["error"]
    verdict = [v for v in doc["summary"]["missing_effects"] if v["kind"] == "takeoff"][0]
    assert verdict["missing_effect"] == "wing_aero"  # sample_logs/README.md: the hidden effect
    assert verdict["rmse_after"] < verdict["rmse_before"]
    # the drops and stand logs were simulated with the base models: nothing is missing there
    others = {v["kind"]: v["missing_effect"] for v in doc["summary"]["missing_effects"]
              if v["kind"] not in ("takeoff", "righting")}
    assert others == {"impact": None, "thrust": None}, others


def test_the_sample_righting_trials_are_compared_and_diagnosed(sample_run) -> None:
    """sample_logs/README.md: two righting trials (docs/model.md §8) of the same vehicle, with its wing_aero."""
    out, _ = sample_run
    doc = json.loads((out / "results.json").read_text())
    rig = sorted(t["name"] for t in doc["trials"] if t["kind"] == "righting")
    assert rig == ["righting_01", "righting_02"]
    assert all(t["status"] == "ok" and t["steps"] == {"compare": "ok"} for t in doc["trials"] if t["kind"] == "righting")
    cmp = {s["trials"][0]: s for s in doc["steps"] if s["kind"] == "righting" and s["step"] == "compare"}
    assert sorted(cmp) == rig and all(s["status"] == "ok" for s in cmp.values())
    diag = [s for s in doc["steps"] if s["kind"] == "righting" and s["step"] == "diagnose"]
    assert len(diag) == 1 and diag[0]["status"] == "ok" and sorted(diag[0]["trials"]) == rig
    verdict = [v for v in doc["summary"]["missing_effects"] if v["kind"] == "righting"][0]
    assert verdict["missing_effect"] == "wing_aero" and sorted(verdict["trials"]) == rig
    assert verdict["rmse_after"] < verdict["rmse_before"]
    page = (out / "index.html").read_text(encoding="utf-8")
    sec = page.index('id="righting"')
    assert sec < page.index('id="story-righting"') < page.index('class="bkfig" data-fig="righting-story-')
    assert page.index('data-fig="righting-story-') < page.index("The 2 trials and their steps", sec)
    assert 'data-fig="righting-compare-righting_01"' in page and 'data-fig="righting-compare-righting_02"' in page


def test_the_sample_campaign_passes_validation_with_its_markers_under_water(sample_run) -> None:
    """The clean sample run exits 0 and validate passes it: the submerged markers are gaps by design."""
    out, code = sample_run
    doc = json.loads((out / "results.json").read_text())
    assert code == 0
    (val,) = [s for s in doc["steps"] if s["step"] == "validate"]
    assert val["status"] == "ok" and val["result"]["passed"], [f for f in val["result"]["findings"]
                                                                if f["status"] == "fail"]
    gaps = {f["file"].rsplit("/", 1)[-1]: f for f in val["result"]["findings"]
            if f["check"] == "gaps" and f.get("details")}
    for name in ("righting_01.csv", "righting_02.csv"):  # B2 is under water for ~2/3 of each righting trial
        assert gaps[name]["status"] == "pass" and gaps[name]["value"] < 0.05
        assert gaps[name]["details"]["submerged_fraction"]["SUWAVE:B2"] > 0.5


def test_a_rerun_comes_from_the_cache(sample_run, tmp_path: Path) -> None:
    out, _ = sample_run
    code = main(["run", str(ROOT / "pipelines" / "default.toml"), "--out", str(out), "--workers", "1",
                 "--no-progress", "--json", str(tmp_path / "again.json")])
    doc = json.loads((tmp_path / "again.json").read_text())
    assert code in (0, 1)
    computed = [s for s in doc["steps"] if not s["cached"] and s["status"] == "ok" and s["step"] != "validate"]
    assert computed == []  # everything that succeeded before is reused


@pytest.mark.browser
def test_the_sample_report_renders_in_chromium(sample_run) -> None:
    """Budget (<= 6 MB, load <= 2 s), every figure renders, no console error; screenshots of the story."""
    need_browser()
    out, _ = sample_run
    index = out / "index.html"
    size = index.stat().st_size
    print(f"sample report: {size / 1e6:.2f} MB")
    assert size <= 6e6
    page_text = index.read_text(encoding="utf-8")
    take = page_text.index('id="takeoff"')
    assert take < page_text.index('id="story-takeoff"') < page_text.index('class="bkfig" data-fig="takeoff-story-')
    assert page_text.index('data-fig="takeoff-story-') < page_text.index("The 3 trials and their steps", take)
    for width, height, name in ((1280, 900, "sample_report_desktop"), (390, 844, "sample_report_phone")):
        with open_page(index, width, height) as (page, errors, load_s):
            print(f"{name}: load event after {load_s:.2f} s")
            assert load_s <= 2.0
            page.evaluate("document.getElementById('takeoff').scrollIntoView()")  # the section at the top
            page.wait_for_selector("#story-takeoff .bkfig[data-rendered]", timeout=60_000)
            page.wait_for_timeout(300)
            fold = page.evaluate("""(function(){var f=document.querySelector('#story-takeoff .bkfig');
                return f.getBoundingClientRect().top;})()""")
            assert fold < height  # the story's picture starts above the fold of the takeoff section
            shot(page, f"{name}_takeoff_story")
            state = embed_all(page)
            assert state["figuresOk"] == state["figuresTotal"] and int(state["figuresTotal"]) >= 10
            assert state["scriptErrors"] == "" and errors == []
            assert page.evaluate("document.documentElement.scrollWidth") <= width