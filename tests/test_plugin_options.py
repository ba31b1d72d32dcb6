"""Issue 25 item 8: a plugin's constructor options are listed, and a misspelt one is a usage
error before anything runs (exit 2), not a TypeError at build time (exit 1)."""

from __future__ import annotations

import importlib
import sys

import pytest

from finroll.cli.main import main
from finroll.controllers import registry
from finroll.errors import UnknownNameError
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison

PLUGIN = '''
import numpy as np
from finroll.controllers.base import ControllerBase, StepResult


class KeywordDamper(ControllerBase):
    """Fin angle against the roll rate; options as plain keyword arguments."""

    name = "kw-damper"

    def __init__(self, problem, gain: float = 1.0, *, lead_deg=30.0):
        super().__init__(problem)
        self.gain, self.lead_deg = gain, lead_deg

    def _step(self, x, t):
        sat = self.problem.limits.alpha_sat
        return StepResult(float(np.clip(-self.gain * x[1], -sat, sat)))


class AnyOptions(KeywordDamper):
    """Takes any keyword."""

    def __init__(self, problem, **options):
        super().__init__(problem, options.get("gain", 1.0))
'''


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    (tmp_path / "kw_plugin.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    before = dict(registry.REGISTRY)
    registry.register(registry.ControllerSpec("kw-damper", "kw_plugin:KeywordDamper", ""))
    registry.register(registry.ControllerSpec("any-damper", "kw_plugin:AnyOptions", ""))
    yield tmp_path
    registry.REGISTRY.clear()
    registry.REGISTRY.update(before)
    sys.modules.pop("kw_plugin", None)


def test_controllers_name_lists_a_plugins_constructor_options(plugin, capsys):
    assert main(["controllers", "kw-damper"]) == 0
    out = capsys.readouterr().out
    assert "options: none" not in out
    assert "  gain = 1.0" in out and "  lead_deg = 30.0" in out and "Allowed: float." in out
    assert main(["controllers", "any-damper"]) == 0
    assert "any other keyword (**options)" in capsys.readouterr().out
    # an Options class is still what a built-in lists
    assert "  gain_scale = 1" in registry.describe("pid")


def test_a_misspelt_plugin_option_fails_before_any_run(plugin, tmp_path, capsys, monkeypatch):
    import finroll.simulation.comparison as comparison

    def no_run(*args, **kwargs):
        raise AssertionError("a run started")

    sc = load_scenario("paper").replace(duration=20.0, transient=5.0)
    with monkeypatch.context() as m:
        m.setattr(comparison, "simulate", no_run)
        with pytest.raises(UnknownNameError, match="did you mean 'gain'"):
            run_comparison(sc, ["kw-damper"], options={"kw-damper": {"gian": 2.0}})
    ok = run_comparison(sc, ["kw-damper"], options={"kw-damper": {"gain": 2.0}})
    assert ok.ok and ok.runs["kw-damper"].options["class"] == "kw_plugin:KeywordDamper"

    tuned = tmp_path / "tuned.toml"
    tuned.write_text("[controllers.kw-damper]\ngian = 2.0\n")
    out = tmp_path / "report"
    argv = ["compare", "--scenario", "paper", "--controllers", "kw-damper", "--out", str(out)]
    assert main([*argv, "--weights", str(tuned)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "'gian'" in err and "did you mean 'gain'" in err
    assert not out.exists()  # refused before the report folder was started


def test_a_plugin_taking_any_keyword_is_not_refused(plugin):
    sc = load_scenario("paper").replace(duration=10.0, transient=2.0)
    cmp = run_comparison(sc, ["any-damper"], options={"any-damper": {"whatever": 1}})
    assert cmp.ok
