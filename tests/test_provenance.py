"""Issue 25 item 5: every output says where it came from, and the time series joins the
metrics on their key.

Each output of ``finroll compare`` and ``finroll run`` records the finroll version, the
command line, the seeds and every run's resolved options; the options are the ones the
controller used (the lqr gain recorded is the one python-control computes for the weights
recorded).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from finroll import __version__
from finroll.cli.main import main

pd = pytest.importorskip("pandas")
pq = pytest.importorskip("pyarrow.parquet")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """``finroll compare`` on ss5 cut to 120 s (transient 30 s), from a scenario file."""
    from importlib.resources import files

    root = tmp_path_factory.mktemp("prov")
    text = (files("finroll") / "scenarios" / "ss5.toml").read_text()
    lines = [
        "duration_s = 120.0"
        if ln.startswith("duration_s")
        else "transient_s = 30.0"
        if ln.startswith("transient_s")
        else ln
        for ln in text.splitlines()
    ]
    (root / "short.toml").write_text("\n".join(lines) + "\n")
    out = root / "r"
    argv = ["compare", "--scenario", str(root / "short.toml"), "--controllers", "pid,lqr"]
    assert main([*argv, "--out", str(out)]) == 0
    return out


def test_every_compare_output_records_version_command_seeds_and_options(report):
    out = report
    data = json.loads((out / "results.json").read_text())
    prov = data["provenance"]
    assert prov["finroll_version"] == __version__
    assert prov["command"].startswith("finroll compare --scenario ")
    assert prov["seeds"]["sea"] == data["scenario"]["sea"]["seed"]
    assert list(prov["controllers"]) == ["passive", "pid", "lqr"]
    lqr = prov["controllers"]["lqr"]
    assert lqr["class"] == "finroll.controllers.baselines.lqr:LQR"
    assert lqr["estimator"] == "ideal" and lqr["options"]["rho"] == 1.0
    # the gain recorded is the one of the weights recorded (independently: python-control)
    control = pytest.importorskip("control")
    from finroll.scenario import load_scenario

    problem = load_scenario("ss5").resolve().problem  # the same plant as the short file
    Q, R = np.array(lqr["design"]["Q"]), np.array(lqr["design"]["R"])
    K, _, _ = control.dlqr(problem.linear.A, problem.linear.B, Q, R)
    np.testing.assert_allclose(lqr["design"]["K"], K, rtol=1e-9)
    pid = prov["controllers"]["pid"]["design"]
    assert {"kp", "ki", "kd"} <= set(pid)

    metrics = pd.read_csv(out / "metrics.csv")
    assert set(metrics["finroll_version"]) == {__version__}
    row = metrics.set_index("controller").loc["lqr"]
    assert json.loads(row["options_json"]) == lqr
    assert row["command"] == prov["command"]

    meta = pq.read_schema(out / "timeseries.parquet").metadata
    assert json.loads(meta[b"finroll.provenance"]) == prov
    for name in ("report.md", "report.html"):
        text = (out / name).read_text()
        assert f"finroll {__version__} on Python" in text and "Provenance" in text


def test_the_time_series_joins_the_metrics_on_their_key(report):
    out = report
    metrics = pd.read_csv(out / "metrics.csv")
    series = pd.read_parquet(out / "timeseries.parquet")
    key = ["plant", "scenario", "seed", "controller"]
    assert list(series.columns[:4]) == key
    joined = series.merge(metrics, on=key, how="left", validate="many_to_one")
    assert len(joined) == len(series) and joined["rms_roll_ss_deg"].notna().all()
    for name, group in joined.groupby("controller"):
        phi = group["phi_rad"].to_numpy()
        t = group["t_s"].to_numpy()
        rms = np.degrees(np.sqrt(np.mean(phi[t >= 30.0 - 1e-9] ** 2)))
        assert rms == pytest.approx(group["rms_roll_ss_deg"].iloc[0], rel=1e-9), name


def test_run_json_records_where_it_came_from(tmp_path):
    out = tmp_path / "run.json"
    assert main(["run", "--scenario", "paper", "--controller", "pid", "--json", str(out)]) == 0
    prov = json.loads(out.read_text())["provenance"]
    assert prov["finroll_version"] == __version__
    assert prov["command"] == f"finroll run --scenario paper --controller pid --json {out}"
    assert prov["controllers"]["pid"]["options"]["gain_scale"] == 1.0
    assert json.loads(out.read_text())["options"] == prov["controllers"]["pid"]
