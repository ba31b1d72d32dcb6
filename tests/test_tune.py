"""``finroll tune``: knobs, the Pareto filter, the authority bound, the JSON, resume, held-out."""

from __future__ import annotations

import itertools
import json
import math
import tomllib

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.scenario import load_scenario
from finroll.simulation.authority import fin_authority, regular_sea_bound_pct
from finroll.studies.tuning import TuneSpec, at_effort, budget_point, pareto_front, run_tune
from finroll.studies.tuning.fronts import SE_KEYS
from finroll.studies.tuning.knobs import KNOBS
from finroll.studies.tuning.tune import _points

FRONT_KEYS = {
    "params",
    "roll_reduction_pct",
    "rms_fin_deg",
    "rms_fin_rate_deg_s",
    "time_at_angle_limit_pct",
    "stall_fraction",
}


def _pt(fin: float, rr: float) -> dict:
    return {"rms_fin_deg": fin, "roll_reduction_pct": rr}


def test_pareto_front_keeps_exactly_the_non_dominated_points():
    rng = np.random.default_rng(3)
    pts = [_pt(float(f), float(r)) for f, r in rng.uniform(0, 20, size=(60, 2))]
    front = pareto_front(pts)

    def dominated(p):  # by brute force: another point at most as much fin, strictly more RR
        return any(
            q["rms_fin_deg"] <= p["rms_fin_deg"]
            and q["roll_reduction_pct"] > p["roll_reduction_pct"]
            for q in pts
        )

    assert {(p["rms_fin_deg"], p["roll_reduction_pct"]) for p in front} == {
        (p["rms_fin_deg"], p["roll_reduction_pct"]) for p in pts if not dominated(p)
    }
    fins = [p["rms_fin_deg"] for p in front]
    rrs = [p["roll_reduction_pct"] for p in front]
    assert fins == sorted(fins) and all(b > a for a, b in itertools.pairwise(rrs))


def test_pareto_front_drops_nan_and_the_overdriven_tail():
    pts = [_pt(1, 5), _pt(2, 9), _pt(3, 8), _pt(math.nan, 50), _pt(4, math.nan)]
    assert pareto_front(pts) == [_pt(1, 5), _pt(2, 9)]


def test_reading_a_front_at_an_effort_and_a_budget():
    front = [_pt(1.0, 4.0), _pt(3.0, 10.0), _pt(5.0, 11.0)]
    assert at_effort(front, 2.0) == pytest.approx(7.0)
    assert at_effort(front, 4.5) == pytest.approx(10.75)
    assert at_effort(front, 0.5) is None and at_effort(front, 5.01) is None
    assert at_effort([], 1.0) is None
    assert budget_point(front, 3.5) == _pt(3.0, 10.0)
    assert budget_point(front, 0.9) is None


def test_knob_options_build_the_bryson_base_at_rho():
    from finroll.controllers.registry import make_controller

    problem = load_scenario("paper").resolve().problem
    knob = KNOBS["lqr"]
    assert knob.options(2.0) == {"weights": "bryson", "rho": 2.0}
    lqr = make_controller("lqr", problem, **knob.options(2.0))
    p_max = problem.params.natural_frequency * math.radians(1.0)  # omega_n x 1 deg
    assert np.diag(lqr.Q) == pytest.approx([0.0, 1.0 / p_max**2, 0.0], rel=1e-12)
    assert float(np.squeeze(lqr.R)) == pytest.approx(2.0 / problem.params.alpha_sat**2, rel=1e-12)
    assert KNOBS["pid"].options(0.5) == {"gain_scale": 0.5}


def test_grids_thin_over_the_whole_range():
    knob = KNOBS["lqr"]
    assert knob.grid(False, 3) == (knob.regular[0], knob.regular[5], knob.regular[-1])
    assert knob.grid(True) == knob.irregular and len(knob.regular) == 11


