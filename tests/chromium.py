"""Headless Chromium for the page tests (Debian's ``chromium``, driven by Playwright).

``.ci/run`` installs Chromium when it is missing and sets ``DRIFTLESS_REQUIRE_BROWSER=1``, so in CI
a missing browser fails the tests; elsewhere they are skipped with the reason.
"""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager

import numpy as np
import pytest

FLAGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-quic"]


def chromium_path() -> str:
    """The Chromium executable, or skip (fail where ``DRIFTLESS_REQUIRE_BROWSER`` is set)."""
    path = os.environ.get("DRIFTLESS_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        msg = "headless Chromium is not installed (Debian: apt-get install chromium; .ci/run installs it)"
        if os.environ.get("DRIFTLESS_REQUIRE_BROWSER"):
            pytest.fail(msg)
        pytest.skip(msg)
    return path


@contextmanager
def browser_page(width: int = 1280, height: int = 720):
    """A fresh Chromium page and the list its JavaScript errors are appended to.

    Yields:
        (page, errors): uncaught exceptions and console errors, as strings.
    """
    sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright
    exe = chromium_path()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
            page.on("console", lambda m: errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
            yield page, errors
        finally:
            browser.close()


def image(path) -> np.ndarray:
    """A screenshot as an (h, w, 3) float array in [0, 1]."""
    from PIL import Image
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=float) / 255.0
