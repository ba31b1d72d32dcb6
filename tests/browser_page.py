"""Headless Chromium for the tests (Playwright driving the system's Chromium).

``chromium_page()`` opens a page of a given size and records every request and page error;
the tests skip with the reason when Playwright or Chromium is missing (the README's test
command installs both: ``bash tools/install_browser.sh``).
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Iterator
from typing import Any

import pytest

#: Flags of a quiet, offline-friendly headless Chromium (no background traffic of its own).
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium_path() -> str:
    """The system Chromium, or a skip naming how to install it."""
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    pytest.skip("chromium is not installed (bash tools/install_browser.sh: apt-get chromium)")


@contextlib.contextmanager
def chromium_page(width: int = 1400, height: int = 900) -> Iterator[tuple[Any, dict]]:
    """``(page, seen)``: a Playwright page and ``seen["requests"]``, ``seen["errors"]``."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    path = chromium_path()
    seen: dict[str, list[str]] = {"requests": [], "errors": []}
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=path, args=FLAGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            page.on("request", lambda r: seen["requests"].append(r.url))
            page.on("pageerror", lambda e: seen["errors"].append(str(e)))
            yield page, seen
        finally:
            browser.close()


def remote(requests: list[str]) -> list[str]:
    """The requests that would leave this machine (not file:, data:, about: or blob:)."""
    return [u for u in requests if not u.startswith(("file:", "data:", "about:", "blob:"))]
