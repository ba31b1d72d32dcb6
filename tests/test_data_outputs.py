"""Every CSV finroll writes loads into pandas with unique column names; runs and comparisons
as DataFrames, xarray Datasets, Parquet time series and notebook HTML.

The numbers are checked against the run itself (the SimResult's arrays, the comparison's
metrics): a table that reorders, drops or renames a value fails.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from finroll.csvtable import csv_text
from finroll.scenario import load_scenario
from finroll.simulation.comparison import run_comparison

pd = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def comparison():
    sc = load_scenario("ss5").replace(duration=60.0, transient=15.0)
    return run_comparison(sc, ["pid", "lqr"])


def unique_columns(path):
    """The CSV at ``path`` read by pandas, after checking its header names each column once."""
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().rstrip("\n").split(",")
    assert len(header) == len(set(header)), f"{path.name}: a column twice in {header}"
    df = pd.read_csv(path)
    assert list(df.columns) == header  # pandas renamed nothing (no "error.1")
    return df


def test_the_one_writer_refuses_a_column_twice_and_leaves_missing_values_empty():
    text = csv_text([{"a": 1.5, "b": None, "c": math.nan, "d": math.inf, "e": True}])
    assert text == "a,b,c,d,e\n1.5,,,inf,True\n"
    with pytest.raises(ValueError, match="named twice: error"):
        csv_text([], ["error", "x", "error"])


def test_compare_report_tables_load_into_pandas(comparison, tmp_path):
    from finroll.report.comparison import write_comparison_report

    write_comparison_report(comparison, tmp_path)
    df = unique_columns(tmp_path / "metrics.csv")
    assert {"plant", "scenario", "seed", "controller", "stopped_early", "error_message"} <= set(
        df.columns
    )
    assert "error" not in df.columns  # renamed: it read as a tracking error
    assert list(df["controller"]) == ["passive", "pid", "lqr"]
    assert set(df["plant"]) == {"paper-consistent"}
    assert list(df["seed"]) == [comparison.scenario.sea.seed] * 3
    for name, run in comparison.runs.items():
        row = df.set_index("controller").loc[name]
        assert row["rms_roll_ss_deg"] == run.metrics["rms_roll_ss_deg"]  # repr: exact
    series = pd.read_parquet(tmp_path / "timeseries.parquet")
    n1 = comparison.reference.t.size
    assert list(series["controller"].unique()) == ["passive", "pid", "lqr"]
    assert len(series) == 3 * n1
    pid = series[series["controller"] == "pid"]
    np.testing.assert_array_equal(pid["phi_rad"], comparison.runs["pid"].result.x[:, 0])
    import pyarrow.parquet as pq

    units = json.loads(pq.read_schema(tmp_path / "timeseries.parquet").metadata[b"finroll.units"])
    assert units["phi"] == "rad" and units["tau_d"] == "N m" and units["t_s"] == "s"


def test_studies_and_sweep_tables_load_into_pandas(tmp_path):
    from finroll.report.at_sea import write_studies_report
    from finroll.studies.at_sea import run_studies

    tables = run_studies(
        tmp_path, ["pid"], seeds=2, duration=40.0, studies=["at-sea"], workers=0, progress=False
    )
    write_studies_report(tables, tmp_path)
    df = unique_columns(tmp_path / "at-sea.csv")
    assert set(df["controller"]) == {"pid"} and len(df) == 4  # ss4..ss7
    summary = unique_columns(tmp_path / "at-sea" / "summary.csv")
    assert set(summary["controller"]) == {"pid"}
    # issue 25 item 5: the at-sea outputs say where they came from
    from finroll import __version__
    from finroll.sweep.store import ResultStore

    studies = json.loads((tmp_path / "studies.json").read_text())
    assert studies["provenance"]["finroll_version"] == __version__
    assert studies["provenance"]["seeds"]["per_sea_state"] == 2
    assert "## Provenance" in (tmp_path / "report.md").read_text()
    rows = list(ResultStore(tmp_path / "at-sea" / "runs", readonly=True).rows().values())
    assert rows and all(r["finroll_version"] == __version__ for r in rows)
    options = json.loads(rows[0]["options_json"])
    assert options["class"] == "finroll.controllers.baselines.pid:PID"
    assert {"kp", "ki", "kd"} <= set(options["design"])


def test_simresult_csv_dataframe_and_xarray_agree(comparison, tmp_path):
    r = comparison.runs["lqr"].result
    r.to_csv(tmp_path / "run.csv")
    from_csv = unique_columns(tmp_path / "run.csv")
    df = r.to_dataframe()
    assert list(df.columns) == list(from_csv.columns)
    np.testing.assert_array_equal(from_csv["alpha_c_rad"].to_numpy()[:-1], r.u)
    assert math.isnan(from_csv["alpha_c_rad"].iloc[-1])  # per step: none on the last sample
    np.testing.assert_array_equal(df["tau_d_N_m"], r.tau_d)
    assert df.attrs["units"]["p_rad_s"] == "rad/s" and df.attrs["outcome"] == "ok"

    xr = pytest.importorskip("xarray")
    ds = r.to_xarray()
    assert isinstance(ds, xr.Dataset) and ds.sizes == {"controller": 1, "time": r.t.size}
    assert ds["phi"].attrs["units"] == "rad" and ds["time"].attrs["units"] == "s"
    np.testing.assert_array_equal(ds["phi"].sel(controller="lqr"), r.x[:, 0])
    both = comparison.to_xarray()
    assert list(both["controller"].values) == ["passive", "pid", "lqr"]
    ref = both["phi"].sel(controller="passive").to_numpy()
    np.testing.assert_array_equal(ref, comparison.reference.x[:, 0])


def test_comparison_dataframe_is_tidy_and_concatenates(comparison):
    a, b = comparison.to_dataframe(plant="A"), comparison.to_dataframe()
    both = pd.concat([a, b], ignore_index=True)
    assert not both.duplicated(["plant", "scenario", "seed", "controller"]).any()
    assert both.loc[1, "roll_reduction_pct"] == comparison.runs["pid"].metrics["roll_reduction_pct"]


def test_notebook_html_escapes_and_shows_the_runs(comparison):
    page = comparison._repr_html_()
    assert page.count("<tr>") == 2 + len(comparison.runs) and "roll reduction [%]" in page
    r = comparison.runs["pid"].result
    r.error, r.outcome = "<script>x</script>", "failed"
    try:
        shown = r._repr_html_()
    finally:
        r.error, r.outcome = None, "ok"
    assert "&lt;script&gt;" in shown and "<script>" not in shown


def test_passive_is_a_run_in_every_output(comparison, tmp_path):
    """Issue 25 item 2: the Summary table, metrics.csv, the DataFrame, the notebook view,
    the Dataset and the time series all list the passive reference, first, as one run."""
    from finroll.report.comparison import comparison_document, write_comparison_report

    assert "passive" not in comparison.runs  # not requested: the reference is still a run
    expected = ["passive", "pid", "lqr"]
    write_comparison_report(comparison, tmp_path)
    assert list(unique_columns(tmp_path / "metrics.csv")["controller"]) == expected
    assert list(comparison.to_dataframe()["controller"]) == expected
    assert list(comparison.to_xarray()["controller"].values) == expected
    series = pd.read_parquet(tmp_path / "timeseries.parquet")
    assert list(series["controller"].unique()) == expected
    page = comparison._repr_html_()
    assert [page.index(f"<td>{n}</td>") for n in expected] == sorted(
        page.index(f"<td>{n}</td>") for n in expected
    )
    summary = next(b for b in comparison_document(comparison).blocks if b.kind == "table")
    assert [row[0] for row in summary.rows] == expected
    data = json.loads((tmp_path / "results.json").read_text())
    assert [c["controller"] for c in data["controllers"]] == expected
    # the passive row is the reference measured against itself: its std is its own
    passive = comparison.to_dataframe().set_index("controller").loc["passive"]
    assert passive["roll_reduction_pct"] == 0.0
    std = np.std(comparison.reference.x[comparison.reference.t >= 15.0 - 1e-9, 0])
    assert passive["std_roll_ss_deg"] == pytest.approx(np.degrees(std), rel=1e-12)
