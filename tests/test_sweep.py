"""Campaigns: config errors name the key, keys are stable, backends agree row for row, an
interrupted campaign resumes to exactly one row per run, failures are recorded, not fatal."""

from __future__ import annotations

import io
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from finroll.cli.sweep import main as sweep_main
from finroll.controllers.base import StepResult
from finroll.errors import ScenarioError
from finroll.sweep import (
    load_sweep_config,
    plan_runs,
    read_results,
    run_campaign,
    summarize,
    sweep_config_from_dict,
)
from finroll.sweep.progress import Progress
from finroll.sweep.store import ResultStore, StoreWarning, have_pyarrow, parse_journal, read_table
from finroll.units import kn_to_ms
from result_rows import result_row

ROOT = Path(__file__).resolve().parents[1]
FORMATS = [
    "csv",
    pytest.param(
        "parquet", marks=pytest.mark.skipif(not have_pyarrow(), reason="pyarrow not installed")
    ),
]
#: Columns that are not a function of the run key (wall clock, where it ran).
NOT_DETERMINISTIC = {
    "step_wall_ms_p50",
    "step_wall_ms_p95",
    "step_wall_ms_max",
    "solver_ms_p50",
    "deadline_misses",
    "deadline_miss_pct",
    "run_wall_s",
    "reference_wall_s",
    "worker",
}

SMALL = """
[campaign]
name = "t"
base = "ss5"
duration_s = {duration}
transient_s = 20.0
[axes]
sea_states = [4, 6]
seeds = {seeds}
controllers = ["passive", "pid", "lqr"]
"""


def _config(tmp_path: Path, duration: float = 60.0, seeds: str = "[1, 2]", extra: str = "") -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(SMALL.format(duration=duration, seeds=seeds) + textwrap.dedent(extra))
    return path


def _same(a: object, b: object, rel: float = 0.0) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=rel, abs_tol=0)
    return a == b


def _assert_same_rows(rows_a: list[dict], rows_b: list[dict], rel: float = 0.0) -> None:
    """Same keys and columns; values in every deterministic column bit-identical (or equal
    to ``rel`` relative where both are floats)."""
    a, b = {r["key"]: r for r in rows_a}, {r["key"]: r for r in rows_b}
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].keys() == b[key].keys()
        diff = {
            c: (a[key][c], b[key][c])
            for c in a[key].keys() - NOT_DETERMINISTIC
            if not _same(a[key][c], b[key][c], rel)
        }
        assert not diff, f"{key}: {diff}"


def _stored_keys(runs_dir: Path) -> list[str]:
    """Every key stored in the raw files of a store (parts and journals), duplicates kept."""
    keys = [r["key"] for p in sorted(runs_dir.glob("part-*")) for r in read_table(p)]
    for j in runs_dir.glob("_journal-*.jsonl"):
        keys += [r["key"] for r in parse_journal(j.read_bytes())[0]]
    return keys


# Config ------------------------------------------------------------------------------------------
def test_example_config_plans_the_product_with_stable_unique_keys():
    cfg = load_sweep_config(ROOT / "examples" / "sweep_small.toml")
    runs = plan_runs(cfg)
    n = 2 * 3 * 2 * 1 * 2 * 3  # sea states, seeds, headings, speeds, samples, controllers
    assert len(runs) == n and len({r.key for r in runs}) == n
    assert [r.key for r in plan_runs(load_sweep_config(ROOT / "examples/sweep_small.toml"))] == [
        r.key for r in runs
    ]
    nominal = [r for r in runs if dict(r.labels)["uncertainty"] == 0]
    assert all(r.scenario.truth == cfg.base.truth for r in nominal)
    drawn = {dict(r.labels)["GM_rel"] for r in runs} - {0.0}
    assert len(drawn) == 1 and abs(drawn.pop()) <= 0.10  # one non-nominal sample, in its band
    six = next(r for r in runs if dict(r.labels)["sea_state"] == 6)
    assert six.scenario.sea.significant_height == pytest.approx(5.0)  # Bales mean Hs, code 6
    assert six.scenario.sea.peak_period == pytest.approx(12.4)


