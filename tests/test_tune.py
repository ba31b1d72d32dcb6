"""``finroll tune``: knobs, the Pareto filter, the authority bound, the JSON, resume, held-out."""

from __future__ import annotations

import itertools
import json
import math
import shlex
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
    assert set(data) == {"scenario", "authority_bound_pct", "controllers", "provenance"}
    prov = data["provenance"]  # issue 25 item 5: version, command, seeds, chosen options
    assert prov["command"].startswith("finroll tune ") and prov["finroll_version"]
    assert prov["seeds"] == {"training": [1, 2, 3], "held_out": [11, 12, 13]}
    assert set(prov["controllers"]) == {"mpc-qp", "pid"}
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
    before = json.loads((out / "tune.json").read_text())
    assert main(args) == 0
    assert "0 runs now, 6 reused" in capsys.readouterr().err
    after = json.loads((out / "tune.json").read_text())
    # the same numbers; the provenance names the new command line (this one has no --json)
    assert after.pop("provenance")["command"] == shlex.join(["finroll", *args])
    before.pop("provenance")
    assert after == before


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


# Issue 19, item 3: seed ranges are counted, never listed, before the run cap --------------------
def test_a_seed_range_of_billions_costs_nothing_to_parse():
    import tracemalloc

    from finroll.cli.tune import seed_list

    tracemalloc.start()
    seeds = seed_list("1-3000000000,3000000005")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert len(seeds) == 3_000_000_001 and peak < 100_000  # bytes: ranges, not a list
    assert seeds[0] == 1 and seeds[-1] == 3_000_000_005 and seeds[2_999_999_999] == 3_000_000_000
    assert list(seed_list("4,1-3")) == [4, 1, 2, 3]


@pytest.mark.parametrize(
    ("text", "seed"),
    [("1-5,5", 5), ("5,1-5", 5), ("1-5,1", 1), ("1-10,20-30,3-4", 3), ("7,7", 7), ("0-0,0", 0)],
)
def test_a_seed_given_twice_is_named_wherever_it_is(text, seed):
    import argparse

    from finroll.cli.tune import seed_list

    with pytest.raises(argparse.ArgumentTypeError, match=f"seed {seed} appears twice"):
        seed_list(text)


@pytest.mark.parametrize(
    ("train", "held", "common"),
    [
        ((1, 2, 3), (3, 4), [3]),
        ((1, 2, 3), (0, 1), [1]),
        ((5,), (5,), [5]),
        ((1, 9), (9, 1), [1, 9]),
    ],
)
def test_held_out_seeds_overlapping_in_a_single_seed_are_refused(tmp_path, train, held, common):
    from finroll.errors import FinrollError

    spec = TuneSpec("ss6", ("lqr",), seeds=train, held_out_seeds=held, points=2)
    shown = ", ".join(map(str, common))
    with pytest.raises(FinrollError, match=rf"{len(common)} seed\(s\) also in --seeds \({shown}\)"):
        run_tune(spec, tmp_path / "o", workers=0, progress=False)
    assert not (tmp_path / "o" / "train").exists()


