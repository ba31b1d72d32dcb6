"""Variants through tune, tuned.toml, compare and at-sea: estimator and options round-trip."""

from __future__ import annotations

import json
import math
import tomllib

import pytest

from finroll.cli.main import main
from finroll.report.tune import tuned_toml
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.studies.tuning import TuneSpec, run_tune
from finroll.tuned import TUNED_SUFFIX, load_tuned, run_options, tuned_variants
from finroll.variants import Variant, parse_variant

KF = "estimator=kalman;wave_estimate=true"


def test_a_tuned_toml_round_trips_with_estimator_and_options(tmp_path) -> None:
    tables = {
        "mpc-qp+kf": {
            "controller": "mpc-qp",
            "estimator": "kalman",
            "weights": "bryson",
            "wave_estimate": True,
            "N": 30,
            "rho": 0.0316,
        },
        "pl-sea": {"controller": "phase-lead", "omega": "sea", "roll_sat_deg": 1.29},
        "lqr": {"weights": {"Q": [0.0, 1.0, 0.0], "R": 0.5}, "rho": 3.16},
    }
    path = tmp_path / "tuned.toml"
    path.write_text(tuned_toml(tables, "a header"))
    assert load_tuned(path) == tables
    got = {v.name: v for v in tuned_variants(path)}
    assert got["mpc-qp+kf" + TUNED_SUFFIX] == Variant(
        "mpc-qp",
        (("N", 30), ("rho", 0.0316), ("wave_estimate", True), ("weights", "bryson")),
        "kalman",
        "mpc-qp+kf@tuned",
    )
    assert got["pl-sea@tuned"].controller == "phase-lead" and got["pl-sea@tuned"].estimator is None
    assert got["lqr@tuned"].options_dict == tables["lqr"]
    assert all(v.tuned == str(path) for v in got.values())
    # --weights FILE gives a table's options (not what the variant is) to the run of its label
    assert run_options(path, ["mpc-qp+kf", "lqr"]) == {
        "mpc-qp+kf": {
            k: v for k, v in tables["mpc-qp+kf"].items() if k not in ("controller", "estimator")
        },
        "lqr": tables["lqr"],
    }


@pytest.mark.parametrize(
    ("table", "says"),
    [
        ('controller = "mpcqp"\nrho = 1.0\n', "unknown controller 'mpcqp'"),
        ('controller = "mpc-qp"\nestimator = "kalmann"\n', "unknown estimator 'kalmann'"),
        ('controller = "mpc-qp"\nNN = 3\n', "unknown option of controller 'mpc-qp' 'NN'"),
        ("controller = 3\n", "expected a controller name"),
    ],
)
def test_a_bad_variant_table_names_its_table(tmp_path, table, says) -> None:
    path = tmp_path / "tuned.toml"
    path.write_text(f'[controllers."x+kf"]\n{table}')
    with pytest.raises(Exception) as info:
        tuned_variants(path)
    assert says in str(info.value) and "[controllers.x+kf]" in str(info.value)


@pytest.fixture(scope="module")
def short_tune(tmp_path_factory):
    """A tune of two variants of mpc-qp (with and without the estimated wave) and one of
    phase-lead, on a short irregular sea: 2 knob points, 2 + 2 seeds."""
    out = tmp_path_factory.mktemp("tune")
    controllers = (
        parse_variant("mpc-qp=mpc-qp[N=10]"),
        parse_variant(f"kf=mpc-qp[N=10;{KF}]"),
        parse_variant("pl-nat=phase-lead[omega=natural]"),
    )
    spec = TuneSpec(
        "ss6-fins8", controllers, (1, 2), (11, 12), duration_s=120.0, transient_s=30.0, points=2
    )
    result = run_tune(spec, out, workers=0, progress=False)
    from finroll.report.tune import write_tune_outputs

    write_tune_outputs(result, out)
    return out, result


def test_tune_holds_the_options_and_estimator_fixed_and_writes_them_back(short_tune) -> None:
    out, _ = short_tune
    data = json.loads((out / "tune.json").read_text())
    kf = data["controllers"]["kf"]
    assert kf["controller"] == "mpc-qp" and kf["estimator"] == "kalman"
    assert kf["options"] == {"weights": "bryson", "N": 10, "wave_estimate": True}
    assert data["controllers"]["mpc-qp"]["estimator"] is None
    for p in kf["front"]:  # per seed values on the held-out seeds, their mean is the point's
        seeds = p["per_seed"]
        assert set(seeds) == {"11", "12"}
        mean = sum(s["roll_reduction_pct"] for s in seeds.values()) / 2
        assert p["roll_reduction_pct"] == pytest.approx(mean, rel=1e-12)
        half_diff = abs(seeds["11"]["roll_reduction_pct"] - seeds["12"]["roll_reduction_pct"]) / 2
        assert p["roll_reduction_se_pct"] == pytest.approx(half_diff, rel=1e-9)  # n = 2
    tuned = tomllib.loads((out / "tuned.toml").read_text())["controllers"]
    assert tuned["kf"]["controller"] == "mpc-qp" and tuned["kf"]["estimator"] == "kalman"
    assert tuned["kf"]["wave_estimate"] is True and tuned["kf"]["N"] == 10
    assert tuned["pl-nat"]["omega"] == "natural" and "estimator" not in tuned["pl-nat"]
    assert "controller" not in tuned["mpc-qp"]
    # the file's variants rerun the chosen points: same options, same estimator, same figure
    best = kf["best"]
    (variant,) = [v for v in tuned_variants(out / "tuned.toml") if v.name == "kf@tuned"]
    sc = load_scenario("ss6-fins8").replace(duration=120.0, transient=30.0, seed=11)
    rerun = run_comparison(sc, [variant]).runs["kf@tuned"].metrics["roll_reduction_pct"]
    assert rerun == pytest.approx(best["per_seed"]["11"]["roll_reduction_pct"], rel=1e-9)
    report = (out / "report.md").read_text()
    assert "Paired differences at equal fin effort" in report and "± SE" in report


