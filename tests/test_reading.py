"""Issue 25 item 1: the comparison report says on its first screen what it shows.

The fin-authority bound on any sea is checked against its closed form and against the runs
it bounds; the first screen names the lack of authority on ``ss6`` (and the sized presets),
not on ``ss6-fins4``, and explains the agreement of lqr and mpc-qp with the fin-limit time
the test finds in the run itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.plant.params import preset as get_preset
from finroll.report.comparison import comparison_document, write_comparison_report
from finroll.scenario import load_scenario
from finroll.simulation.authority import (
    any_sea_bound_pct,
    authority_bound,
    fin_authority,
    roll_response_peak,
)
from finroll.simulation.comparison import run_comparison


@pytest.mark.parametrize("preset", ["paper-printed", "paper-consistent"])
def test_the_roll_response_peak_is_the_second_order_resonance(preset):
    ship = get_preset(preset)
    k, zeta = ship.Delta * ship.c1, ship.damping_ratio
    closed_form = 1.0 / (k * 2.0 * zeta * math.sqrt(1.0 - zeta**2))
    assert roll_response_peak(ship) == pytest.approx(closed_form, rel=1e-6)


@pytest.fixture(scope="module")
def ss6_short():
    sc = load_scenario("ss6").replace(duration=400.0, transient=60.0)
    return run_comparison(sc, ["pid", "phase-lead", "lqr", "mpc-qp"])


def test_no_run_beats_the_any_sea_bound(ss6_short):
    cmp = ss6_short
    bound = authority_bound(cmp.resolved, cmp.reference)
    assert bound is not None and bound.kind == "any sea"
    # independent: the passive std after the transient, the fin moment, the peak gain
    ref = cmp.reference
    std = float(np.std(ref.x[ref.t >= 60.0 - 1e-9, 0]))
    m_fin = fin_authority(cmp.resolved.truth, 1.0)["fin_moment_N_m"]
    expected = 100.0 * roll_response_peak(cmp.resolved.truth) * m_fin / std
    assert bound.bound_pct == pytest.approx(expected, rel=1e-12)
    assert any_sea_bound_pct(cmp.resolved.truth, std) == pytest.approx(expected, rel=1e-12)
    for name, run in cmp.runs.items():
        assert run.metrics["roll_reduction_pct"] < bound.bound_pct, name
    assert bound.bound_pct < 25.0  # ss6: the fins cannot take a quarter of the roll off


def _first_at_limit(result):
    sat = result.limits.alpha_sat
    hits = [t for t, a in zip(result.t, result.x[:, 2], strict=True) if abs(a) >= sat * (1 - 1e-6)]
    return hits[0] if hits else None


def test_the_first_screen_says_the_fins_lack_authority_and_why_lqr_is_mpc(ss6_short, tmp_path):
    doc = comparison_document(ss6_short)
    lead = " ".join(doc.lead)
    assert "lack the authority" in lead and "ss6-fins4" in lead and "ss6-fins8" in lead
    assert "pid (" in lead and "phase-lead (" in lead  # at the fin limit much of the time
    assert "lqr and mpc-qp agree" in lead and "first move is the LQR gain" in lead
    first = _first_at_limit(ss6_short.runs["mpc-qp"].result)
    assert first is not None and f"first at t = {first:g} s" in lead
    write_comparison_report(ss6_short, tmp_path)
    page = (tmp_path / "report.html").read_text()
    # before the table of contents: on the first screen
    assert page.index("lack the authority") < page.index('<nav class="toc"')
    md = (tmp_path / "report.md").read_text()
    assert md.index("lack the authority") < md.index("**Contents**")


def test_sized_fins_have_authority_and_no_such_warning():
    sc = load_scenario("ss6-fins4").replace(duration=300.0, transient=60.0)
    cmp = run_comparison(sc, ["lqr"])
    bound = authority_bound(cmp.resolved, cmp.reference)
    assert bound is not None and bound.bound_pct > 50.0
    lead = " ".join(comparison_document(cmp).lead)
    assert "Fin authority" in lead and "lack the authority" not in lead


def test_every_word_of_the_summary_is_in_the_glossary_and_the_docs_page():
    """Item 4: the jargon of the Summary table has a glossary entry; docs/glossary.md is
    the report's glossary."""
    from pathlib import Path

    from finroll.report.comparison import SUMMARY_COLUMNS
    from finroll.report.glossary import GLOSSARY, glossary_markdown

    jargon = {
        "max alpha_e [deg]": "alpha_e",
        "stall share": "stall share",
        "at fin limit [%]": "at fin limit",
        "at rate limit [%]": "at rate limit",
        "step p50 [ms]": "step p50, step p95",
        "step p95 [ms]": "step p50, step p95",
        "solver p50 [ms]": "solver p50",
        "deadline misses": "deadline misses",
        "failed steps": "failed steps",
        "roll reduction [%]": "roll reduction (RR)",
        "RMS roll after transient [deg]": "after transient",
    }
    titles = {t for _, t in SUMMARY_COLUMNS}
    assert set(jargon) <= titles
    assert {"rho", "Bryson", "stopped_early"} | set(jargon.values()) <= set(GLOSSARY)
    page = (Path(__file__).resolve().parents[1] / "docs" / "glossary.md").read_text()
    assert page.endswith(glossary_markdown())


def test_the_report_ends_with_its_glossary(ss6_short, tmp_path):
    write_comparison_report(ss6_short, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "## Glossary" in md and "- alpha_e: the effective angle of attack" in md
    assert md.rindex("## ") == md.index("## Glossary")  # the last section