@pytest.mark.parametrize(
    ("extra", "seeds", "flag"),
    [
        (["--seeds", "1-3000000000"], 3_000_000_000, "--seeds"),
        (["--seeds", "1-30000000"], 30_000_000, "--seeds"),
        (["--held-out-seeds", "20-9000019"], 9_000_000, "--held-out-seeds"),
        (["--seeds", "1-60000", "--points", "2"], 60_000, "--seeds"),
    ],
)
def test_the_run_cap_counts_knob_points_and_names_tune_flags(
    tmp_path, capsys, monkeypatch, extra, seeds, flag
):
    import finroll.studies.tuning.tune as tune

    def planned(*args, **kwargs):
        raise AssertionError("a campaign was built before the cap was checked")

    monkeypatch.setattr(tune, "sweep_config_from_dict", planned)
    args = ["tune", "--scenario", "ss6", "--controllers", "lqr,pid", "--out", str(tmp_path / "o")]
    assert main([*args, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    thin = int(extra[-1]) if "--points" in extra else None
    points = sum(len(KNOBS[n].grid(True, thin)) for n in ("lqr", "pid"))  # the grids' own size
    runs = f"{points * seeds:,} training" if flag == "--seeds" else f"up to {points * seeds:,}"
    needle = f"{flag}: {runs} "
    assert (
        len(err) == 1 and needle in err[0] and f"({points} knob points x {seeds:,} seeds)" in err[0]
    )
    assert "--max-runs" not in err[0] and "controllers" not in err[0]  # flags tune has
    assert "--points" in err[0] and "--seeds" in err[0]
    assert not (tmp_path / "o").exists()


# Issue 19, item 6: what the tune module's mutants changed unseen --------------------------------
@pytest.mark.parametrize("status", ["capsized", "diverged", "failed"])
def test_a_point_with_a_capsized_or_diverged_run_is_no_front_point(status):
    ok = {k: 1.0 for k in FRONT_KEYS - {"params"}}
    rows = [
        {"controller": "lqr@rho=1", "status": "ok", **ok},
        {"controller": "lqr@rho=1", "status": status, **{k: float("nan") for k in ok}},
        {"controller": "lqr@rho=10", "status": "ok", **ok},
    ]
    failed: list[str] = []
    assert list(_points(rows, failed)) == ["lqr@rho=10"]
    assert failed == [f"lqr@rho=1: 1 of 2 runs not ok ({status})"]


def test_the_spreads_are_sample_standard_deviations():
    import statistics

    from finroll.studies.tuning.fronts import FRONT_METRICS, summarize_point

    rr, fin = [10.0, 12.0, 17.0, 13.0], [2.0, 2.5, 3.5, 3.0]
    rows = [
        {**{k: 0.5 for k in FRONT_METRICS}, "roll_reduction_pct": a, "rms_fin_deg": b}
        for a, b in zip(rr, fin, strict=True)
    ]
    point = summarize_point(rows)
    assert point["roll_reduction_std_pct"] == pytest.approx(statistics.stdev(rr), rel=1e-12)
    assert point["rms_fin_std_deg"] == pytest.approx(statistics.stdev(fin), rel=1e-12)
    assert point["roll_reduction_pct"] == pytest.approx(statistics.fmean(rr), rel=1e-12)
    assert point["seeds"] == 4
    one = summarize_point(rows[:1])
    assert one["roll_reduction_std_pct"] == 0.0 and one["rms_fin_std_deg"] == 0.0  # not NaN


# Issue 19, item 8: an unreachable budget is said (exit 1), no tuned.toml that --weights rejects
def test_an_unreachable_budget_exits_1_and_writes_no_unreadable_tuned_toml(paper_tune, capsys):
    from finroll.tuned import load_tuned

    out, args = paper_tune
    capsys.readouterr()
    assert main([*args, "--budget-rms-fin-deg", "1e-6"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    over = [line for line in err if "over the budget" in line]
    assert len(over) == 2 and all("no point of its front within" in line for line in over), err
    assert not (out / "tuned.toml").exists()  # never a file that --weights would reject
    data = json.loads((out / "tune.json").read_text())
    assert all(e["at_budget"] is None for e in data["controllers"].values())
    # within reach again: tuned.toml is back, and --weights reads it
    assert main(args) == 0
    assert set(load_tuned(out / "tuned.toml")) == {"mpc-qp", "pid"}


def test_a_budget_only_one_controller_meets_leaves_the_other_out(paper_tune, capsys):
    from finroll.tuned import load_tuned

    out, args = paper_tune
    data = json.loads((out / "tune.json").read_text())
    least = {n: min(p["rms_fin_deg"] for p in e["front"]) for n, e in data["controllers"].items()}
    low, high = sorted(least, key=least.get)
    if least[low] == least[high]:
        pytest.skip("both fronts start at the same RMS fin angle")
    budget = (least[low] + least[high]) / 2
    capsys.readouterr()
    assert main([*args, "--budget-rms-fin-deg", f"{budget}"]) == 1
    err = capsys.readouterr().err
    assert f"over the budget: {high}: no point" in err and f"{low}:" not in err.split("over")[-1]
    assert set(load_tuned(out / "tuned.toml")) == {low}
    assert main(args) == 0  # as it was for the other tests


# Issue 19, item 6: the fronts module's survivors: ties, boundaries, two seeds ------------------
def test_pareto_front_at_ties_keeps_one_point_per_fin_and_strictly_rising_rr():
    # saturated knob values give identical runs: equal RMS fin and equal roll reduction
    assert pareto_front([_pt(2, 7), _pt(2, 7), _pt(1, 3)]) == [_pt(1, 3), _pt(2, 7)]
    # at the same RMS fin the better roll reduction is kept, whatever the order given
    assert pareto_front([_pt(2, 5), _pt(2, 7)]) == [_pt(2, 7)]
    assert pareto_front([_pt(2, 7), _pt(2, 5)]) == [_pt(2, 7)]
    # the same roll reduction for more fin is dominated (the documented strict rise)
    assert pareto_front([_pt(1, 5), _pt(2, 5), _pt(3, 6)]) == [_pt(1, 5), _pt(3, 6)]


def test_a_budget_and_an_effort_on_the_boundary_are_within():
    front = [_pt(1.0, 4.0), _pt(3.0, 10.0)]
    assert budget_point(front, 3.0) == _pt(3.0, 10.0)  # "within" the budget includes it
    assert at_effort(front, 1.0) == pytest.approx(4.0)  # the front's own end points
    assert at_effort(front, 3.0) == pytest.approx(10.0)
    assert at_effort([_pt(2.0, 6.0)], 2.0) == pytest.approx(6.0)  # one point: its own fin


def test_the_spread_of_two_seeds_is_their_sample_standard_deviation():
    import statistics

    from finroll.studies.tuning.fronts import FRONT_METRICS, summarize_point

    rows = [
        {**dict.fromkeys(FRONT_METRICS, 0.5), "roll_reduction_pct": a, "rms_fin_deg": b}
        for a, b in ((10.0, 2.0), (14.0, 3.0))
    ]
    point = summarize_point(rows)
    assert point["roll_reduction_std_pct"] == pytest.approx(statistics.stdev([10.0, 14.0]))
    assert point["rms_fin_std_deg"] == pytest.approx(statistics.stdev([2.0, 3.0]))


# The per-seed reading of a front (issue 21's paired differences), against np.interp seed by seed
def _seeded_front() -> list[dict]:
    per_seed = [{1: 4.0, 2: 6.0}, {1: 9.0, 2: 13.0}, {1: 15.0, 2: 16.0}]
    return [
        {
            "rms_fin_deg": fin,
            "roll_reduction_pct": (s[1] + s[2]) / 2,
            "per_seed": {k: {"roll_reduction_pct": v, "rms_fin_deg": fin} for k, v in s.items()},
        }
        for fin, s in zip((2.0, 5.0, 9.0), per_seed, strict=True)
    ]


@pytest.mark.parametrize("x", [2.0, 2.5, 5.0, 6.0, 8.999, 9.0])
def test_seeds_at_effort_interpolates_each_seed_like_np_interp(x) -> None:
    from finroll.studies.tuning.fronts import at_effort, seeds_at_effort

    front = _seeded_front()
    fin = [p["rms_fin_deg"] for p in front]
    got = seeds_at_effort(front, x)
    assert got is not None and set(got) == {1, 2}
    for seed in (1, 2):
        want = np.interp(x, fin, [p["per_seed"][seed]["roll_reduction_pct"] for p in front])
        assert got[seed] == pytest.approx(want, rel=1e-12)
    assert np.mean(list(got.values())) == pytest.approx(at_effort(front, x), rel=1e-12)


def test_seeds_at_effort_answers_nothing_it_cannot_read() -> None:
    from finroll.studies.tuning.fronts import seeds_at_effort

    front = _seeded_front()
    assert seeds_at_effort(front, 1.999) is None and seeds_at_effort(front, 9.001) is None
    assert seeds_at_effort([], 5.0) is None
    assert seeds_at_effort([{k: v for k, v in front[0].items() if k != "per_seed"}], 2.0) is None
    other = [front[0], {**front[1], "per_seed": {1: front[1]["per_seed"][1]}}]
    assert seeds_at_effort(other, 3.0) is None  # the two points hold different seeds
    assert seeds_at_effort(front, 3.0, key="rms_roll_reduction_pct") is None  # key absent
    one = seeds_at_effort(front[:1], 2.0)  # a front of one point, read at its own fin angle
    assert one == {1: 4.0, 2: 6.0}


def test_dominating_is_the_best_front_point_at_no_more_fin() -> None:
    from finroll.studies.tuning.fronts import dominating

    front = _seeded_front()
    assert dominating(front, {"rms_fin_deg": 5.0})["rms_fin_deg"] == 5.0  # equal fin counts
    assert dominating(front, {"rms_fin_deg": 8.9})["rms_fin_deg"] == 5.0
    assert dominating(front, {"rms_fin_deg": 4.9})["rms_fin_deg"] == 2.0
    assert dominating(front, {"rms_fin_deg": 1.9}) is None


def _doc_grid(text: str) -> tuple[float, float, int]:
    """``"10^-2 .. 10^3, 11 half decades"`` or ``"0.03 .. 100 deg, 8"`` -> (first, last, n)."""
    import re

    def value(s: str) -> float:
        s = s.strip().removesuffix("deg").strip()
        return 10 ** float(s[3:]) if s.startswith("10^") else float(s)

    m = re.fullmatch(r"(.+?) \.\. (.+?), (\d+)\D*", text.strip())
    assert m, text
    return value(m.group(1)), value(m.group(2)), int(m.group(3))


def test_every_knob_grid_is_the_one_docs_tuning_md_states() -> None:
    """The knob table of docs/tuning.md is what users plan campaigns with: each row's knob,
    direction and both grids (first, last point, count; log-even, 3 significant digits)."""
    from pathlib import Path

    from finroll.studies.tuning.knobs import KNOBS

    doc = (Path(__file__).parents[1] / "docs" / "tuning.md").read_text(encoding="utf-8")
    rows = [line for line in doc.splitlines() if line.startswith("| ") and " .. " in line]
    seen = set()
    for row in rows:
        names, knob, _base, regular, irregular = (c.strip() for c in row.strip("|").split("|"))
        for name in (n.strip() for n in names.split(",")):
            k = KNOBS[name]
            seen.add(name)
            assert knob.split("`")[1] == k.name, name
            if "more fin" in knob:
                assert k.more_effort == ("smaller" if "smaller: more fin" in knob else "larger")
            for grid, text in ((k.regular, regular), (k.irregular, irregular)):
                first, last, n = _doc_grid(text)
                assert len(grid) == n, (name, text)
                assert grid[0] == pytest.approx(first, rel=5e-3), (name, text)  # 3 digits
                assert grid[-1] == pytest.approx(last, rel=5e-3), (name, text)
                steps = np.diff(np.log10(grid))
                assert np.allclose(steps, steps[0], atol=5e-3), (name, grid)
    assert seen == set(KNOBS)  # every tunable controller has its row


def test_seeds_of_defaults_and_the_overlap_it_names() -> None:
    from finroll.errors import FinrollError
    from finroll.studies.tuning import TuneSpec
    from finroll.studies.tuning.spec import seeds_of

    assert seeds_of(TuneSpec("ss6", ("lqr",))) == ((1, 2, 3), (11, 12, 13))
    five = TuneSpec("ss6", ("lqr",), seeds=(1, 2, 3, 4, 5), held_out_seeds=(5, 4, 3, 2, 1))
    with pytest.raises(FinrollError, match=r"5 seed\(s\) also in --seeds \(1, 2, 3, 4, 5\);"):
        seeds_of(five)
    six = TuneSpec("ss6", ("lqr",), seeds=tuple(range(1, 7)), held_out_seeds=tuple(range(1, 8)))
    with pytest.raises(
        FinrollError, match=r"6 seed\(s\) also in --seeds \(1, 2, 3, 4, 5, \.\.\.\)"
    ):
        seeds_of(six)


def test_check_tune_size_counts_points_times_seeds_against_the_cap() -> None:
    from finroll.errors import FinrollError
    from finroll.studies.tuning import TuneSpec, check_tune_size

    default = TuneSpec("ss6", ("lqr",))  # 3 training and 3 held-out seeds by default
    assert check_tune_size(default, 10, max_runs=30) == 30  # at the cap: allowed
    with pytest.raises(FinrollError, match=r"^--seeds: 30 training runs \(10 knob points x 3"):
        check_tune_size(default, 10, max_runs=29)
    two = TuneSpec("ss6", ("lqr",), seeds=(1, 2), held_out_seeds=(11, 12, 13, 14))
    assert check_tune_size(two, 7, max_runs=28) == 14  # 7 x 2 training runs
    with pytest.raises(FinrollError, match=r"^--held-out-seeds: up to 28 held-out runs"):
        check_tune_size(two, 7, max_runs=27)


def test_tune_variants_give_the_tune_estimator_only_to_entries_without_one() -> None:
    from finroll.studies.tuning import TuneSpec
    from finroll.studies.tuning.spec import tune_variants

    entries = ("lqr", "kf=mpc-qp[estimator=ekf]")
    given = tune_variants(TuneSpec("ss6", entries, estimator="kalman"))
    assert [(v.name, v.controller, v.estimator) for v in given] == [
        ("lqr", "lqr", "kalman"),
        ("kf", "mpc-qp", "ekf"),
    ]
    plain = tune_variants(TuneSpec("ss6", entries))
    assert [(v.name, v.estimator) for v in plain] == [("lqr", None), ("kf", "ekf")]