def test_keys_follow_the_run_not_the_campaign_name(tmp_path):
    base = {
        "campaign": {"base": "ss5", "duration_s": 60.0, "transient_s": 20.0},
        "axes": {"seeds": [1, 2], "controllers": ["pid"]},
    }
    keys = [r.key for r in plan_runs(sweep_config_from_dict(base))]
    renamed = {**base, "campaign": {**base["campaign"], "name": "other"}}
    assert [r.key for r in plan_runs(sweep_config_from_dict(renamed))] == keys
    longer = {**base, "campaign": {**base["campaign"], "duration_s": 90.0}}
    assert not set(keys) & {r.key for r in plan_runs(sweep_config_from_dict(longer))}
    more = {**base, "axes": {"seeds": [1, 2, 3], "controllers": ["pid"]}}
    assert set(keys) < {r.key for r in plan_runs(sweep_config_from_dict(more))}


def test_grid_axes_set_hs_tp_heading_speed():
    raw = {
        "campaign": {"base": "ss5", "duration_s": 60.0, "transient_s": 20.0},
        "axes": {
            "Hs_m": [2.0, 3.0],
            "Tp_s": [9.0, 14.0],
            "headings_deg": [135.0],
            "speeds_kn": [12.0],
            "controllers": ["passive"],
        },
    }
    runs = plan_runs(sweep_config_from_dict(raw))
    assert {(r.scenario.sea.Hs, r.scenario.sea.Tp) for r in runs} == {
        (2.0, 9.0),
        (2.0, 14.0),
        (3.0, 9.0),
        (3.0, 14.0),
    }
    assert all(r.scenario.sea.sea_state is None for r in runs)
    assert all(r.scenario.sea.heading == pytest.approx(3 * math.pi / 4) for r in runs)
    assert all(r.scenario.plant.speed == pytest.approx(kn_to_ms(12.0)) for r in runs)


