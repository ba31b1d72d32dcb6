"""``finroll tune`` on the container ship: the knobs, the effort axes, heading error, tuned.toml.

Issue 23, item 8: the ship's scenarios work in ``tune``. The knob's direction is measured here
on short closed loops (the RMS rudder and fin angles computed from the runs' own states, not
from the metrics module), the tune runs through the CLI on a two-point grid with one training
and one held-out seed, and the usage errors are one line, exit 2, before any run.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from finroll.cli.main import main

SHORT_S, TRANSIENT_S = 300.0, 60.0


def _rms_deg(values: np.ndarray) -> float:
    return float(np.degrees(np.sqrt(np.mean(values**2))))


@pytest.fixture(scope="module")
def knob_runs() -> dict[tuple[str, float], dict[str, float]]:
    """RMS rudder and fin angle [deg] after the transient of each ship controller at three
    values of its knob on ``sn-swell`` (300 s)."""
    from finroll.controllers.registry import make_controller
    from finroll.scenario import load_scenario
    from finroll.simulation.harness import simulate

    resolved = load_scenario("sn-swell").replace(duration=SHORT_S, transient=TRANSIENT_S).resolve()
    out = {}
    for name in ("rrd-lq", "rrd-mpc", "fins-lq", "rrd-fins-mpc"):
        for rho in (0.0316, 1.0, 10.0):
            res = simulate(make_controller(name, resolved.problem, rho=rho), resolved)
            assert res.outcome == "ok", (name, rho, res.error)
            steady = res.t >= TRANSIENT_S
            out[name, rho] = {
                "rudder": _rms_deg(res.state("delta")[steady]),
                "fin": _rms_deg(res.x[steady, 2]),  # the roll view's third state: fin angle
            }
    return out


@pytest.mark.parametrize(
    ("name", "actuators"),
    [
        ("rrd-lq", ("rudder",)),
        ("rrd-mpc", ("rudder",)),
        ("fins-lq", ("fin",)),
        ("rrd-fins-mpc", ("rudder", "fin")),
    ],
)
def test_a_larger_rho_weights_the_command_more_and_spends_less_of_it(knob_runs, name, actuators):
    """``rho`` multiplies the command weight R (LQ gain and MPC alike): a heavier R buys less
    actuator. Each step of rho (x31.6, x10) must cut the RMS angle by a factor above 1.2 (measured:
    1.34 to 6.1 on this sea), on every actuator the controller commands; the knob's effort axis
    is one of those actuators, and a rudder-only controller keeps the fins at zero."""
    from finroll.studies.tuning.knobs import knob_for

    knob = knob_for(name, "ship4")
    assert knob.name == "rho" and knob.more_effort == "smaller"
    axis = {"rms_rudder_ss_deg": "rudder", "rms_fin_deg": "fin"}[knob.effort]
    assert axis == actuators[0]
    for actuator in actuators:
        spent = [knob_runs[name, rho][actuator] for rho in (0.0316, 1.0, 10.0)]
        assert spent[0] > 1.2 * spent[1] > 1.2 * 1.2 * spent[2] > 0, (actuator, spent)
    if actuators == ("rudder",):
        assert all(knob_runs[name, rho]["fin"] == 0.0 for rho in (0.0316, 1.0, 10.0))


@pytest.fixture(scope="module")
def ship_tune(tmp_path_factory):
    out = tmp_path_factory.mktemp("ship-tune")
    args = ["tune", "--scenario", "sn-swell", "--controllers", "rrd-lq,fins-lq"]
    args += ["--points", "2", "--seeds", "1", "--held-out-seeds", "11", "--duration", "150"]
    args += ["--out", str(out / "run"), "--workers", "0", "--no-progress"]
    assert main([*args, "--json", str(out / "fronts.json")]) == 0
    return out, args


def test_ship_tune_fronts_name_their_effort_axis_and_carry_heading_error(ship_tune):
    out, _ = ship_tune
    data = json.loads((out / "fronts.json").read_text())
    assert data["plant"] == "ship4" and data["authority_bound_pct"] is None
    assert data["max_heading_error_deg"] is None
    axes = {"rrd-lq": "rms_rudder_ss_deg", "fins-lq": "rms_fin_deg"}
    for name, effort in axes.items():
        entry = data["controllers"][name]
        assert entry["knob"] == "rho" and entry["effort"] == effort
        assert entry["effort_label"].startswith("RMS rudder" if "rudder" in effort else "RMS fin")
        front = entry["front"]
        assert front, name
        values = [p[effort] for p in front]
        assert values == sorted(values)  # sorted by its own effort
        # (the roll reduction rises along the training front; these are held-out numbers)
        for p in front:
            heading = p["rms_heading_error_ss_deg"]
            assert math.isfinite(heading) and heading > 0
            assert p["rms_heading_error_se_deg"] is None  # one seed: no standard error
            assert set(p["per_seed"]) == {"11"}  # reported on the held-out seed
            assert 0 <= p["rms_rudder_ss_deg"] <= 20.0  # the RRD rudder's limit
        best = entry["best"]
        assert best["evaluated_on"].startswith("held-out seeds [11] (trained on [1])")
        assert best["training"]["rms_heading_error_ss_deg"] > 0
    # rrd-lq commands the rudder only: its fronts' fins are still
    assert all(p["rms_fin_deg"] == 0.0 for p in data["controllers"]["rrd-lq"]["front"])
    tuned = tomllib.loads((out / "run" / "tuned.toml").read_text())["controllers"]
    assert set(tuned) == {"rrd-lq", "fins-lq"}
    for name, table in tuned.items():  # the best point's knob, nothing else
        assert table == {"rho": data["controllers"][name]["best"]["params"]["rho"]}
    report = (out / "run" / "report.md").read_text()
    assert "front against" in report and "RMS heading error [deg]" in report


def test_ship_tuned_toml_runs_in_compare(ship_tune, tmp_path):
    """``compare --tuned`` runs the ship's tuned tables, labelled ``LABEL@tuned``."""
    from importlib import resources

    out, _ = ship_tune
    text = (resources.files("finroll") / "scenarios" / "sn-swell.toml").read_text()
    short = tmp_path / "short.toml"
    text = text.replace("duration_s = 1800.0", "duration_s = 100.0")
    short.write_text(text.replace("transient_s = 120.0", "transient_s = 25.0"))
    tuned = str(out / "run" / "tuned.toml")
    args = ["compare", "--scenario", str(short), "--tuned", tuned, "--out", str(tmp_path / "c")]
    assert main(args) == 0
    runs = json.loads((tmp_path / "c" / "results.json").read_text())["controllers"]
    by_name = {r["controller"]: r for r in runs}
    assert {"rrd-lq@tuned", "fins-lq@tuned"} <= set(by_name)
    tuned_rho = tomllib.loads(open(tuned, encoding="utf-8").read())["controllers"]["rrd-lq"]
    assert by_name["rrd-lq@tuned"]["outcome"] == "ok"
    assert by_name["rrd-lq@tuned"]["options"]["options"]["rho"] == tuned_rho["rho"]


