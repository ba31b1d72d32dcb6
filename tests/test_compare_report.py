"""`finroll compare` and `finroll run`: the report, its data, failures kept apart, determinism."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.controllers.base import ControllerBase, StepResult
from finroll.controllers.registry import REGISTRY, ControllerSpec
from finroll.report.comparison import write_comparison_report
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.simulation.metrics import compute_metrics


@pytest.fixture(scope="module")
def short_paper():
    return load_scenario("paper").replace(duration=60.0, transient=20.0)


def test_compare_writes_every_file(tmp_path, capsys):
    out = tmp_path / "r"
    assert (
        main(
            [
                "compare",
                "--scenario",
                "paper",
                "--controllers",
                "passive,pid,lqr",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    names = {p.name for p in out.iterdir()}
    expected = {
        "report.md",
        "report.html",
        "metrics.csv",
        "results.json",
        "time_series.png",
        "step_times.png",
        "wave_moment.png",
    }
    assert expected <= names
    assert not [n for n in names if n.startswith(".staging")]  # nothing half-written left
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 5  # self-contained
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [r["controller"] for r in rows] == ["passive", "pid", "lqr"]
    data = json.loads((out / "results.json").read_text())
    pid = next(c for c in data["controllers"] if c["controller"] == "pid")
    # the report's numbers are the metrics of a fresh run of the same scenario
    again = run_comparison("paper", ["pid"])
    assert pid["metrics"]["rms_roll_ss_deg"] == again.runs["pid"].metrics["rms_roll_ss_deg"]


def test_same_scenario_and_seed_give_bit_identical_metrics():
    sc = load_scenario("ss5").replace(duration=200.0, transient=50.0)
    a = run_comparison(sc, ["pid", "lqr"])
    b = run_comparison(sc, ["pid", "lqr"])
    for name in ("pid", "lqr"):
        assert a.runs[name].metrics == b.runs[name].metrics
    assert np.array_equal(a.runs["pid"].result.tau_d, a.runs["lqr"].result.tau_d)


def test_passive_is_the_reference(short_paper):
    cmp = run_comparison(short_paper, ["pid"])
    assert "passive" not in cmp.runs
    direct = compute_metrics(cmp.runs["pid"].result, reference=cmp.reference)
    assert cmp.runs["pid"].metrics == direct
    std_p = np.std(cmp.reference.x[cmp.reference.t >= 20.0 - 1e-9, 0])
    std_c = np.std(cmp.runs["pid"].result.x[cmp.runs["pid"].result.t >= 20.0 - 1e-9, 0])
    assert cmp.runs["pid"].metrics["roll_reduction_pct"] == pytest.approx(
        100 * (1 - std_c / std_p), rel=1e-12
    )


class _Exploding(ControllerBase):
    name = "exploding"

    def __init__(self, problem, **options):
        super().__init__(problem)
        self.k = 0

    def reset(self, x0, t0=0.0):
        super().reset(x0, t0)
        self.k = 0

    def _step(self, x, t):
        self.k += 1
        if self.k > 10:
            raise RuntimeError("solver exploded")
        return StepResult(u=0.0)


def test_a_failing_controller_does_not_lose_the_others(tmp_path, short_paper, monkeypatch):
    monkeypatch.setitem(
        REGISTRY,
        "exploding",
        ControllerSpec("exploding", f"{__name__}:_Exploding", "raises after 10 steps"),
    )
    cmp = run_comparison(short_paper, ["pid", "exploding", "lqr"])
    assert "solver exploded" in cmp.runs["exploding"].error
    assert cmp.runs["exploding"].result.n_steps == 10
    assert cmp.runs["pid"].error is None and math.isfinite(cmp.runs["lqr"].metrics["rms_roll_deg"])
    write_comparison_report(cmp, tmp_path)
    assert "solver exploded" in (tmp_path / "report.md").read_text()


def test_run_json_has_the_documented_keys(tmp_path):
    out = tmp_path / "run.json"
    assert (
        main(
            [
                "run",
                "--scenario",
                "paper",
                "--controller",
                "lqr",
                "--json",
                str(out),
                "--plot",
                str(tmp_path / "roll.png"),
            ]
        )
        == 0
    )
    data = json.loads(out.read_text())
    for key in (
        "max_roll_deg",
        "max_rate_deg_s",
        "rms_roll_deg",
        "rms_roll_ss_deg",
        "max_fin_deg",
        "max_alpha_e_deg",
        "roll_reduction_pct",
        "stall_fraction",
        "failed_steps",
    ):
        assert math.isfinite(data["metrics"][key])
    for key in (
        "step_wall_ms_p50",
        "step_wall_ms_p95",
        "step_wall_ms_max",
        "solver_ms_p50",
        "deadline_misses",
    ):
        assert key in data["timing"]
    assert data["scenario"] == "paper" and data["controller"] == "lqr"
    assert (tmp_path / "roll.png").stat().st_size > 10_000


def test_unknown_controller_is_a_usage_error(capsys, tmp_path):
    assert (
        main(
            [
                "compare",
                "--scenario",
                "paper",
                "--controllers",
                "passive,lqrr",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "did you mean 'lqr'" in capsys.readouterr().err


def test_report_shows_lmi_feasibility_when_rmpc_runs(tmp_path, short_paper):
    from finroll.controllers.lmi.feasibility import largest_feasible_w

    cmp = run_comparison(short_paper, ["rmpc-lmi"])
    names = {p.name for p in write_comparison_report(cmp, tmp_path)}
    assert "feasibility.png" in names
    lw = largest_feasible_w(short_paper.x0, short_paper.control_problem(), rtol=1e-2)
    assert f"up to w = {lw.w:.4g}" in (tmp_path / "report.md").read_text()


def test_compare_writes_svg_figures_on_request(tmp_path):
    """``--figures svg``: the same figures as SVG files, embedded as SVG in the HTML."""
    out = tmp_path / "r"
    argv = ["compare", "--scenario", "paper", "--controllers", "pid", "--out", str(out)]
    assert main([*argv, "--figures", "svg"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"time_series.svg", "step_times.svg", "wave_moment.svg"} <= names
    assert not [n for n in names if n.endswith(".png")]
    html = (out / "report.html").read_text()
    assert html.count("data:image/svg+xml;base64,") == 5
    assert (out / "time_series.svg").read_text().lstrip().startswith("<?xml")
