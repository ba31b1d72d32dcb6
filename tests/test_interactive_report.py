"""``finroll compare --figures html``: the interactive report in headless Chromium.

Offline (no request leaves the machine), zoomable (a dragged box narrows the time axis), the
values under the pointer are the runs' own (read back from the hover label against the
run's samples), and the fronts and the equal-effort table are linked both ways.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from browser_page import chromium_page, remote
from finroll.cli.main import main

pytest.importorskip(
    "plotly", reason='the interactive extra is not installed ("finroll[interactive]")'
)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("interactive")
    tune = ["tune", "--scenario", "paper", "--controllers", "pid,lqr", "--points", "3"]
    tune += ["--duration", "60", "--out", str(root / "tune"), "--workers", "0", "--no-progress"]
    assert main(tune) == 0
    out = root / "r"
    argv = ["compare", "--scenario", "paper", "--controllers", "pid,lqr", "--out", str(out)]
    argv += ["--fronts", str(root / "tune" / "tune.json"), "--figures", "html"]
    assert main(argv) == 0
    return out


def test_the_files_stay_static_and_the_page_is_self_contained(report):
    names = {p.name for p in report.iterdir()}
    assert {"report.md", "time_series.png", "roll_spectrum.png", "fronts.png"} <= names
    page = (report / "report.html").read_text()
    assert not re.search(r"<script[^>]+src=", page)  # every script inlined
    assert page.count('class="plotly-graph-div"') == 3


def test_offline_zoom_hover_and_linked_fronts(report):
    from finroll.simulation.comparison import run_comparison

    with chromium_page() as (page, seen):
        page.goto((report / "report.html").as_uri())
        page.wait_for_function("document.querySelectorAll('.js-plotly-plot').length == 3")
        assert remote(seen["requests"]) == [] and seen["errors"] == []

        # hover: one label with every run's value at the pointer's time
        ts = page.locator("#finroll-time-series .nsewdrag").first
        ts.scroll_into_view_if_needed()
        box = ts.bounding_box()
        page.mouse.move(box["x"] + 0.37 * box["width"], box["y"] + box["height"] / 2)
        page.wait_for_timeout(300)
        label = page.evaluate(
            "document.querySelector('#finroll-time-series .hoverlayer').textContent"
        )
        values = dict(re.findall(r"(passive|pid|lqr): (-?\d+\.\d{3}) deg", label))
        assert set(values) == {"passive", "pid", "lqr"}, label
        t_hover = float(re.match(r"\s*(\d+(?:\.\d+)?)", label).group(1))
        cmp = run_comparison("paper", ["pid", "lqr"])
        for name, shown in values.items():
            res = cmp.results()[name]
            k = int(np.argmin(np.abs(res.t - t_hover)))
            assert float(shown) == pytest.approx(np.degrees(res.x[k, 0]), abs=6e-4), name

        # zoom: drag a box over a fifth of the time axis
        full = page.evaluate("document.getElementById('finroll-time-series').layout.xaxis.range")
        page.mouse.move(box["x"] + 0.3 * box["width"], box["y"] + 10)
        page.mouse.down()
        page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + box["height"] - 10, steps=8)
        page.mouse.up()
        page.wait_for_timeout(300)
        zoomed = page.evaluate("document.getElementById('finroll-time-series').layout.xaxis.range")
        assert zoomed[1] - zoomed[0] == pytest.approx(0.2 * (full[1] - full[0]), rel=0.1)

        # linked: a table row selects its fronts, a click on a front selects its row
        page.click("#finroll-equal-effort tr[data-key='lqr']")
        state = page.evaluate(
            "(() => { const gd = document.getElementById('finroll-fronts');"
            " return [gd.dataset.selected, gd.data.map(t => [t.meta, t.opacity])]; })()"
        )
        assert state[0] == "lqr"
        assert all((o == 1.0) == (m == "lqr") for m, o in state[1])
        page.evaluate(
            "(() => { const gd = document.getElementById('finroll-fronts');"
            " const i = gd.data.findIndex(t => t.meta === 'pid');"
            " gd.emit('plotly_click', {points: [{data: gd.data[i]}]}); })()"
        )
        row = page.evaluate(
            "document.querySelector('#finroll-equal-effort tr.selected').dataset.key"
        )
        assert row == "pid"
    data = json.loads((report / "results.json").read_text())
    assert data["provenance"]["command"].endswith("--figures html")
