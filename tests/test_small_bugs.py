"""Issue 25, small bugs: each one that was reported, checked as a user meets it."""

from __future__ import annotations

import numpy as np
import pytest

from finroll.cli.main import main


def test_an_svg_plot_is_svg_and_a_pdf_is_pdf(tmp_path):
    svg, pdf = tmp_path / "x.svg", tmp_path / "x.pdf"
    argv = ["run", "--scenario", "paper", "--controller", "pid"]
    assert main([*argv, "--plot", str(svg)]) == 0
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text
    assert main([*argv, "--plot", str(pdf)]) == 0
    assert pdf.read_bytes().startswith(b"%PDF")


def test_a_plot_of_an_unknown_format_is_a_usage_error_before_the_run(tmp_path, capsys):
    argv = ["run", "--scenario", "paper", "--controller", "pid", "--plot", str(tmp_path / "x.gif")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and ".png, .svg, .pdf" in err
    assert not (tmp_path / "x.gif").exists()


def test_run_help_names_module_class(capsys):
    assert main(["run", "--help"]) == 0
    assert "package.module:Class" in capsys.readouterr().out


def test_the_description_and_the_duration_are_two_sentences():
    from finroll.report.comparison import comparison_document
    from finroll.scenario import load_scenario
    from finroll.simulation.comparison import run_comparison

    sc = load_scenario("ss6").replace(duration=30.0, transient=10.0)
    assert sc.description.endswith("30 min")
    doc = comparison_document(run_comparison(sc, ["pid"]))
    first = next(b for b in doc.blocks if b.kind == "paragraph").text
    assert "30 min. Duration 30 s" in first and "30 min Duration" not in first


def test_one_wave_seed_is_singular():
    from finroll.report.at_sea import _record_note
    from finroll.report.document import Document

    doc = Document("t")
    settings = {
        "roll_wn_rad_s": 0.42,
        "roll_zeta": 0.13,
        "record_s": 100.0,
        "duration_s": 120.0,
        "transient_s": 20.0,
    }
    _record_note(doc, settings, 1, "wave seeds")
    _record_note(doc, settings, 2, "wave seeds")
    texts = " ".join(b.text for b in doc.blocks if b.kind == "paragraph")
    assert "rests on 1 wave seed of 120 s" in texts and "1 wave seeds" not in texts
    assert "rests on 2 wave seeds of 120 s" in texts


def _region(feasible):
    from finroll.controllers.lmi.feasibility import FeasibilityRegion

    n_p, n_phi = feasible.shape
    gamma = np.where(feasible, 1.0 + np.arange(feasible.size).reshape(feasible.shape), np.nan)
    return FeasibilityRegion(
        np.linspace(-0.5, 0.5, n_phi),
        np.linspace(-0.2, 0.2, n_p),
        0.0,
        feasible,
        gamma,
        np.full(feasible.shape, "optimal"),
        np.eye(4) * 1e-3,
        0.01,
        feasible.size,
        0.0,
    )


@pytest.mark.parametrize(
    ("feasible", "labels"),
    [
        (np.ones((3, 4), bool), ["feasible"]),
        (np.zeros((3, 4), bool), ["infeasible"]),
        (np.eye(3, 4, dtype=bool), ["infeasible", "feasible"]),
    ],
)
def test_the_feasibility_legend_names_only_what_the_map_shows(feasible, labels):
    import matplotlib.pyplot as plt

    from finroll.controllers.lmi.feasibility import plot_feasibility_region

    ax = plot_feasibility_region(_region(feasible))
    assert [t.get_text() for t in ax.get_legend().get_texts()] == labels
    plt.close(ax.figure)


def test_tuned_toml_is_exact_toml_for_any_string():
    """tomli-w, not JSON's escapes: an emoji was written as a JSON surrogate pair
    (\\ud83d\\ude00), which TOML does not allow; a dotted or quoted name, a control
    character and an inline table round-trip."""
    import tomllib

    from finroll.report.tune import tuned_toml

    tuned = {
        'my.ctrl "x"': {"weights": "wave 😀 file\x7f.toml", "rho": 0.25, "N": 20},
        "lqr": {"weights": {"Q": [1.0, 0.1, 0.1], "R": 0.5}, "preview": True},
    }
    text = tuned_toml(tuned, "a header\nof two lines")
    assert text.startswith("# a header\n# of two lines\n")
    assert tomllib.loads(text)["controllers"] == tuned
    assert "\\ud83d" not in text
    with pytest.raises(ValueError, match=r"lqr\.rho = nan is not a finite number"):
        tuned_toml({"lqr": {"rho": float("nan")}})