@pytest.mark.parametrize(
    ("toml", "path"),
    [
        ('[axes]\nseed = [1]\ncontrollers = ["pid"]', "'axes.seed' (did you mean 'seeds'?)"),
        ('[axes]\nseeds = [1, "2"]\ncontrollers = ["pid"]', "axes.seeds[1]: expected an integer"),
        ("[axes]\nseeds = [1, 1]\ncontrollers = ['pid']", "axes.seeds[1] = 1 is a duplicate"),
        ("[axes]\nHs_m = [3.0, -1.0]\ncontrollers = ['pid']", "axes.Hs_m[1] = -1.0 is out of"),
        ("[axes]\nheadings_deg = [400.0]\ncontrollers = ['pid']", "axes.headings_deg[0] = 400"),
        ("[axes]\nsea_states = [5]\nHs_m = [2.0]\ncontrollers = ['pid']", "axes.Hs_m: cannot"),
        ("[axes]\nsea_states = [8]\ncontrollers = ['pid']", "axes.sea_states[0] = 8"),
        (
            "[axes]\ncontrollers = ['passive', 'pdi']",
            "axes.controllers[1]: unknown controller 'pdi'; did you mean 'pid'?",
        ),
        ("[axes]\nseeds = [1]", "axes.controllers: required"),
        (
            "[axes]\ncontrollers = ['pid']\n[axes.uncertainty]\nsamples = 3\nGM_rel = 0.7",
            "axes.uncertainty.GM_rel = 0.7 is out of range",
        ),
        (
            "[axes]\ncontrollers = ['pid']\n[axes.uncertainty]\nsamples = 3",
            "axes.uncertainty.samples = 3: needs a nonzero half-width",
        ),
        (
            "[axes]\ncontrollers = ['pid']\n[controllers.lqr]\noptions = {R = 1}",
            "controllers.lqr: not listed in axes.controllers",
        ),
        (
            "[axes]\ncontrollers = ['pid']\n[controllers.pid]\noption = {}",
            "unknown key 'controllers.pid.option'",
        ),
    ],
)
def test_bad_config_names_the_key(tmp_path, toml, path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[campaign]\nbase = "ss5"\n' + toml)
    with pytest.raises(ScenarioError) as err:
        load_sweep_config(cfg)
    assert str(err.value).startswith(str(cfg)) and path in str(err.value)


def test_bad_campaign_section_and_base_name_the_key(tmp_path):
    with pytest.raises(ScenarioError, match=r"campaign\.base: required"):
        sweep_config_from_dict({"axes": {"controllers": ["pid"]}})
    with pytest.raises(ScenarioError, match=r"campaign\.base: unknown scenario 'ss9'"):
        sweep_config_from_dict({"campaign": {"base": "ss9"}, "axes": {"controllers": ["pid"]}})
    with pytest.raises(ScenarioError, match=r"campaign\.duration_s: expected a finite number"):
        sweep_config_from_dict({"campaign": {"base": "ss5", "duration_s": "long"}})
    with pytest.raises(ScenarioError, match=r"axes\.seeds: needs a base scenario with sea\.type"):
        sweep_config_from_dict(
            {"campaign": {"base": "paper"}, "axes": {"seeds": [1], "controllers": ["pid"]}}
        )


def test_bad_controller_option_is_caught_before_any_run(tmp_path):
    cfg = _config(tmp_path, extra="[controllers.lqr]\noptions = { R = -1.0 }\n")
    with pytest.raises(ScenarioError, match=r"controllers\.lqr\.options: controller 'lqr'"):
        run_campaign(cfg, tmp_path / "out", workers=0, progress=False)
    assert not (tmp_path / "out" / "results.csv").exists()


def test_cli_config_error_exits_2_with_one_line_naming_the_key(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(
        '[campaign]\nbase = "ss5"\n[axes]\nspeeds_kn = [12.0, 0.0]\ncontrollers = ["pid"]\n'
    )
    assert sweep_main([str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "axes.speeds_kn[1] = 0.0 is out of range" in err[0]
    good = _config(tmp_path)
    assert sweep_main([str(good), "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"]) == 2
    assert "--workers is for the local pool" in capsys.readouterr().err


# Execution ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_rows(tmp_path_factory):
    """The small campaign on the local pool of 2 workers: the reference rows."""
    tmp = tmp_path_factory.mktemp("local")
    report = run_campaign(_config(tmp), tmp / "out", workers=2, progress=False)
    assert report.backend == "process" and report.workers == 2
    assert report.ran == report.total == 12 and report.failed == 0
    rows = read_table(report.results)
    assert len({r["worker"] for r in rows}) == 2  # both workers did runs
    return rows


def test_rows_carry_keys_metrics_and_timing(local_rows):
    assert len(local_rows) == 12 and {r["status"] for r in local_rows} == {"ok"}
    for r in local_rows:
        assert r["key"].startswith(r["controller"] + "-")
        assert r["Hs_m"] == pytest.approx({4: 1.88, 6: 5.0}[r["sea_state"]])
        assert r["n_steps"] == 120 and r["step_wall_ms_p50"] > 0
        if r["controller"] == "passive":
            assert r["roll_reduction_pct"] == 0.0 and r["max_fin_deg"] == 0.0
    # roll reduction is against the passive run on the same waves: recompute it from the rows
    passive = {
        (r["sea_state"], r["seed"]): r["std_roll_ss_deg"]
        for r in local_rows
        if r["controller"] == "passive"
    }
    for r in local_rows:
        ref = passive[(r["sea_state"], r["seed"])]
        assert r["roll_reduction_pct"] == pytest.approx(100 * (1 - r["std_roll_ss_deg"] / ref))


@pytest.mark.parametrize("fmt", FORMATS)
def test_in_process_run_agrees_with_the_pool_to_rounding(tmp_path, local_rows, fmt):
    report = run_campaign(_config(tmp_path), tmp_path / "out", workers=0, fmt=fmt, progress=False)
    assert report.backend == "serial" and report.results.name == f"results.{fmt}"
    # this process's BLAS may use threads (another summation order): equal to rounding
    _assert_same_rows(read_table(report.results), local_rows, rel=1e-12)


def test_dask_local_cluster_gives_the_local_rows(tmp_path, local_rows):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        report = run_campaign(_config(tmp_path), tmp_path / "out", client=client, progress=False)
    assert report.backend == "dask" and report.workers == 2 and report.ran == 12
    rows = read_table(report.results)
    assert all(r["worker"].split(":")[1] != str(os.getpid()) for r in rows)  # ran elsewhere
    _assert_same_rows(rows, local_rows)


def test_killed_campaign_resumes_to_exactly_one_row_per_run(tmp_path):
    cfg, out = _config(tmp_path, duration=600.0, seeds="[1, 2, 3, 4, 5, 6]"), tmp_path / "out"
    total = len(plan_runs(load_sweep_config(cfg)))  # 36 runs, 12 tasks
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "finroll.cli.sweep",
            str(cfg),
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-progress",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while not (out / "runs").exists() or len(read_results(out)) < 3:  # read-only, no lock
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "no row stored within 60 s"
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its workers, no clean-up
    proc.wait()
    before = _stored_keys(out / "runs")
    assert 3 <= len(before) < total, "the kill came too late to interrupt the campaign"
    # the reported case: a zero-length part beside the journal of its generation (it used to
    # delete the journal, then fail on the part), and garbage bytes in the journal
    (out / "runs" / "part-000001.parquet").write_bytes(b"")
    with open(out / "runs" / "_journal-000001.jsonl", "ab") as fh:
        fh.write(b"\xff\xfe\x00 not a row\n")

    with pytest.warns(StoreWarning) as warned:
        report = run_campaign(cfg, out, workers=2, progress=False)
    assert len(warned) == 2 and all("_quarantine" in str(w.message) for w in warned)
    assert report.skipped == len(before) and report.ran == total - len(before)  # none lost
    keys = [r["key"] for r in read_table(report.results)]
    assert sorted(keys) == sorted(r.key for r in plan_runs(load_sweep_config(cfg)))
    raw = _stored_keys(out / "runs")
    assert len(raw) == len(set(raw)) == total  # exactly once in the store as well

    again = run_campaign(cfg, out, workers=2, progress=False)
    assert again.ran == 0 and again.skipped == total and len(_stored_keys(out / "runs")) == total


def test_exception_mid_campaign_keeps_what_finished(tmp_path, local_rows):
    cfg, out, seen = _config(tmp_path), tmp_path / "out", []

    def stop_after_five(row):
        seen.append(row["key"])
        if len(seen) == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(cfg, out, workers=0, progress=False, on_row=stop_after_five)
    assert sorted(_stored_keys(out / "runs")) == sorted(seen)
    report = run_campaign(cfg, out, workers=0, progress=False, batch_rows=2)
    assert (report.skipped, report.ran) == (5, 7)
    _assert_same_rows(read_results(out, cfg), local_rows, rel=1e-12)  # in-process BLAS
    raw = _stored_keys(out / "runs")
    assert len(raw) == len(set(raw)) == 12


class RaisingController:
    """Raises in ``step`` at 12 kn (the harness records the error), fins at zero otherwise."""

    name = "raising"

    def __init__(self, problem, **options):
        self.Ts = problem.Ts
        self.slow = abs(problem.params.speed - kn_to_ms(12.0)) < 1e-9

    def reset(self, x0, t0=0.0):
        pass

    def step(self, x, t):
        if self.slow and t >= 10.0 and not os.environ.get("FINROLL_TEST_FIXED"):
            raise RuntimeError("solver exploded")
        return StepResult(0.0)


CRASHING = """
[controllers.boom]
controller = "test_sweep:RaisingController"
"""


def _crash_config(tmp_path: Path) -> Path:
    path = tmp_path / "crash.toml"
    path.write_text(
        textwrap.dedent("""
        [campaign]
        base = "ss5"
        duration_s = 60.0
        transient_s = 20.0
        [axes]
        seeds = [1, 2]
        speeds_kn = [12.0, 18.0]
        controllers = ["passive", "boom"]
    """)
        + CRASHING
    )
    return path


def test_failed_run_is_recorded_and_the_campaign_goes_on(tmp_path):
    report = run_campaign(_crash_config(tmp_path), tmp_path / "out", workers=0, progress=False)
    rows = read_table(report.results)
    assert report.ran == 8 and report.failed == 2 and len(rows) == 8
    failed = [r for r in rows if r["status"] == "failed"]
    assert {(r["controller"], r["speed_kn"]) for r in failed} == {("boom", 12.0)}
    assert all(
        "RuntimeError" in r["error_message"] and "solver exploded" in r["error_message"]
        for r in failed
    )
    assert all(r["error_message"] == "" for r in rows if r["status"] == "ok")
    assert sweep_main([str(_crash_config(tmp_path)), "--out", str(tmp_path / "out")]) == 1


def test_retry_failed_reruns_only_the_failed_runs(tmp_path, monkeypatch):
    cfg, out = _crash_config(tmp_path), tmp_path / "out"
    first = run_campaign(cfg, out, workers=0, progress=False)
    assert first.failed == 2
    assert run_campaign(cfg, out, workers=0, progress=False).ran == 0  # failed is not missing
    monkeypatch.setenv("FINROLL_TEST_FIXED", "1")  # the cause of the failure is gone
    again = run_campaign(cfg, out, workers=0, progress=False, retry_failed=True)
    assert (again.skipped, again.ran, again.failed) == (6, 2, 0)
    rows = read_table(again.results)
    assert len(rows) == 8 and {r["status"] for r in rows} == {"ok"}
    assert len(_stored_keys(out / "runs")) == 10  # the two failed rows stay, superseded


# Store, progress, summary ------------------------------------------------------------------------
@pytest.mark.parametrize("fmt", FORMATS)
def test_store_recovers_a_journal_left_by_a_kill(tmp_path, fmt):
    rows = [
        result_row(f"k{i}", controller="1", seed=i, x=i / 3, y=math.nan, sea_state=None)
        for i in range(5)
    ]
    store = ResultStore(tmp_path / "runs", fmt, batch_rows=2)
    for r in rows:
        store.append(r)
    store._journal.close()  # a kill: no close(), the lock goes with the process
    store._lock.close()
    with open(tmp_path / "runs" / "_journal-000003.jsonl", "a") as fh:
        fh.write('{"key": "torn", "x": 1')  # a line the kill cut short
    again = ResultStore(tmp_path / "runs", fmt)
    got = again.rows()
    again.close()
    assert list(got) == [r["key"] for r in rows] and _stored_keys(tmp_path / "runs") == list(got)
    for r in rows:
        want = {**r, "y": None}  # a NaN is stored as null: "no number"
        assert all(_same(got[r["key"]][c], v) for c, v in want.items()), got[r["key"]]


def test_store_refuses_a_second_writer(tmp_path):
    with ResultStore(tmp_path / "runs", "csv"), pytest.raises(ValueError, match="another"):
        ResultStore(tmp_path / "runs", "csv")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_is_labelled_and_silent_off_a_terminal():
    tty = _Terminal()
    bar = Progress(10, done=2, failed=1, label="robustness", stream=tty)
    bar.update(3, failed=1)
    bar.close()
    assert (bar.done, bar.failed) == (5, 2)
    last = tty.getvalue().rsplit("\r", 1)[-1]
    assert last.startswith("robustness:") and "5/10" in last and "failed=2" in last
    log = io.StringIO()  # a file or a pipe: nothing at all
    quiet = Progress(10, label="robustness", stream=log)
    quiet.update(10)
    quiet.close()
    assert log.getvalue() == "" and not quiet.shown and quiet.done == 10


def test_summary_statistics_per_controller_and_hs(tmp_path):
    rng = np.random.default_rng(3)
    rows = []
    for ctrl, hs, seed in np.ndindex(2, 2, 4):
        rows.append(
            {
                "controller": ["passive", "pid"][ctrl],
                "Hs_m": [2.0, 5.0][hs],
                "Tp_s": 9.0,
                "heading_deg": 90.0,
                "speed_kn": 18.0,
                "seed": seed,
                "status": "ok",
                "rms_roll_ss_deg": float(rng.uniform(1, 3)),
                "roll_reduction_pct": float(rng.uniform(0, 40)),
            }
        )
    rows[-1] = {**rows[-1], "status": "failed"}
    summary = summarize(rows)
    assert [(s["controller"], s["Hs_m"]) for s in summary] == [
        ("passive", 2.0),
        ("passive", 5.0),
        ("pid", 2.0),
        ("pid", 5.0),
    ]
    last = summary[-1]
    ok = [r["rms_roll_ss_deg"] for r in rows[-4:-1]]
    assert (last["n_runs"], last["n_failed"]) == (4, 1)
    assert last["rms_roll_deg_mean"] == pytest.approx(sum(ok) / 3)
    assert last["rms_roll_deg_std"] == pytest.approx(np.std(ok, ddof=1))


def test_cli_runs_resumes_and_writes_the_summary(tmp_path, capsys):
    cfg, out = _config(tmp_path), tmp_path / "out"
    assert sweep_main([str(cfg), "--out", str(out), "--workers", "0", "--dry-run"]) == 0
    assert "12 runs (4 scenario points, 3 controllers); 0 stored" in capsys.readouterr().out
    assert sweep_main([str(cfg), "--out", str(out), "--workers", "0", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "| pid | 5 | 12.4 | 90 | 18 | 2 | 0 |" in text and "0 already stored" in text
    for name in ("summary.csv", "summary.md", "summary.png", "campaign.toml"):
        assert (out / name).stat().st_size > 0
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sweep_main([str(cfg), "--out", str(out), "--no-progress"]) == 0
    assert "12 already stored, 0 run now" in capsys.readouterr().out


# Issue 19, item 7: a CRC-valid line holding only a key neither supersedes a row nor breaks resume
def test_a_key_only_journal_line_does_not_break_the_next_resume(tmp_path):
    from finroll.sweep.journal import journal_line

    cfg = _config(tmp_path, duration=30.0, seeds="[1]")
    out = tmp_path / "out"
    first = run_campaign(cfg, out, workers=0, progress=False)
    before = read_table(first.results)
    victim = before[1]["key"]
    (out / "runs" / "_journal-000099.jsonl").write_text(journal_line({"key": victim}))
    with pytest.warns(StoreWarning, match="1 unreadable line"):
        again = run_campaign(cfg, out, workers=0, progress=False)
    assert (again.ran, again.failed) == (0, 0)  # nothing lost: nothing runs again
    _assert_same_rows(read_table(again.results), before)
    third = run_campaign(cfg, out, workers=0, progress=False)  # and later resumes too
    assert third.ran == 0 and len(read_table(third.results)) == len(before)


def test_progress_counts_from_its_defaults():
    p = Progress(10, enabled=False)
    assert (p.done, p.failed, p.shown) == (0, 0, False)
    p.update()
    assert (p.done, p.failed) == (1, 0)  # one run, not failed
    p.update(3, failed=2)
    assert (p.done, p.failed) == (4, 2)
    p.close()


def test_longest_first_orders_the_work_by_measured_cost() -> None:
    """Issue 24: with one run per work unit, the slow controllers' runs start first (stable
    among equals), a controller without a measured cost counts as the slowest."""
    from finroll.sweep.plan import group_tasks, longest_first

    raw = {
        "campaign": {"base": "ss5", "duration_s": 60.0, "transient_s": 20.0},
        "axes": {"seeds": [1, 2], "controllers": ["pid", "lqr", "mpc-qp"]},
    }
    tasks = group_tasks(plan_runs(sweep_config_from_dict(raw)), 1)
    order = longest_first(tasks, {"pid": 1e-4, "lqr": 2e-4, "mpc-qp": 5e-4})
    names = [t.runs[0].entry.controller for t in order]
    assert names == ["mpc-qp", "mpc-qp", "lqr", "lqr", "pid", "pid"]
    seeds = [dict(t.runs[0].labels)["seed"] for t in order]
    assert seeds == [1, 2, 1, 2, 1, 2]  # stable: plan order among equal costs
    assert sorted(t.keys for t in order) == sorted(t.keys for t in tasks)
    unmeasured = longest_first(tasks, {"pid": 1e-4})
    assert [t.runs[0].entry.controller for t in unmeasured][-2:] == ["pid", "pid"]


def test_a_summary_of_many_entries_keeps_its_panels(tmp_path):
    """60 entries (a training campaign of ``finroll rrd-study``): the legend goes below the
    panels and the figure grows, so the panels keep their size (matplotlib warned that
    constrained_layout collapsed them when the legend sat inside the first panel)."""
    import warnings

    from matplotlib.image import imread

    from finroll.sweep.summary import plot_summary, summarize

    rows = [
        {
            "controller": f"c{i}",
            "Hs_m": hs,
            "Tp_s": 8.0,
            "heading_deg": 90.0,
            "speed_kn": 15.0,
            "status": "ok",
            "rms_roll_ss_deg": 1.0 + i / 60,
            "roll_reduction_pct": float(i),
        }
        for i in range(60)
        for hs in (2.0, 4.0)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path = plot_summary(summarize(rows), tmp_path / "s.png")
    height, width = imread(path).shape[:2]
    assert width == 1200 and height == round(120 * (4.2 + 0.2 * 20))  # 20 legend rows of 3
