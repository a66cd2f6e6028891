"""The interactive report in headless Chromium: figures render, no console errors, linked zoom, phones, escaping."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from browser import embed_all, need_browser, open_page, shot  # noqa: E402

from suwave_analysis.report.html import render_report  # noqa: E402
from suwave_analysis.report.specs import figure_spec, panel, series  # noqa: E402

EVIL = "</script><img src=x onerror=alert(1)>"

pytestmark = pytest.mark.browser


def _results() -> dict:
    long_name = "a_parameter_with_a_very_long_name_that_would_overflow_a_phone_" * 2
    return {"pipeline": {"name": "browser", "title": f"browser test {EVIL}"},
            "trials": [{"name": f"t1{EVIL}", "kind": "impact", "file": f"/x/t1{EVIL}.csv", "steps": {"fit": "ok"}}],
            "steps": [{"kind": "impact", "step": "fit", "scope": "pooled", "trials": [f"t1{EVIL}"], "status": "ok",
                       "result": {"C_B": {"value": 0.6, "stderr": 0.01, "ci95": [0.58, 0.62]},
                                  long_name: {"value": 1.0, "stderr": 0.1}}}],
            "summary": {"counts": {"trials": 1}, "missing_effects": []}}


def _specs() -> list[dict]:
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 10.0, 20_000)  # long: decimated for display
    y = np.sin(t) + rng.normal(0, 0.05, t.size)
    linked = figure_spec("linked", f"two linked panels {EVIL}", [
        panel("a", "m/s^2", [series(f"measured {EVIL}", t, y, "dots"), series("model", t, np.sin(t))]),
        panel("residual", "m/s^2", [series("residual", t, y - np.sin(t))], bands=[{"y0": -0.05, "y1": 0.05}])])
    single = figure_spec("single", "one panel", [panel("depth", "m", [series("depth", t, np.cos(t))])])
    return [dict(s, kind="impact", step="fit", scope="pooled", trials=[f"t1{EVIL}"]) for s in (linked, single)]


@pytest.fixture(scope="module")
def page_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("browser") / "index.html"
    path.write_text(render_report(_results(), _specs()), encoding="utf-8")
    return path


def _ranges(page) -> list[list[list[float]]]:
    return page.evaluate("""Bokeh.documents.map(function(d){return d.roots()[0].children.map(function(c){
        return [c.x_range.start, c.x_range.end];});})""")


def test_every_figure_renders_without_console_errors_and_zoom_is_linked(page_path: Path) -> None:
    need_browser()
    with open_page(page_path) as (page, errors, _):
        state = embed_all(page)
        assert state["figuresTotal"] == "2" and state["figuresOk"] == "2" and state["figuresLoaded"] == "true"
        assert state["scriptErrors"] == "" and errors == []
        page.locator("#fig-linked").scroll_into_view_if_needed()
        before = _ranges(page)
        linked = next(r for r in before if len(r) == 2)
        canvas = page.locator("#fig-linked canvas").first.bounding_box()
        page.mouse.move(canvas["x"] + canvas["width"] * 0.5, canvas["y"] + canvas["height"] * 0.5)
        page.mouse.wheel(0, -400)  # wheel zoom on the first panel
        page.wait_for_timeout(500)
        after = next(r for r in _ranges(page) if len(r) == 2)
        assert after[0] != linked[0]  # the zoomed panel moved ...
        assert after[1] == after[0]  # ... and its linked partner follows exactly
        assert after[0][1] - after[0][0] < linked[0][1] - linked[0][0]
        shot(page, "browser_test_desktop")


def test_phone_width_has_no_horizontal_overflow(page_path: Path) -> None:
    need_browser()
    with open_page(page_path, width=390, height=844) as (page, errors, _):
        embed_all(page)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= 390, f"page is {width} px wide at a 390 px viewport"
        shot(page, "browser_test_phone")
        assert errors == []


def test_data_strings_stay_escaped_in_the_live_page(page_path: Path) -> None:
    need_browser()
    with open_page(page_path) as (page, _, _):
        embed_all(page)
        assert page.evaluate("document.querySelectorAll('img').length") == 0  # the injected <img> is text
        assert EVIL in page.evaluate("document.body.innerText")
        assert page.evaluate("document.title").endswith(EVIL)
