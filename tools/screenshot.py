"""The first screen of a report (or any page) as a PNG, in headless Chromium.

    python tools/screenshot.py PAGE.html OUT.png [--width 1400] [--height 900] [--full] [--wait-ms]

What a reader sees on opening the page: the window's size is the screen (``--full``: the
whole page). Playwright drives the system's Chromium (``bash tools/install_browser.sh``),
which loads nothing from another host: the page is opened as a file, and a request that
would leave the machine is reported on stderr.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--width", type=int, default=1400)
    parser.add_argument("--height", type=int, default=900)
    parser.add_argument("--full", action="store_true", help="the whole page, not the screen")
    parser.add_argument("--wait-ms", type=int, default=1500, help="time to settle (MathJax)")
    args = parser.parse_args(argv)
    browser_path = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser_path is None:
        print("screenshot: no chromium (bash tools/install_browser.sh)", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=browser_path, args=FLAGS)
        page = browser.new_page(viewport={"width": args.width, "height": args.height})
        remote: list[str] = []
        page.on(
            "request",
            lambda r: (
                remote.append(r.url)
                if not r.url.startswith(("file:", "data:", "about:", "blob:"))
                else None
            ),
        )
        page.goto(args.page.resolve().as_uri())
        page.wait_for_timeout(args.wait_ms)
        page.screenshot(path=str(args.out), full_page=args.full)
        browser.close()
    for url in remote:
        print(f"screenshot: the page asked for {url}", file=sys.stderr)
    return 1 if remote else 0


if __name__ == "__main__":
    sys.exit(main())