def _short_scenario_file(tmp_path):
    from importlib.resources import files

    text = (files("finroll") / "scenarios" / "ss6-fins8.toml").read_text()
    text = text.replace("duration_s = 1800.0", "duration_s = 120.0")
    path = tmp_path / "short.toml"
    path.write_text(text.replace("transient_s = 120.0", "transient_s = 30.0"))
    return path


def test_compare_with_tuned_and_seeds(short_tune, tmp_path) -> None:
    out, _ = short_tune
    sc = _short_scenario_file(tmp_path)
    argv = ["compare", "--scenario", str(sc), "--tuned", str(out / "tuned.toml")]
    argv += ["--controllers", "phase-lead", "--seeds", "11,12", "--out", str(tmp_path / "r")]
    assert main(argv) == 0
    report = (tmp_path / "r" / "report.md").read_text()
    assert "Over wave seeds" in report and "kf@tuned" in report and "pl-nat@tuned" in report
    rows = (tmp_path / "r" / "metrics.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + (4 + 1) * 2  # 4 controllers and the passive reference x 2 seeds
    results = json.loads((tmp_path / "r" / "results.json").read_text())
    got = {c["controller"]: c["metrics"] for c in results["controllers"]}
    # passive is a run of every output (issue 25), the reference the others are measured by
    assert set(got) == {"passive", "phase-lead", "mpc-qp@tuned", "kf@tuned", "pl-nat@tuned"}
    got.pop("passive")
    assert all(math.isfinite(m["rms_roll_reduction_pct"]) for m in got.values())


def test_compare_refuses_seeds_on_a_regular_sea_and_a_wave_estimate_without_a_filter(
    tmp_path, capsys
) -> None:
    base = ["compare", "--scenario", "paper", "--out", str(tmp_path / "x")]
    assert main([*base, "--controllers", "lqr", "--seeds", "1,2"]) == 2
    assert "--seeds: scenario 'paper' has a 'regular' sea" in capsys.readouterr().err
    assert main([*base, "--controllers", "lqr[wave_estimate=true]"]) == 2
    err = capsys.readouterr().err
    assert "wave_estimate = true needs an estimator with a wave model" in err
    assert main([*base, "--controllers", "lqr[rho=0]"]) == 2
    assert "'lqr[rho=0]': rho = 0" in capsys.readouterr().err
    assert main([*base, "--controllers", "lqr", "--set", "lq.rho=2"]) == 2
    assert "no controller labelled 'lq'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_at_sea_runs_variants_with_standard_errors_and_paired_differences(tmp_path) -> None:
    out = tmp_path / "sea"
    args = ["at-sea", "--out", str(out), "--studies", "at-sea", "--seeds", "2"]
    args += ["--duration", "60", "--workers", "0", "--no-progress"]
    args += ["--controllers", "phase-lead,pl-nat=phase-lead[omega=natural]"]
    assert main(args) == 0
    report = (out / "report.md").read_text()
    assert "mean ± standard error over 2" in report and "RMS-based roll reduction" in report
    assert (
        "Paired over the wave seeds: each controller's roll reduction minus phase-lead's" in report
    )
    data = json.loads((out / "studies.json").read_text())
    paired = data["at-sea-paired"]
    assert {p["sea_state"] for p in paired} == {4, 5, 6, 7}
    assert all(p["controller"] == "pl-nat" and p["n"] == 2 for p in paired)
    entries = {(e["sea_state"], e["controller"]): e for e in data["at-sea"]}
    for p in paired:  # the paired mean is the difference of the two means (same seeds)
        a, b = entries[(p["sea_state"], "pl-nat")], entries[(p["sea_state"], "phase-lead")]
        want = a["roll_reduction_pct_mean"] - b["roll_reduction_pct_mean"]
        assert p["mean"] == pytest.approx(want, abs=1e-9)


def test_the_equal_effort_table_says_its_rows_come_from_the_fronts_file(short_tune) -> None:
    from finroll.report.document import Document
    from finroll.report.equal_effort import add_equal_effort_section, load_fronts

    out, _ = short_tune
    data = load_fronts(out / "tune.json")
    doc = Document("t")
    add_equal_effort_section(doc, data, "tune.json", ran=["kf"])
    text = doc.to_markdown()
    assert "Every row of this table is read from the fronts file tune.json" in text
    assert "fronts file tune.json; also run here" in text  # kf
    assert text.count("| fronts file tune.json |") == 2  # mpc-qp and pl-nat: not run here
    assert "Paired differences at equal fin effort" in text