@pytest.mark.parametrize(
    ("preset", "paper_pct"), [("paper-printed", 26.79), ("paper-consistent", 2.747)]
)
def test_authority_bound_against_the_formula(preset, paper_pct):
    resolved = load_scenario("paper").replace(preset=preset).resolve()
    truth = resolved.truth
    tau0 = truth.Ixx * (2 * math.pi / 15.0) ** 2 * 0.10  # eq. (12): Ixx w^2 alpha0, beam sea
    expected = 400 / math.pi * fin_authority(truth, tau0)["fin_moment_N_m"] / tau0
    assert regular_sea_bound_pct(resolved) == pytest.approx(expected, rel=2e-3)
    assert regular_sea_bound_pct(resolved) == pytest.approx(paper_pct, abs=0.01)
    assert regular_sea_bound_pct(load_scenario("ss6").resolve()) is None


def test_a_point_with_a_failed_run_is_left_out_and_listed():
    ok = {k: 1.0 for k in FRONT_KEYS - {"params"}}
    rows = [
        {"controller": "lqr@rho=1", "status": "ok", **ok},
        {"controller": "lqr@rho=1", "status": "failed", "error_message": "boom"},
        {"controller": "lqr@rho=10", "status": "ok", **ok},
    ]
    failed: list[str] = []
    assert list(_points(rows, failed)) == ["lqr@rho=10"]
    assert failed == ["lqr@rho=1: 1 of 2 runs not ok (boom)"]