def test_a_heading_cap_leaves_out_the_points_over_it_and_reuses_the_runs(ship_tune, capsys):
    """``--max-heading-error-deg`` between the two training points of rrd-lq keeps only the
    one under it; every run is reused from the same folder."""
    out, args = ship_tune
    train = _training_heading(out / "run" / "train", "rrd-lq")
    assert len(train) == 2 and train[0] != train[1]
    cap = sum(train) / 2  # between the two training points
    capsys.readouterr()
    capped = out / "capped.json"
    code = main([*args, "--max-heading-error-deg", f"{cap:.6g}", "--json", str(capped)])
    err = capsys.readouterr().err
    assert code == 0 and "0 runs now" in err and "heading not held: rrd-lq:" in err
    front = json.loads(capped.read_text())["controllers"]["rrd-lq"]["front"]
    # the heavier rudder weight holds the heading better on this swell (the lighter one turns
    # the rudder against the roll and lets the heading go)
    assert len(front) == 1 and front[0]["params"]["rho"] == 10.0
    assert front[0]["rms_heading_error_ss_deg"] == min(
        p["rms_heading_error_ss_deg"]
        for p in json.loads((out / "fronts.json").read_text())["controllers"]["rrd-lq"]["front"]
    )


def _training_heading(folder, name: str) -> list[float]:
    from finroll.sweep import read_results

    rows = read_results(folder)
    return [r["rms_heading_error_ss_deg"] for r in rows if r["controller"].startswith(name + "@")]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (
            ["--scenario", "paper", "--controllers", "rrd-lq"],
            "'rrd-lq' is a controller of the container ship but the scenario is the 1-DOF",
        ),
        (
            ["--scenario", "sn-swell", "--controllers", "lqr"],
            "'lqr' is a controller of the 1-DOF roll plant but the scenario is the container",
        ),
        (["--scenario", "sn-swell", "--controllers", "heading-pid"], "keeps the heading only"),
        (["--scenario", "sn-swell", "--controllers", "heading-lq"], "no roll feedback"),
        (
            ["--scenario", "paper", "--controllers", "lqr", "--max-heading-error-deg", "1"],
            "--max-heading-error-deg: scenario 'paper' is the 1-DOF roll plant",
        ),
        (
            ["--scenario", "ss6", "--controllers", "lqr", "--budget-rms-rudder-deg", "3"],
            "--budget-rms-rudder-deg: scenario 'ss6' is the 1-DOF roll plant",
        ),
        (
            ["--scenario", "sn-swell", "--controllers", "rrd-lq[rho=2]"],
            "sets rho, the effort knob finroll tune sweeps",
        ),
    ],
)
def test_ship_tune_usage_errors_are_one_line_before_any_run(tmp_path, capsys, argv, needle):
    out = tmp_path / "o"
    assert main(["tune", *argv, "--out", str(out), "--workers", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not out.exists()


def test_a_ship_tune_json_is_refused_by_the_equal_effort_table(ship_tune, tmp_path, capsys):
    """``--fronts`` reads 1-DOF fronts at equal RMS fin angle: a ship tune is refused in one
    line before any run, naming where its fronts are read instead."""
    out, _ = ship_tune
    args = ["compare", "--scenario", "sn-swell", "--controllers", "rrd-lq"]
    args += ["--fronts", str(out / "fronts.json"), "--out", str(tmp_path / "c")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a container-ship tune" in err[0] and "rrd-study" in err[0], err
    assert not (tmp_path / "c").exists()
