"""The shipped tuned configurations are what ``tools/tuned_configs.py`` writes.

Each ``finroll/scenarios/tuned/S.toml`` must be a standard tune of an irregular-sea scenario
(its header names the command, every table a checked variant, its options those of the best
point of ``S.json``), and a re-run of the command for the cheap formulations must choose the
same point or one tied with it within the seed spread (paired over the held-out seeds,
:mod:`finroll.statistics`).
"""

from __future__ import annotations

import importlib.util
import json
import math
import tomllib
from pathlib import Path

import pytest

from finroll.scenario import load_scenario
from finroll.statistics import paired_difference
from finroll.tuned import resolve_tuned, shipped_tuned, table_options, tuned_variants
from finroll.variant_runs import check_variant
from finroll.variants import parse_variant

TOOL = Path(__file__).resolve().parents[1] / "tools" / "tuned_configs.py"


def _tool():
    spec = importlib.util.spec_from_file_location("tuned_configs", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _shipped(name: str) -> tuple[str, dict, dict]:
    path = resolve_tuned(name)
    text = path.read_text(encoding="utf-8")
    return text, tomllib.loads(text), json.loads(path.with_suffix(".json").read_text())


def test_every_shipped_configuration_is_a_standard_tune() -> None:
    tool = _tool()
    names = shipped_tuned()
    assert names, "no shipped tuned configuration"
    labels = [parse_variant(e).name for e in tool.STANDARD]
    for name in names:
        text, tables, data = _shipped(name)
        assert load_scenario(name).sea.type == "spectrum"
        assert "python tools/tuned_configs.py --work DIR" in text and name in text
        assert data["scenario"] == name and list(data["controllers"]) == labels
        assert data["written_by"]["command"] == tool.command(name, data["written_by"]["points"])
        chosen = [label for label in labels if data["controllers"][label]["best"]]
        assert list(tables["controllers"]) == chosen
        for label, table in tables["controllers"].items():
            best = data["controllers"][label]["best"]
            assert table_options(table) == best["options"]
            assert best["evaluated_on"].startswith("held-out seeds [11, 12, 13]")
        for v in tuned_variants(resolve_tuned(name)):
            check_variant(v)


@pytest.mark.slow
def test_a_rerun_of_the_command_chooses_the_shipped_point_within_the_seed_spread(tmp_path):
    """The cheap formulations (phase-lead at the sea's frequency, LQG) of the shipped file
    with the thinnest grid, tuned again from scratch with the command's settings."""
    from finroll.studies.tuning import TuneSpec, run_tune

    tool = _tool()
    shipped = {n: _shipped(n)[2] for n in shipped_tuned()}
    name = min(shipped, key=lambda n: shipped[n]["written_by"]["points"] or 99)
    data = shipped[name]
    cheap = [e for e in tool.STANDARD if parse_variant(e).name in ("pl-sea", "lqg")]
    spec = TuneSpec(
        name,
        tuple(cheap),
        tool.SEEDS,
        tool.HELD_OUT,
        duration_s=tool.DURATION_S,
        points=data["written_by"]["points"],
    )
    result = run_tune(spec, tmp_path / "tune", workers=0, progress=False)
    for label in ("pl-sea", "lqg"):
        mine, theirs = result.data["controllers"][label]["best"], data["controllers"][label]["best"]
        if mine["params"] == theirs["params"]:  # the same choice: the same runs, to rounding
            assert mine["roll_reduction_pct"] == pytest.approx(
                theirs["roll_reduction_pct"], rel=1e-6
            )
            continue
        a = {s: v["roll_reduction_pct"] for s, v in mine["per_seed"].items()}
        b = {s: v["roll_reduction_pct"] for s, v in theirs["per_seed"].items()}
        d = paired_difference(a, b)
        assert d.verdict == "tie" or math.isclose(d.mean, 0.0, abs_tol=1e-9), (label, d)


def test_tuned_takes_a_shipped_name_or_a_file(tmp_path, capsys) -> None:
    from finroll.cli.main import main

    for name in shipped_tuned():
        assert resolve_tuned(name).is_file()
        assert {v.name for v in tuned_variants(resolve_tuned(name))} <= {
            f"{parse_variant(e).name}@tuned" for e in _tool().STANDARD
        }
    argv = ["compare", "--scenario", "ss6", "--out", str(tmp_path / "x"), "--tuned", "ss66"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "unknown shipped tuned configuration 'ss66'" in err and "\n" not in err.strip()
    assert not (tmp_path / "x").exists()
