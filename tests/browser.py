"""Headless Chromium through playwright for the report tests (skipped cleanly when either is absent).

``open_page(path, width)`` yields a loaded page and the console errors collected so far;
``embed_all(page)`` embeds every lazy figure and waits until each rendered (or failed).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import time
from pathlib import Path
from typing import Iterator

import pytest

CHROMIUM = os.environ.get("SUWAVE_CHROMIUM") or shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
SHOTS = Path(os.environ.get("SUWAVE_SCREENSHOTS", Path(__file__).resolve().parents[1] / "reports" / "screenshots"))


def need_browser() -> None:
    """Skip the calling test when Chromium or playwright is not installed."""
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (.ci/system-deps installs it with apt-get)")
    pytest.importorskip("playwright.sync_api", reason="playwright is not installed (the test extra has it)")


@contextlib.contextmanager
def open_page(path: Path, width: int = 1280, height: int = 900) -> Iterator[tuple[object, list[str], float]]:
    """``(page, console errors, seconds to the load event)`` of a local HTML file."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda exc: errors.append(str(exc)))
            t0 = time.perf_counter()
            page.goto(path.resolve().as_uri(), wait_until="load")
            yield page, errors, time.perf_counter() - t0
        finally:
            browser.close()


def embed_all(page: object, timeout_ms: int = 120_000) -> dict[str, str]:
    """Embed every figure now and wait for the outcome; returns the body's ``data-*`` counters."""
    page.evaluate("window.suwaveEmbedAll && window.suwaveEmbedAll()")
    t_end = time.perf_counter() + timeout_ms / 1000.0
    while True:  # polled from here: the page's policy forbids the eval behind page.wait_for_function
        state = page.evaluate("Object.assign({}, document.body.dataset)")
        if state.get("figuresLoaded") != "pending" or time.perf_counter() > t_end:
            return state
        page.wait_for_timeout(200)


def shot(page: object, name: str) -> Path:
    """A full-page screenshot under :data:`SHOTS` (``$SUWAVE_SCREENSHOTS``, default reports/screenshots)."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    path = SHOTS / f"{name}.png"
    page.screenshot(path=str(path), full_page=False)
    print(f"screenshot: {path}")
    return path