@pytest.fixture(scope="module")
def paper_tune(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune")
    args = ["tune", "--scenario", "paper", "--controllers", "mpc-qp,pid", "--points", "3"]
    args += ["--duration", "90", "--out", str(out), "--workers", "0", "--no-progress"]
    assert main([*args, "--json", str(out.parent / "fronts.json")]) == 0
    return out, args


def test_tune_json_layout_and_strict(paper_tune):
    out, _ = paper_tune
    data = json.loads((out.parent / "fronts.json").read_text())
    assert set(data) == {"scenario", "authority_bound_pct", "controllers"}
    assert data["scenario"] == "paper" and data["authority_bound_pct"] == pytest.approx(
        26.79, abs=0.01
    )
    assert set(data["controllers"]) == {"mpc-qp", "pid"}
    for name, entry in data["controllers"].items():
        keys = {"controller", "estimator", "options", "knob", "front", "best", "at_budget"}
        assert set(entry) == keys
        assert entry["controller"] == name and entry["estimator"] is None
        assert entry["at_budget"] is None  # no --budget-rms-fin-deg
        seed_keys = {"rms_roll_reduction_pct", "per_seed", *SE_KEYS.values()}
        assert entry["front"] and all(set(p) == FRONT_KEYS | seed_keys for p in entry["front"])
        assert FRONT_KEYS <= set(entry["best"])
        for p in entry["front"]:  # a regular sea: one deterministic run per point
            assert p["roll_reduction_se_pct"] is None and len(p["per_seed"]) == 1
    assert json.loads((out / "tune.json").read_text()) == data
    assert {"report.md", "report.html", "fronts.png", "tuned.toml", "train"} <= {
        p.name for p in out.iterdir()
    }


def test_front_is_monotone_and_best_is_its_top(paper_tune):
    out, _ = paper_tune
    data = json.loads((out / "tune.json").read_text())
    for entry in data["controllers"].values():
        front = entry["front"]
        for a, b in itertools.pairwise(front):
            assert b["rms_fin_deg"] >= a["rms_fin_deg"]
            assert b["roll_reduction_pct"] >= a["roll_reduction_pct"] - 0.05  # solver tolerance
        best = entry["best"]
        assert best["roll_reduction_pct"] == max(p["roll_reduction_pct"] for p in front)
        bound = data["authority_bound_pct"]
        assert best["share_of_bound_pct"] == pytest.approx(100 * best["roll_reduction_pct"] / bound)
        assert best["roll_reduction_pct"] < bound  # nothing beats the authority bound


def test_tuned_toml_holds_the_best_points_options(paper_tune):
    out, _ = paper_tune
    data = json.loads((out / "tune.json").read_text())
    tuned = tomllib.loads((out / "tuned.toml").read_text())["controllers"]
    assert set(tuned) == {"mpc-qp", "pid"}
    for name, options in tuned.items():
        assert options == data["controllers"][name]["best"]["options"]
    from finroll.tuned import load_tuned  # what compare / at-sea --weights tuned.toml read

    assert load_tuned(out / "tuned.toml") == tuned


def test_resume_reuses_every_row(paper_tune, capsys):
    out, args = paper_tune
    before = (out / "tune.json").read_text()
    assert main(args) == 0
    assert "0 runs now, 6 reused" in capsys.readouterr().err
    assert (out / "tune.json").read_text() == before


def test_budget_picks_the_best_point_within_it(tmp_path, paper_tune):
    out, args = paper_tune
    data = json.loads((out / "tune.json").read_text())
    front = data["controllers"]["pid"]["front"]
    budget = (front[0]["rms_fin_deg"] + front[1]["rms_fin_deg"]) / 2
    assert (
        main([*args, "--budget-rms-fin-deg", f"{budget}", "--json", str(tmp_path / "b.json")]) == 0
    )
    at = json.loads((tmp_path / "b.json").read_text())["controllers"]["pid"]["at_budget"]
    assert at["params"] == front[0]["params"] and at["budget_rms_fin_deg"] == budget
    tuned = tomllib.loads((out / "tuned.toml").read_text())["controllers"]
    assert tuned["pid"] == at["options"]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--controllers", "passive"], "no effort knob"),
        (["--controllers", "lqq"], "unknown controller"),
        (["--seeds", "1-3"], "no wave seeds"),
        (["--seeds", "3-1"], "low-high"),
        (["--budget-rms-fin-deg", "-1"], "> 0"),
    ],
)
def test_usage_errors_are_one_line_exit_2(tmp_path, capsys, extra, needle):
    args = ["tune", "--scenario", "paper", "--controllers", "lqr", "--out", str(tmp_path / "o")]
    assert main([*args, *extra]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_held_out_seeds_stay_within_the_training_spread(tmp_path):
    spec = TuneSpec(
        "ss6", ("lqr",), seeds=(1, 2, 3), held_out_seeds=(11, 12, 13), duration_s=600.0, points=3
    )
    data = run_tune(spec, tmp_path, workers=0, progress=False).data
    assert data["authority_bound_pct"] is None  # no single wave amplitude in an irregular sea
    best = data["controllers"]["lqr"]["best"]
    train = best["training"]
    assert best["seeds"] == 3 and train["seeds"] == 3 and "held-out" in best["evaluated_on"]
    # two means of 3 seeds each: their difference has std sqrt(s1^2/3 + s2^2/3); 3 of those
    spread = math.sqrt(
        (train["roll_reduction_std_pct"] ** 2 + best["roll_reduction_std_pct"] ** 2) / 3
    )
    assert train["roll_reduction_std_pct"] > 0 and best["roll_reduction_std_pct"] > 0
    assert abs(best["roll_reduction_pct"] - train["roll_reduction_pct"]) <= 3 * spread
    assert best["roll_reduction_pct"] > 1.0  # it does reduce the roll on new waves


def test_task_runs_splits_a_point_over_work_units():
    from finroll.sweep import group_tasks, plan_runs, sweep_config_from_dict

    raw = {"campaign": {"base": "paper"}, "axes": {"controllers": ["passive", "pid", "lqr"]}}
    runs = plan_runs(sweep_config_from_dict(raw))
    (whole,) = group_tasks(runs)
    split = group_tasks(runs, task_runs=2)
    assert [len(t.runs) for t in split] == [2, 1]
    assert [k for t in split for k in t.keys] == list(whole.keys)
    assert {t.point for t in split} == {whole.point}
