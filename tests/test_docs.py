"""The docs site (issue 16, item 10): the tutorial notebook runs from top to bottom.

The site itself is built with ``mkdocs build --strict`` by the README's test command (and so
by ``.ci/run``); the notebook's stored outputs are what the site shows, so it is run here.
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="the docs extra is not installed")
nbclient = pytest.importorskip("nbclient", reason="the docs extra is not installed")
pytest.importorskip("ipykernel", reason="the docs extra is not installed")

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"


def _texts(nb) -> list[str]:
    """The text output of every code cell (none is exempt: the tune cell runs finroll tune)."""
    return [
        "".join(o.get("text", "") for o in c.get("outputs", []))
        for c in nb.cells
        if c.cell_type == "code"
    ]


@pytest.mark.slow
def test_the_tutorial_notebook_runs(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    stored = _texts(nb)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError, naming the cell, when one fails
    fresh = _texts(nb)
    # the python-control dlqr and finroll's lqr gain agree (asserted in the notebook itself)
    assert any("finroll lqr:" in text for text in fresh)
    # issue 25 item 6: the tune cell really runs finroll tune, no "not in this version"
    assert any("finroll tune: 6 runs now" in text for text in fresh)
    assert not any("not in this version" in text for text in fresh)
    assert (tmp_path / "tune-out" / "tuned.toml").is_file()
    # the text the site shows is what the notebook computes today, not stale outputs
    assert fresh == stored, (
        "docs/tutorial.ipynb has stale outputs: refresh them with "
        "jupyter nbconvert --to notebook --execute --inplace docs/tutorial.ipynb"
    )


REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The docs site built from another directory than the repository's (issue 25 item 6)."""
    import subprocess
    import sys

    pytest.importorskip("mkdocs", reason="the docs extra is not installed")
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    out = elsewhere / "site"
    config = ["-f", str(REPO / "mkdocs.yml"), "-d", str(out)]
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", *config],
        cwd=elsewhere,
        capture_output=True,
        text=True,
        env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return out


_REMOTE = (
    r"<(?:script|link|img|iframe|source|video|audio)\b[^>]*\b(?:src|href)\s*=\s*"
    r"[\"'](?:https?:)?//"
)


@pytest.mark.slow
def test_the_site_builds_anywhere_and_loads_nothing_remote(site):
    import re

    pages = list(site.rglob("*.html"))
    assert len(pages) > 20
    for page in pages:  # no script, style sheet, font or image from another host
        text = page.read_text(encoding="utf-8")
        assert not re.search(_REMOTE, text), page
        assert "fonts.googleapis" not in text and "fonts.gstatic" not in text, page
    for css in site.rglob("*.css"):
        assert not re.search(r"url\(\s*[\"']?(?:https?:)?//", css.read_text()), css
    assert (site / "assets" / "mathjax" / "MathJax.js").is_file()  # served locally
    physics = (site / "physics" / "index.html").read_text()
    assert physics.count('class="arithmatex"') >= 4  # equations, not code blocks


@pytest.mark.slow
def test_the_api_pages_list_the_public_api_only(site):
    simulation = (site / "api" / "simulation" / "index.html").read_text()
    assert 'id="finroll.simulation.delay.DelayedTruthStep"' in simulation
    assert "DelayedTruthStep.__call__" not in simulation  # a dunder is no API
    plant = (site / "api" / "plant" / "index.html").read_text()
    assert 'id="finroll.plant.sea.Preview.__call__"' not in plant
    # a module constant outside __all__ has no entry of its own
    assert 'id="finroll.simulation.metrics.NO_MOTION_RAD"' not in simulation


@pytest.mark.slow
def test_the_equations_render_offline_in_a_browser(site):
    """The physics page in headless Chromium: MathJax (from the site) typesets every
    equation and no request leaves the machine."""
    from browser_page import chromium_page, remote

    with chromium_page(1400, 900) as (page, seen):
        page.goto((site / "physics" / "index.html").as_uri())
        n = page.evaluate("document.querySelectorAll('.arithmatex').length")
        page.wait_for_function(
            f"document.querySelectorAll('.arithmatex .MathJax, .arithmatex .MathJax_Display')"
            f".length >= {n}",
            timeout=30000,
        )
        assert n >= 4 and remote(seen["requests"]) == [] and seen["errors"] == []
        assert page.evaluate("document.querySelectorAll('.MathJax_Error').length") == 0
        # at 1400 px no equation is wider than the content column (none clipped or scrolled)
        for name in ("physics", "paper", "seakeeping"):
            page.goto((site / name / "index.html").as_uri())
            page.wait_for_function(
                "document.querySelectorAll('div.arithmatex .MathJax_Display').length == "
                "document.querySelectorAll('div.arithmatex').length",
                timeout=30000,
            )
            widths = page.evaluate(
                "Array.from(document.querySelectorAll('div.arithmatex'))"
                ".map(d => d.scrollWidth - d.clientWidth)"
            )
            assert widths and max(widths) <= 1, (name, widths)
