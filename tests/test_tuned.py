"""``--weights`` and ``tuned.toml``: options for every controller of a run."""

from __future__ import annotations

import json
from importlib.resources import files

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.controllers.registry import make_controller
from finroll.errors import ScenarioError
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.tuned import has_weights, load_tuned, run_options

OPTIMAL = {"lqr", "mpc-qp", "nmpc-ipopt", "nmpc-rti", "rmpc-lmi", "rmpc-offline"}
TUNED = """# finroll tune
[tune]
scenario = "paper"

[controllers.lqr]
weights = "bryson"
rho = 0.3

[controllers.pid]
gain_scale = 0.5

[controllers.mpc-qp]
weights = { Q = [0.0, 1.0, 0.0], R = 0.5 }
"""


def test_optimal_controllers_are_those_with_weights() -> None:
    from finroll.controllers.registry import REGISTRY

    assert {n for n in REGISTRY if has_weights(n)} == OPTIMAL


def test_a_tuned_file_is_read_and_checked(tmp_path) -> None:
    path = tmp_path / "tuned.toml"
    path.write_text(TUNED)
    tuned = load_tuned(path)
    assert tuned == {
        "lqr": {"weights": "bryson", "rho": 0.3},
        "pid": {"gain_scale": 0.5},
        "mpc-qp": {"weights": {"Q": [0.0, 1.0, 0.0], "R": 0.5}},
    }
    names = ["passive", "pid", "lqr", "phase-lead"]
    assert run_options(path, names) == {n: tuned[n] for n in ("pid", "lqr")}
    assert run_options("paper", names) == {"lqr": {"weights": "paper"}}
    assert run_options(None, names) == {}


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[controllers.lqrr]\nrho = 1.0\n", r"\[controllers\.lqrr\]: unknown controller.*lqr"),
        ("[controllers.lqr]\nroh = 1.0\n", r"\[controllers\.lqr\]: unknown option.*rho"),
        ("[controllers.lqr]\nrho = -1.0\n", r"\[controllers\.lqr\]: rho = -1\.0 is not allowed"),
        ("[controllers.lqr]\nweights = { Q = [1.0, 2.0], R = 1.0 }\n", r"lqr\]: weights\.Q"),
        ("[controllers]\nlqr = 3\n", r"\[controllers\.lqr\]: expected a table"),
        ("[tune]\nx = 1\n", r"expected \[controllers\.NAME\] tables"),
        ("[controllers.lqr\n", "not valid TOML"),
    ],
)
def test_a_bad_tuned_file_is_one_line_naming_the_table(tmp_path, text, expected) -> None:
    path = tmp_path / "tuned.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=expected) as info:
        load_tuned(path)
    assert "\n" not in str(info.value)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_tuned(tmp_path / "missing.toml")


def test_the_scenario_weights_apply_unless_the_options_set_them() -> None:
    """The resolved problem carries the scenario's set: make_controller on it is the paper's
    LQR, against an independent dlqr with Q = diag(1, 0.1, 0.1), R = 0.01."""
    import control

    problem = load_scenario("paper").resolve().problem
    assert problem.default_weights == "paper"
    K_paper, _, _ = control.dlqr(problem.linear.A, problem.linear.B, np.diag([1, 0.1, 0.1]), 0.01)
    np.testing.assert_allclose(make_controller("lqr", problem).K, K_paper, rtol=1e-10)
    bryson = make_controller("lqr", problem, weights="bryson")
    assert not np.allclose(bryson.K, K_paper, rtol=0.1)  # an option still wins
    calm = load_scenario("paper").replace(weights=None).resolve().problem
    assert calm.default_weights is None
    np.testing.assert_allclose(make_controller("lqr", calm).K, bryson.K, rtol=1e-12)
    # the paper scenarios reproduce the paper: their lqr is the paper-weight lqr
    short = load_scenario("paper").replace(duration=30.0, transient=10.0)
    a = run_comparison(short, ["lqr"]).runs["lqr"].metrics["rms_fin_deg"]
    b = run_comparison(short, ["lqr"], options={"lqr": {"weights": "paper"}})
    c = run_comparison(short.replace(weights=None), ["lqr"]).runs["lqr"].metrics["rms_fin_deg"]
    assert a == b.runs["lqr"].metrics["rms_fin_deg"] and c > 2 * a  # bryson uses the fin


def _short_scenario(tmp_path):
    text = (files("finroll") / "scenarios" / "paper.toml").read_text()
    text = text.replace("duration_s = 200.0", "duration_s = 30.0")
    path = tmp_path / "short.toml"
    path.write_text(text.replace("transient_s = 60.0", "transient_s = 10.0"))
    return path


def test_compare_applies_a_tuned_file(tmp_path, capsys) -> None:
    tuned = tmp_path / "tuned.toml"
    tuned.write_text(TUNED)
    sc = _short_scenario(tmp_path)
    argv = ["compare", "--scenario", str(sc), "--controllers", "pid,lqr", "--out"]
    assert main([*argv, str(tmp_path / "r"), "--weights", str(tuned)]) == 0
    got = json.loads((tmp_path / "r" / "results.json").read_text())
    rms = {c["controller"]: c["metrics"]["rms_fin_deg"] for c in got["controllers"]}
    want = run_comparison(str(sc), ["pid", "lqr"], options=load_tuned(tuned))
    for name in ("pid", "lqr"):
        assert rms[name] == pytest.approx(want.runs[name].metrics["rms_fin_deg"], rel=1e-12)
    paper = run_comparison(str(sc), ["lqr"]).runs["lqr"].metrics["rms_fin_deg"]
    assert not np.isclose(rms["lqr"], paper)  # the file's rho 0.3 Bryson, not the scenario's
    capsys.readouterr()
    assert main([*argv, str(tmp_path / "r2"), "--weights", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot read the tuned options" in err[0]
    assert not (tmp_path / "r2").exists()


def test_at_sea_rejects_a_bad_tuned_file_before_running(tmp_path, capsys) -> None:
    bad = tmp_path / "tuned.toml"
    bad.write_text("[controllers.lqr]\nrho = 0.0\n")
    code = main(["at-sea", "--out", str(tmp_path / "a"), "--weights", str(bad)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "[controllers.lqr]: rho = 0.0" in err[0]
    assert not (tmp_path / "a").exists()
