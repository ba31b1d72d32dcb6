"""At-sea, robustness and sizing studies: aggregation by hand, a short end-to-end run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.plant.params import PAPER
from finroll.studies.at_sea import aggregate, needed_scale, sizing_configs


def _row(controller, rms, status="ok", **kw):
    base = {
        "controller": controller,
        "status": status,
        "rms_roll_ss_deg": rms,
        "max_roll_deg": 3 * rms,
        "roll_reduction_pct": 10.0,
        "msi_pct": 1.0,
    }
    return {**base, **kw}


def test_aggregate_mean_std_and_criterion():
    rows = [
        _row("pid", 5.0),
        _row("pid", 7.0),
        _row("pid", 6.5),
        _row("pid", 99.0, "failed"),
        _row("lqr", 5.5),
        _row("lqr", 5.9),
    ]
    out = {e["controller"]: e for e in aggregate(rows, ("controller",))}
    assert out["pid"]["rms_roll_ss_deg_mean"] == pytest.approx(np.mean([5.0, 7.0, 6.5]))
    assert out["pid"]["rms_roll_ss_deg_std"] == pytest.approx(np.std([5.0, 7.0, 6.5], ddof=1))
    assert out["pid"]["failed"] == 1 and out["pid"]["runs"] == 4
    assert out["pid"]["bounded"] is False  # a failed run is not bounded
    assert out["pid"]["nordforsk_pass"] is False  # mean 18.5 / 3 = 6.17 deg > 6 deg
    assert out["lqr"]["nordforsk_pass"] is True and out["lqr"]["bounded"] is True


def test_criterion_is_six_degrees_on_the_mean():
    (e,) = aggregate([_row("a", 5.9), _row("a", 6.05)], ("controller",))
    assert e["nordforsk_pass"] is True  # mean 5.975
    (e,) = aggregate([_row("a", 5.9), _row("a", 6.2)], ("controller",))
    assert e["nordforsk_pass"] is False  # mean 6.05


def test_needed_scale():
    sizing = [{"fin_scale": k, "controller": "pid", "nordforsk_pass": k >= 4} for k in (8, 1, 4, 2)]
    sizing += [{"fin_scale": k, "controller": "lqr", "nordforsk_pass": False} for k in (1, 8)]
    assert needed_scale(sizing) == {"pid": 4, "lqr": math.inf}


def test_sizing_scales_model_and_truth_fins():
    cfgs = sizing_configs(["pid"], scales=(1.0, 3.0), seeds=1, duration=60.0, transient=10.0)
    for k, cfg in cfgs.items():
        assert cfg.base.controller_params().fin_area == pytest.approx(PAPER.fin_area * k)
        assert cfg.base.truth_params().fin_area == pytest.approx(PAPER.fin_area * k)


def test_at_sea_cli_end_to_end(tmp_path):
    out = tmp_path / "sea"
    args = [
        "at-sea",
        "--out",
        str(out),
        "--controllers",
        "passive,lqr",
        "--seeds",
        "2",
        "--duration",
        "120",
        "--samples",
        "2",
        "--workers",
        "0",
        "--no-progress",
    ]
    assert main(args) == 0
    text = (out / "report.md").read_text()
    for heading in ("At sea", "Robustness", "Fin sizing"):
        assert heading in text
    assert (out / "report.html").read_text().count("data:image/png;base64,") == 3
    csv_lines = (out / "at-sea.csv").read_text().strip().splitlines()
    assert len(csv_lines) == 1 + 4 * 2  # 4 sea states x 2 controllers
    assert main(args) == 0  # resumed: nothing to run, same report


def test_sizing_campaigns_keep_the_hull_damping_of_the_fin_presets():
    """at-sea's sizing ships are the fin presets' ships: area scaled, hull kp of the x1 split
    (a bigger fin adds its own flow damping to the same hull)."""
    import dataclasses

    from finroll.plant.fin_presets import paper_consistent_fins
    from finroll.studies.at_sea import sizing_configs

    for k, cfg in sizing_configs(["passive"], [1.0, 8.0], seeds=1, duration=200.0).items():
        truth = cfg.base.resolve().truth
        want = paper_consistent_fins(k)
        assert dataclasses.replace(truth, name=want.name) == want


def test_at_sea_longest_first_gives_the_same_tables(tmp_path):
    """Issue 24: one run per work unit, started longest first by a measured cost, changes
    the order of the work and nothing else (the same rows, to the last bit)."""
    from finroll.studies.at_sea import run_studies

    kw = {"seeds": 1, "duration": 40.0, "studies": ["at-sea"], "workers": 0, "progress": False}
    plain = run_studies(tmp_path / "plain", ["pid", "lqr"], **kw)
    ordered = run_studies(tmp_path / "ordered", ["pid", "lqr"], run_cost={"lqr": 2.0}, **kw)
    # json.dumps writes each float by its shortest repr, so equal text is equal to the last
    # bit; it also compares the NaN spreads of a single seed, which == on dicts cannot
    assert json.dumps(plain["at-sea"], sort_keys=True) == json.dumps(
        ordered["at-sea"], sort_keys=True
    )
