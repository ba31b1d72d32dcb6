"""The rudder-roll study's comparisons (finroll.studies.rrd_compare) against hand-made
points, and a small study through the sweep engine and ``finroll rrd-study``."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.studies import rrd
from finroll.studies.rrd_compare import (
    combined_against_alone,
    equal_rudder_and_heading,
    front_value,
    pareto,
)


def _dominated(p, q, efforts) -> bool:
    """q dominates p (written out apart from the module's)."""
    ge = q["roll_reduction_pct"] >= p["roll_reduction_pct"] and all(q[e] <= p[e] for e in efforts)
    gt = q["roll_reduction_pct"] > p["roll_reduction_pct"] or any(q[e] < p[e] for e in efforts)
    return ge and gt


def test_pareto_keeps_exactly_the_points_nothing_dominates() -> None:
    rng = np.random.default_rng(0)
    efforts = ("rms_rudder_ss_deg", "rms_heading_error_ss_deg")
    pts = [
        {
            "roll_reduction_pct": float(r),
            "rms_rudder_ss_deg": float(a),
            "rms_heading_error_ss_deg": float(h),
        }
        for r, a, h in rng.uniform(0, 10, size=(40, 3))
    ]
    pts.append(
        {"roll_reduction_pct": math.nan, "rms_rudder_ss_deg": 0.0, "rms_heading_error_ss_deg": 0.0}
    )
    kept = pareto(pts, efforts)
    want = [p for p in pts[:-1] if not any(_dominated(p, q, efforts) for q in pts[:-1])]
    assert kept == want and 0 < len(kept) < 40


def _plane(rudder: float, heading: float) -> float:
    return 10.0 + 8.0 * math.log(rudder) - 3.0 * math.log(heading)


def test_equal_rudder_and_heading_reads_the_other_front_in_log_coordinates() -> None:
    """A roll reduction linear in (log rudder, log heading error) is interpolated exactly
    inside the other's hull; a point outside it has no match."""
    other = [
        {"rms_rudder_ss_deg": a, "rms_heading_error_ss_deg": h, "roll_reduction_pct": _plane(a, h)}
        for a, h in itertools.product((1.0, 2.0, 4.0, 8.0), (0.1, 0.3, 1.0))
    ]
    first = [
        {"rms_rudder_ss_deg": 3.0, "rms_heading_error_ss_deg": 0.2, "roll_reduction_pct": 30.0},
        {"rms_rudder_ss_deg": 5.0, "rms_heading_error_ss_deg": 0.5, "roll_reduction_pct": 20.0},
        {"rms_rudder_ss_deg": 20.0, "rms_heading_error_ss_deg": 0.5, "roll_reduction_pct": 50.0},
    ]
    out = equal_rudder_and_heading(first, other)
    assert out["n"] == 2 and out["wins"] == 1  # 30 > 23.6, 20 < 25.0
    diffs = [m["difference_pp"] for m in out["matches"]]
    want = [30.0 - _plane(3.0, 0.2), 20.0 - _plane(5.0, 0.5)]
    np.testing.assert_allclose(diffs, want, rtol=1e-12)
    assert out["mean_pp"] == pytest.approx(np.mean(want), rel=1e-12)
    assert math.isnan(equal_rudder_and_heading(first, other[:2])["mean_pp"])


def test_front_value_and_the_combined_comparison() -> None:
    """The upper envelope is linear between its points and undefined outside them; fins and
    rudder are compared with each alone at their own budgets."""
    rudder = [
        {"rms_rudder_ss_deg": 2.0, "roll_reduction_pct": 20.0},
        {"rms_rudder_ss_deg": 4.0, "roll_reduction_pct": 40.0},
        {"rms_rudder_ss_deg": 3.0, "roll_reduction_pct": 10.0},  # dominated
    ]
    fins = [
        {"rms_fin_deg": 1.0, "roll_reduction_pct": 10.0},
        {"rms_fin_deg": 3.0, "roll_reduction_pct": 30.0},
    ]
    assert front_value(rudder, "rms_rudder_ss_deg", 3.0) == pytest.approx(30.0)
    assert math.isnan(front_value(rudder, "rms_rudder_ss_deg", 5.0))
    combined = [
        {"rms_rudder_ss_deg": 3.0, "rms_fin_deg": 2.0, "roll_reduction_pct": 45.0},
        {"rms_rudder_ss_deg": 3.5, "rms_fin_deg": 1.0, "roll_reduction_pct": 30.0},
        {"rms_rudder_ss_deg": 9.0, "rms_fin_deg": 2.0, "roll_reduction_pct": 60.0},  # off the front
    ]
    out = combined_against_alone(combined, rudder, fins)
    assert out["n"] == 2 and out["beats_both"] == 1
    first, second = out["matches"]
    assert (first["rudder_alone_pct"], first["fins_alone_pct"]) == pytest.approx((30.0, 20.0))
    assert first["over_better_pp"] == pytest.approx(15.0)
    assert second["over_better_pp"] == pytest.approx(30.0 - 35.0)
    assert out["mean_pp_over_better"] == pytest.approx(5.0)


def test_a_small_study_through_the_cli(tmp_path, monkeypatch, capsys) -> None:
    """Three settings each of rrd-lq and rrd-mpc on the narrowband sea (200 s, one training
    and one held-out seed): every front point is a held-out run's value, the comparison is
    recomputed from the fronts, and rrd.json is strict JSON."""
    small = {
        "rrd-lq": [{"rho": r, "q_psi": q} for r, q in ((0.3, 1.0), (1.0, 10.0), (3.0, 1.0))],
        "rrd-mpc": [{"rho": r, "q_psi": q} for r, q in ((0.3, 1.0), (1.0, 10.0), (3.0, 1.0))],
    }
    monkeypatch.setattr(rrd, "GRIDS", small)
    out = tmp_path / "study"
    args = ["rrd-study", "--out", str(out), "--seas", "sn-narrowband", "--controllers"]
    args += ["rrd-lq,rrd-mpc", "--seeds", "1", "--held-out-seeds", "2", "--duration", "200"]
    assert main([*args, "--workers", "0", "--no-progress"]) == 0
    data = json.loads((out / "rrd.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    d = data["seas"]["sn-narrowband"]
    assert d["seeds"] == [1] and d["held_out_seeds"] == [2]
    assert set(d["fronts"]) == {"rrd-lq", "rrd-mpc"} and all(d["fronts"].values())
    for point in d["fronts"]["rrd-mpc"]:
        assert point["seeds"] == 1 and point["params"] in small["rrd-mpc"]
    if "mpc_vs_lq" in d:
        again = equal_rudder_and_heading(d["fronts"]["rrd-mpc"], d["fronts"]["rrd-lq"])
        assert again["n"] == d["mpc_vs_lq"]["n"]
    assert (out / "report.html").is_file() and "rrd-mpc" in (out / "report.md").read_text()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--seas", "ss6"], "not a container-ship scenario"),
        (["--controllers", "rrd-pid"], "choose from"),
        (["--seeds", "x"], "expected seeds"),
        (["--seeds", "1", "--held-out-seeds", "1"], "must not repeat a training seed"),
    ],
)
def test_rrd_study_usage_errors_are_one_line(tmp_path, capsys, extra, message) -> None:
    assert main(["rrd-study", "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_summarize_means_over_seeds_and_skips_null_metrics() -> None:
    """A metric null in one seed (the octave's peak on a narrow swell) is the mean of the
    others; null in all, NaN; the roll reduction's spread is the sample standard deviation."""
    from finroll.studies.rrd_compare import STUDY_METRICS, summarize

    rows = [dict.fromkeys(STUDY_METRICS, 1.0), dict.fromkeys(STUDY_METRICS, 3.0)]
    rows[0]["octave_sensitivity_peak"] = None
    rows[0]["speed_loss_pct"] = rows[1]["speed_loss_pct"] = None
    out = summarize(rows)
    assert out["roll_reduction_pct"] == 2.0 and out["seeds"] == 2
    assert out["roll_reduction_std_pct"] == pytest.approx(math.sqrt(2.0))
    assert out["octave_sensitivity_peak"] == 3.0 and math.isnan(out["speed_loss_pct"])


def test_the_paired_reading_removes_the_waves_both_fronts_share() -> None:
    """Seed by seed on a plane: the other front's roll reduction on seed s is the plane plus
    that sea's offset ``c_s`` (shared by both fronts: the same waves), the first's its own
    values plus ``c_s`` plus a small ``e_s``. The interpolation is exact on a plane, so
    ``d_s`` is known in closed form: the mean over the matches of (first - plane) plus
    ``e_s``; the paired SE is the spread of ``e_s`` alone, whatever the size of ``c_s``."""
    sea = {"11": -6.0, "12": 0.0, "13": 9.0}  # a sea-to-sea spread far above the difference
    own = {"11": 0.3, "12": -0.1, "13": 0.1}

    def point(a: float, h: float, rr: float, extra: dict[str, float]) -> dict:
        by_seed = {s: rr + c + extra.get(s, 0.0) for s, c in sea.items()}
        mean = float(np.mean(list(by_seed.values())))
        base = {"rms_rudder_ss_deg": a, "rms_heading_error_ss_deg": h}
        return {**base, "roll_reduction_pct": mean, "roll_reduction_by_seed_pct": by_seed}

    other = [
        point(a, h, _plane(a, h), {})
        for a, h in itertools.product((1.0, 2.0, 4.0, 8.0), (0.1, 0.3, 1.0))
    ]
    first = [point(3.0, 0.2, 30.0, own), point(5.0, 0.5, 20.0, own)]
    out = equal_rudder_and_heading(first, other)
    base = np.mean([30.0 - _plane(3.0, 0.2), 20.0 - _plane(5.0, 0.5)])
    want = {s: base + e for s, e in own.items()}
    np.testing.assert_allclose([out["by_seed_pp"][s] for s in sea], list(want.values()), rtol=1e-9)
    assert np.mean(list(out["by_seed_pp"].values())) == pytest.approx(out["mean_pp"], rel=1e-12)
    se = np.std(list(own.values()), ddof=1) / math.sqrt(3)
    assert out["paired_se_pp"] == pytest.approx(se, rel=1e-9)  # 0.12 pp, not the sea's 4.4
    # points without seeds (older studies) or on other seeds: no paired reading
    bare = [{k: v for k, v in p.items() if k != "roll_reduction_by_seed_pct"} for p in first]
    assert "paired_se_pp" not in equal_rudder_and_heading(bare, other)
    moved = [{**p, "roll_reduction_by_seed_pct": {"1": 0.0}} for p in first]
    assert "paired_se_pp" not in equal_rudder_and_heading(moved, other)


def test_summarize_keeps_each_seeds_roll_reduction() -> None:
    from finroll.studies.rrd_compare import STUDY_METRICS, summarize

    rows = [{**dict.fromkeys(STUDY_METRICS, float(s)), "seed": s} for s in (11, 12)]
    assert summarize(rows)["roll_reduction_by_seed_pct"] == {"11": 11.0, "12": 12.0}
    assert "roll_reduction_by_seed_pct" not in summarize([dict.fromkeys(STUDY_METRICS, 1.0)])
