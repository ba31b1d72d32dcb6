"""``--weights`` and ``tuned.toml``: options for every controller of a run."""

from __future__ import annotations

import json
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.controllers.registry import make_controller
from finroll.errors import ScenarioError
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison
from finroll.tuned import has_weights, load_tuned, run_options

OPTIMAL = {
    "lqr",
    "mpc-qp",
    "nmpc-ipopt",
    "nmpc-rti",
    "mpc-multistage",
    "mpc-tube",
    "rmpc-lmi",
    "rmpc-offline",
    "rmpc-sat",
}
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


# Issue 19, item 1: a tuned.toml is data ----------------------------------------------------------
SIDE_EFFECT = """
from pathlib import Path
Path({mark!r}).write_text("imported")

class Damper:
    def __init__(self, problem, gain=1.0):
        self.Ts = problem.Ts
    def reset(self, x0, t0=0.0):
        pass
    def step(self, x, t):
        from finroll.controllers.base import StepResult
        return StepResult(0.0)
"""


@pytest.fixture
def side_effect_module(tmp_path, monkeypatch):
    """A module ``sidefx19`` whose import writes the file it returns (it must never appear)."""
    import sys

    mark = tmp_path / "imported.txt"
    site = tmp_path / "site"
    site.mkdir()
    (site / "sidefx19.py").write_text(SIDE_EFFECT.format(mark=str(mark)))
    monkeypatch.syspath_prepend(str(site))
    yield mark
    sys.modules.pop("sidefx19", None)


def _tuned_with_code(tmp_path) -> Path:
    path = tmp_path / "tuned.toml"
    path.write_text(
        '[controllers.pid]\ngain_scale = 0.5\n\n[controllers."sidefx19:Damper"]\ngain = 2.0\n'
    )
    return path


def test_a_module_table_is_refused_without_opt_in_and_nothing_is_imported(
    tmp_path, side_effect_module, capsys
) -> None:
    path = _tuned_with_code(tmp_path)
    with pytest.raises(
        ScenarioError, match=r"sidefx19:Damper\]: a .module:Class. table.*--allow-code"
    ):
        load_tuned(path)
    with pytest.raises(ScenarioError, match="--allow-code"):
        run_options(path, ["pid", "sidefx19:Damper"])
    sc = tmp_path / "calm.toml"
    sc.write_text("duration_s = 5.0\n")
    argv = ["compare", "--scenario", str(sc), "--controllers", "pid", "--weights", str(path)]
    assert main([*argv, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--allow-code" in err[0]
    assert not side_effect_module.exists() and not (tmp_path / "r").exists()


def test_with_opt_in_only_the_tables_of_the_run_are_imported(tmp_path, side_effect_module) -> None:
    path = _tuned_with_code(tmp_path)
    assert run_options(path, ["pid"], allow_code=True) == {"pid": {"gain_scale": 0.5}}
    assert not side_effect_module.exists()  # a table the run does not use: never imported
    got = run_options(path, ["pid", "sidefx19:Damper"], allow_code=True)
    assert got == {"pid": {"gain_scale": 0.5}, "sidefx19:Damper": {"gain": 2.0}}
    assert side_effect_module.read_text() == "imported"


def test_a_plugin_table_the_run_does_not_use_is_not_imported(tmp_path, side_effect_module) -> None:
    from finroll.controllers import registry

    plugin = registry.ControllerSpec("damper19", "sidefx19:Damper", "", plugin="finroll-damper")
    registry.register(plugin)
    try:
        path = tmp_path / "tuned.toml"
        path.write_text("[controllers.pid]\ngain_scale = 0.5\n[controllers.damper19]\ngain = 2.0\n")
        assert run_options(path, ["pid"]) == {"pid": {"gain_scale": 0.5}}  # no opt-in needed
        assert not side_effect_module.exists()
        assert run_options(path, ["damper19"]) == {"damper19": {"gain": 2.0}}
        assert side_effect_module.exists()  # the run uses the plugin: it is loaded anyway
    finally:
        registry.REGISTRY.pop("damper19")


@pytest.mark.parametrize("kind", ["fifo", "device", "folder", "json-text", "binary", "huge"])
def test_a_tuned_path_that_is_no_data_file_is_one_line(tmp_path, kind) -> None:
    import os

    path = tmp_path / "tuned.toml"
    if kind == "fifo":
        os.mkfifo(path)  # reading it would wait for a writer forever
    elif kind == "device":
        path = Path("/dev/zero")  # never ends
    elif kind == "folder":
        path = tmp_path
    elif kind == "json-text":
        path = Path("[controllers.pid]\ngain_scale = 0.5")
    elif kind == "binary":
        path.write_bytes(b"\xff\xfe\x00\x01" * 100)
    else:
        path.write_bytes(b"#" * 10_000_001)
    with pytest.raises(ScenarioError, match="cannot read the tuned options") as info:
        load_tuned(path)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300
