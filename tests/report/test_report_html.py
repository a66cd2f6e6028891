"""The HTML report: escaping of data strings, self-containment, summary content; headless Chromium check."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "pipeline"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from pipeline_fakes import FakeSteps, make_campaign, write_drop, write_pipeline  # noqa: E402

from browser import embed_all, need_browser, open_page  # noqa: E402

from suwave_analysis.pipeline import run_pipeline  # noqa: E402
from suwave_analysis.report.html import render_report  # noqa: E402

distributed = pytest.importorskip("distributed")
EVIL = "<script>alert('x')</script>"


@pytest.fixture(scope="module")
def evil_report(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("evil")
    camp = make_campaign(root, n=2, notes="campaign " + EVIL.replace("'", ""))
    f = write_drop(camp / "impact" / "drop<script>x.csv", seed=5)
    f.with_suffix(".toml").write_text(f'notes = "{EVIL}"\n', encoding="utf-8")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0") \
            as cluster, distributed.Client(cluster) as client, FakeSteps(figures=True):
        res = run_pipeline(write_pipeline(root), out=root / "out", client=client, static="png")
    assert res.exit_code == 0, res.failures
    return res.index_html


def test_strings_from_the_data_are_escaped(evil_report: Path) -> None:
    page = evil_report.read_text(encoding="utf-8")
    assert "<script>alert" not in page and "drop<script>" not in page
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in page  # the note, shown as text
    assert "drop&lt;script&gt;x" in page  # the file name
    assert "fake pooled figure &lt;fig&gt;" in page  # a figure title
    assert "</script><b>" not in page and "\\u003c/script\\u003e\\u003cb\\u003ex" in page  # figure JSON
    assert len(re.findall(r"<script>", page)) == 3  # only the report's own inline scripts (head, Bokeh, embed)


def test_the_report_is_self_contained_and_tells_the_story(evil_report: Path) -> None:
    page = evil_report.read_text(encoding="utf-8")
    markup = re.sub(r"<script>.*?</script>", "", page, flags=re.S)  # Bokeh's code names a CDN it never loads
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//|file:)""", markup)
    assert "default-src 'none'" in page and "connect-src" not in page  # and the policy forbids any fetch
    assert "<img" not in markup and page.count('class="bkfig"') >= 3  # interactive figures, no images
    assert page.count("Bokeh={}") + page.count("Bokeh = {}") <= 1 and page.count('id="figdata-') >= 3
    assert "Content-Security-Policy" in page
    for text in ("What was fitted", "Where the base models fail", "Missing effects", "added_mass",
                 "the error falls by 79 %", "Provenance", "pipeline sha256", "base model"):
        assert text in page, text
    # the summary comes before the per-kind sections
    assert page.index('id="summary"') < page.index('id="impact"') < page.index('id="provenance"')


def test_static_figures_and_the_full_resolution_data_are_written(evil_report: Path) -> None:
    import pandas as pd

    out = evil_report.parent
    pngs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(pngs) >= 3 and all((out / "figures" / p).stat().st_size > 1000 for p in pngs)
    data = pd.read_parquet(out / "figure_data.parquet")
    assert {"figure", "panel", "series", "x", "y", "unit"} <= set(data.columns)
    assert (data.groupby(["figure", "panel", "series"]).size() == 50).all()  # every point, not decimated


def test_render_report_without_results_still_renders() -> None:
    page = render_report({"pipeline": {"name": "empty"}, "summary": {}, "steps": [], "trials": []})
    assert page.startswith("<!DOCTYPE html>") and "No diagnosis ran" in page and "No comparison ran" in page


@pytest.mark.browser
def test_the_report_renders_in_headless_chromium(evil_report: Path) -> None:
    need_browser()
    with open_page(evil_report) as (page, errors, _):
        state = embed_all(page)
        n = int(state["figuresTotal"])
        assert n >= 3  # fake figures of 2 trial fits + pooled fit + diagnosis
        assert state["figuresOk"] == str(n) and state["figuresLoaded"] == "true"
        assert state["scriptErrors"] == "" and errors == []
        assert "<script>alert" not in page.content()  # the injected note stayed text in the live DOM
