"""A bad controller, a bad config or a bad path costs its own run or one line, nothing more
(issue 11: items 10-13 and 15-18 on the sweep side)."""

from __future__ import annotations

import json
import math
import os
import resource
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import pytest

from finroll.cli.sweep import main as sweep_main
from finroll.controllers.base import StepResult
from finroll.errors import FinrollError, ScenarioError
from finroll.sweep import (
    load_sweep_config,
    plan_runs,
    read_results,
    run_campaign,
    sweep_config_from_dict,
)
from finroll.sweep.campaign import check_size
from finroll.sweep.plan import count_runs
from finroll.sweep.store import read_table
from finroll.sweep.worker import resolve_controller
from finroll.units import ms_to_kn

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).stem


class Misbehaving:
    """Fins at zero until ``at_s`` [s], then ``how``: "segv", "sleep" (an alarm can stop it),
    "stuck" (SIGALRM blocked: only killing the worker stops it), "swallow" (sleeps once
    and catches what the alarm raises, as a library's ``except Exception`` would) or
    "raise"; only at
    ``speed_kn`` (all speeds when 0), so other runs of a campaign behave."""

    name = "misbehaving"

    def __init__(self, problem, how="raise", at_s=5.0, speed_kn=0.0):
        self.how, self.at_s, self.Ts = how, at_s, problem.Ts
        self.active = speed_kn == 0.0 or abs(ms_to_kn(problem.params.speed) - speed_kn) < 1e-9

    def reset(self, x0, t0=0.0):
        pass

    def step(self, x, t):
        if self.active and t >= self.at_s:
            if self.how == "segv":
                os.kill(os.getpid(), signal.SIGSEGV)
            if self.how == "stuck":
                signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
            if self.how in ("sleep", "stuck"):
                time.sleep(3600)
            if self.how == "swallow":
                if not getattr(self, "slept", False):
                    self.slept = True
                    try:
                        time.sleep(3600)
                    except Exception:
                        pass
                return StepResult(0.0)
            raise RuntimeError("controller exploded")
        return StepResult(0.0)


def _config(tmp_path: Path, controllers: dict[str, dict], speeds="[18.0]", extra="") -> Path:
    tables = "".join(
        f"[controllers.{label}]\ncontroller = '{HERE}:Misbehaving'\noptions = {_inline(opts)}\n"
        for label, opts in controllers.items()
    )
    labels = ", ".join(f"'{c}'" for c in ["passive", *controllers, "pid"])
    path = tmp_path / "c.toml"
    path.write_text(
        textwrap.dedent(f"""
        [campaign]
        name = "rel"
        base = "ss5"
        duration_s = 40.0
        transient_s = 10.0
        {extra}
        [axes]
        speeds_kn = {speeds}
        controllers = [{labels}]
    """)
        + tables
    )
    return path


def _inline(options: dict) -> str:
    return "{ " + ", ".join(f"{k} = {json.dumps(v)}" for k, v in options.items()) + " }"


def _by_controller(rows: list[dict]) -> dict[tuple, dict]:
    return {(r["controller"], r["speed_kn"]): r for r in rows}


# Item 10: crash isolation and the run timeout -----------------------------------------------------
def test_a_segfaulting_run_fails_alone_and_retry_does_not_spread_it(tmp_path):
    cfg = _config(tmp_path, {"segv": {"how": "segv", "speed_kn": 12.0}}, speeds="[12.0, 18.0]")
    out = tmp_path / "out"
    report = run_campaign(cfg, out, workers=2, progress=False)
    rows = _by_controller(read_table(report.results))
    assert len(rows) == 6 and report.failed == 1
    bad = rows[("segv", 12.0)]
    assert bad["status"] == "failed" and "WorkerDiedError" in bad["error_message"]
    assert "SIGSEGV" in bad["error_message"] and "2 times" in bad["error_message"]
    for key, row in rows.items():  # passive and pid of the same task finished and are kept
        if key != ("segv", 12.0):
            assert row["status"] == "ok" and row["rms_roll_ss_deg"] > 0, key
    again = run_campaign(cfg, out, workers=2, progress=False, retry_failed=True)
    assert (again.ran, again.failed) == (1, 1)  # only the poison ran again, and failed alone
    rows2 = _by_controller(read_table(again.results))
    assert {k for k, r in rows2.items() if r["status"] != "ok"} == {("segv", 12.0)}
    for key, row in rows.items():
        if key != ("segv", 12.0):
            assert rows2[key]["worker"] == row["worker"]  # not run again


def test_run_timeout_stops_a_sleeping_and_a_stuck_run_and_keeps_the_rest(tmp_path):
    cfg = _config(tmp_path, {"sleepy": {"how": "sleep"}, "stuck": {"how": "stuck"}})
    start = time.monotonic()
    report = run_campaign(cfg, tmp_path / "out", workers=2, progress=False, run_timeout=1.5)
    took = time.monotonic() - start
    rows = _by_controller(read_table(report.results))
    assert report.ran == 4 and report.failed == 2
    sleepy, stuck = rows[("sleepy", 18.0)], rows[("stuck", 18.0)]
    for row in (sleepy, stuck):  # the pool stops the worker: also a run stuck in C code
        assert "RunTimeoutError: the run took longer than 1.5 s" in row["error_message"]
        assert "its worker was stopped" in row["error_message"]
    assert rows[("passive", 18.0)]["status"] == rows[("pid", 18.0)]["status"] == "ok"
    assert took < 60  # not an hour of sleep


def test_run_timeout_from_the_config_in_this_process(tmp_path):
    cfg = _config(tmp_path, {"sleepy": {"how": "sleep"}}, extra="run_timeout_s = 1.0")
    assert load_sweep_config(cfg).run_timeout_s == 1.0
    report = run_campaign(cfg, tmp_path / "out", workers=0, progress=False)
    rows = _by_controller(read_table(report.results))
    sleepy = rows[("sleepy", 18.0)]  # stopped by the alarm inside the run, where it slept
    assert sleepy["error_message"].startswith("RunTimeoutError at step 10 (t = 5 s)")
    assert sleepy["run_wall_s"] == pytest.approx(1.0, abs=0.3)
    assert rows[("pid", 18.0)]["status"] == "ok"
    with pytest.raises(ScenarioError, match=r"campaign\.run_timeout_s = -1 is out of range"):
        sweep_config_from_dict(
            {"campaign": {"base": "ss5", "run_timeout_s": -1}, "axes": {"controllers": ["pid"]}}
        )


def test_a_run_whose_alarm_was_caught_inside_it_is_still_timed_out(tmp_path):
    """A run that took longer than its limit is a failed run even when code inside it caught
    the alarm's exception (seen in CI: a garbage-collector callback swallowed it)."""
    cfg = _config(tmp_path, {"swallow": {"how": "swallow"}}, extra="run_timeout_s = 3.0")
    report = run_campaign(cfg, tmp_path / "out", workers=0, progress=False)
    rows = _by_controller(read_table(report.results))
    swallow = rows[("swallow", 18.0)]
    assert swallow["status"] == "failed"
    assert "RunTimeoutError: the run took longer than 3 s" in swallow["error_message"]
    assert "caught inside the run" in swallow["error_message"]
    assert swallow["roll_reduction_pct"] is None or math.isnan(swallow["roll_reduction_pct"])
    assert rows[("pid", 18.0)]["status"] == "ok" and report.failed == 1


@pytest.mark.parametrize(("workers", "limit"), [(0, 1e-9), (0, 2e-3), (2, 2e-3)])
def test_a_tiny_run_timeout_fails_runs_never_the_campaign(tmp_path, monkeypatch, workers, limit):
    """A limit shorter than the steps between runs, or than the passive reference: every
    run is stored as timed out (found by the fuzz test: a failed reference's rows were
    returned without being sent back by the pool)."""
    cfg = _config(tmp_path, {})
    with pytest.raises(ScenarioError, match="controller 'passive': RunTimeoutError"):
        run_campaign(cfg, tmp_path / "o", workers=workers, progress=False, run_timeout=1e-9)
    import finroll.sweep.campaign as campaign

    monkeypatch.setattr(campaign, "preflight", lambda *a: None)  # past the build check
    report = run_campaign(cfg, tmp_path / "o", workers=workers, progress=False, run_timeout=limit)
    rows = read_table(report.results)
    assert sorted(r["key"] for r in rows) == sorted(
        r.key for r in plan_runs(load_sweep_config(cfg))
    )
    assert all("RunTimeoutError" in r["error_message"] for r in rows if r["status"] != "ok")
    assert report.failed >= 1


def test_cli_failing_controller_exits_1_with_its_error_recorded(tmp_path, capsys):
    cfg = _config(tmp_path, {"boom": {"how": "raise"}})
    assert (
        sweep_main([str(cfg), "--out", str(tmp_path / "o"), "--workers", "0", "--no-progress"]) == 1
    )
    text = capsys.readouterr().out
    assert "3 runs: 0 already stored, 3 run now" in text and "1 failed" in text
    rows = _by_controller(read_table(tmp_path / "o" / "results.parquet"))
    assert "controller exploded" in rows[("boom", 18.0)]["error_message"]
    with pytest.raises(SystemExit, match="2"):  # argparse: usage and the reason
        sweep_main([str(cfg), "--run-timeout", "0"])
    assert "--run-timeout: must be a finite number > 0 [s]" in capsys.readouterr().err


# Item 11: size ------------------------------------------------------------------------------------
def test_campaign_size_is_counted_not_planned(tmp_path):
    raw = {
        "campaign": {"base": "ss5", "duration_s": 60.0, "transient_s": 10.0},
        "axes": {
            "sea_states": [4, 5],
            "seeds": {"start": 3, "count": 4},
            "headings_deg": [90.0, 135.0],
            "controllers": ["passive", "pid"],
            "uncertainty": {"samples": 3, "GM_rel": 0.1},
        },
    }
    cfg = sweep_config_from_dict(raw)
    assert count_runs(cfg) == len(plan_runs(cfg)) == 2 * 4 * 2 * 3 * 2
    huge = {**raw, "axes": {**raw["axes"], "seeds": {"start": 0, "count": 10**14}}}
    big = sweep_config_from_dict(huge)  # a range, never a list of 10^14 seeds
    assert count_runs(big) == 2 * 10**14 * 2 * 3 * 2
    with pytest.raises(FinrollError, match=r"has 2,400,000,000,000,000 runs .* limit of 100,000"):
        check_size(big)
    assert check_size(cfg, max_runs=96) == 96
    with pytest.raises(FinrollError, match="--max-runs"):
        run_campaign(big, tmp_path / "o", workers=0, progress=False)
    assert not (tmp_path / "o").exists()  # refused before anything was made


def test_dry_run_of_1e14_runs_is_one_line_in_bounded_memory(tmp_path):
    cfg = tmp_path / "big.toml"
    cfg.write_text(
        '[campaign]\nbase = "ss5"\n[axes]\nseeds = { start = 0, count = '
        '100000000000000 }\ncontrollers = ["passive"]\n'
    )

    def limit_memory() -> None:  # 1.5 GB of address space: planning 10^14 runs cannot fit
        resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))

    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "finroll.cli.sweep",
            str(cfg),
            "--dry-run",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=limit_memory,
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
    )
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "100,000,000,000,000 runs" in lines[0], lines
    assert "--max-runs" in lines[0]


# Item 12: errors before anything runs, one line ---------------------------------------------------
@pytest.fixture
def no_runs(monkeypatch):
    """Fail the test if any controller is built or any run starts."""
    import finroll.sweep.campaign as campaign

    monkeypatch.setattr(campaign, "preflight", lambda *a: pytest.fail("checked too late"))


def _one_line_exit_2(capsys, argv) -> str:
    assert sweep_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("finroll sweep: error: "), err
    assert "Traceback" not in err[0]
    return err[0]


def test_bad_input_is_one_line_before_any_run(tmp_path, capsys, no_runs):
    good = _config(tmp_path, {})
    garbage = tmp_path / "g.toml"
    garbage.write_bytes(bytes(range(256)) * 2)
    assert "not a TOML text file (byte 128" in _one_line_exit_2(capsys, [str(garbage)])
    assert "cannot read" in _one_line_exit_2(capsys, [str(tmp_path)])
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    assert "is a file" in _one_line_exit_2(capsys, [str(good), "--out", str(a_file)])
    line = _one_line_exit_2(capsys, [str(good), "--scheduler", "garbage://x"])
    assert "unknown protocol 'garbage'" in line and "tls" in line
    line = _one_line_exit_2(capsys, [str(good), "--scheduler", "tcp://"])
    assert "expected tcp://HOST:PORT" in line


def test_an_output_folder_that_cannot_be_written_is_one_line(
    tmp_path, capsys, no_runs, monkeypatch
):
    good, out = _config(tmp_path, {}), tmp_path / "ro"
    out.mkdir()
    if os.geteuid() != 0:  # root writes anywhere: then make the folder refuse it
        out.chmod(0o500)
    else:
        real = Path.mkdir

        def refuse(self, *args, **kwargs):
            if self == out / "runs":
                raise PermissionError(13, "Permission denied", str(self))
            return real(self, *args, **kwargs)

        monkeypatch.setattr(Path, "mkdir", refuse)
    try:
        line = _one_line_exit_2(capsys, [str(good), "--out", str(out)])
    finally:
        out.chmod(0o700)
    assert "Permission denied" in line and str(out) in line


# Item 13: strict JSON -----------------------------------------------------------------------------
def test_journal_lines_are_standard_json(tmp_path):
    from finroll.sweep.store import ResultStore

    store = ResultStore(tmp_path / "runs", "csv")
    store.append({"key": "a", "x": math.nan, "y": math.inf, "z": 1.5})
    [journal] = (tmp_path / "runs").glob("_journal-*.jsonl")
    line = journal.read_text().splitlines()[0]
    payload = line.split(" ", 1)[1]

    def no_constants(name):
        raise AssertionError(f"{name} is not JSON")

    assert json.loads(payload, parse_constant=no_constants) == {
        "key": "a",
        "x": None,
        "y": None,
        "z": 1.5,
    }
    store.close()


# Items 15 and 16: what a config may name ----------------------------------------------------------
CALLS: list = []


def record_call(*args, **kwargs):
    CALLS.append(args)


class NotAController:
    def __init__(self, *args, **kwargs):
        CALLS.append(args)


@pytest.mark.parametrize(
    ("entry", "why"),
    [
        ("os:getcwd", "builtin_function_or_method"),
        (f"{HERE}:record_call", "is function"),
        (f"{HERE}:NotAController", "not a controller class"),
        ("subprocess:Popen", "not a controller class"),
        (f"{HERE}:CALLS", "is list"),
        ("no_such_module_x:Y", "cannot import it: ModuleNotFoundError"),
    ],
)
def test_entry_points_must_be_controller_classes_checked_before_any_call(tmp_path, entry, why):
    CALLS.clear()
    with pytest.raises(FinrollError, match=why):
        resolve_controller(entry)
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[campaign]\nbase = "ss5"\nduration_s = 20.0\ntransient_s = 5.0\n[axes]\n'
        f'controllers = ["x"]\n[controllers.x]\ncontroller = "{entry}"\n'
    )
    with pytest.raises(ScenarioError, match=r"axes\.controllers: controller 'x': .*" + why):
        run_campaign(cfg, tmp_path / "o", workers=0, progress=False)
    assert CALLS == []  # nothing of it was called
    assert resolve_controller(f"{HERE}:Misbehaving") is Misbehaving


@pytest.mark.parametrize(
    "name", ["../../escaped", "/abs/path", "a/b", "..", ".", "a\\b", "c:x", "tab\there", "x" * 101]
)
def test_campaign_name_is_a_plain_file_name(name):
    with pytest.raises(ScenarioError, match=r"campaign\.name = .*plain file name"):
        sweep_config_from_dict(
            {"campaign": {"base": "ss5", "name": name}, "axes": {"controllers": ["pid"]}}
        )
    ok = sweep_config_from_dict(
        {"campaign": {"base": "ss5", "name": "run-1 (v2)"}, "axes": {"controllers": ["pid"]}}
    )
    assert ok.name == "run-1 (v2)"


# Items 17 and 18: pyarrow pin, Dask addresses -----------------------------------------------------
def test_pyarrow_is_pinned_past_the_parquet_cve():
    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    for extra in ("dev", "cluster"):
        reqs = [Requirement(r) for r in project["optional-dependencies"][extra]]
        [req] = [r for r in reqs if r.name == "pyarrow"]  # not pyarrow-stubs
        assert "14.0.0" not in req.specifier and "14.0.1" in req.specifier, extra


def test_tls_address_is_passed_through_and_tcp_is_documented(monkeypatch):
    distributed = pytest.importorskip("distributed")
    from finroll.sweep.backends import DaskBackend

    seen = []

    class FakeClient:
        def __init__(self, address, **kwargs):
            seen.append(address)

        def nthreads(self):
            return {"w": 3}

    monkeypatch.setattr(distributed, "Client", FakeClient)
    backend = DaskBackend("tls://10.0.0.5:8786")
    assert seen == ["tls://10.0.0.5:8786"] and backend.workers == 3
    docs = (ROOT / "docs" / "sweeps.md").read_text()
    assert "unauthenticated" in docs and "tls://" in docs and "config is code" in docs


@pytest.mark.skipif(
    not os.environ.get("FINROLL_SLOW_TESTS"),
    reason="opt-in: FINROLL_SLOW_TESTS=1 (Dask restarts its worker per crash: about 45 s)",
)
def test_on_dask_a_killed_task_is_split_and_only_the_poison_fails(tmp_path):
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    cfg = _config(tmp_path, {"segv": {"how": "segv", "speed_kn": 12.0}}, speeds="[12.0, 18.0]")
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 0}),
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        report = run_campaign(cfg, tmp_path / "out", client=client, progress=False)
    rows = _by_controller(read_table(report.results))
    assert "KilledWorker" in rows[("segv", 12.0)]["error_message"]
    assert rows[("passive", 12.0)]["status"] == rows[("pid", 12.0)]["status"] == "ok"


# Issue 19, item 5: killing the forkserver costs at most the runs in flight -----------------------
def _children(pid: int) -> dict[int, str]:
    """Child pid -> command line, from /proc (Linux)."""
    out = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                out[int(entry.name)] = (
                    (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
                )
        except (OSError, ValueError, IndexError):
            continue
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
def test_killing_the_forkserver_costs_at_most_the_runs_in_flight(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        '[campaign]\nname = "fk"\nbase = "ss5"\nduration_s = 60.0\ntransient_s = 10.0\n'
        '[axes]\nseeds = [1, 2, 3, 4, 5, 6]\ncontrollers = ["passive", "pid", "lqr"]\n'
    )
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    argv = [sys.executable, "-m", "finroll.cli.main", "sweep", str(cfg), "--out", str(out)]
    proc = subprocess.Popen(
        [*argv, "--workers", "2", "--no-progress"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    killed = None
    deadline = time.monotonic() + 300
    while killed is None and time.monotonic() < deadline and proc.poll() is None:
        journals = list((out / "runs").glob("_journal-*.jsonl")) if (out / "runs").is_dir() else []
        if any(j.stat().st_size > 0 for j in journals):  # rows are coming: runs are in flight
            server = [p for p, cmd in _children(proc.pid).items() if "forkserver" in cmd]
            if server:
                os.kill(server[0], signal.SIGKILL)
                killed = server[0]
        time.sleep(0.05)
    _, stderr = proc.communicate(timeout=600)
    assert killed is not None, "the campaign ended before its forkserver could be killed"
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "the forkserver of the local pool died" in lines[0], stderr
    assert proc.returncode == 0, (proc.returncode, stderr)
    rows = read_table(
        out / "results.parquet" if (out / "results.parquet").exists() else out / "results.csv"
    )
    assert len(rows) == 18 and len({r["key"] for r in rows}) == 18
    assert {r["status"] for r in rows} == {"ok"}  # the runs in flight ran again
    again = run_campaign(cfg, out, workers=0, progress=False)
    assert again.ran == 0 and again.total == 18


def test_a_forkserver_that_dies_while_its_worker_is_idle_is_reported_and_replaced():
    """The forkserver killed between two tasks (its worker idle, its exit read as the worker's).

    The idle worker is an orphan that still holds its pipe: it is killed, the one warning
    says the forkserver died, and the next task runs on a worker of a new forkserver.
    """
    import multiprocessing.forkserver as fs

    from finroll.sweep.backends import ProcessBackend
    from finroll.sweep.plan import group_tasks
    from finroll.sweep.pool import PoolWarning

    cfg = sweep_config_from_dict(
        {
            "campaign": {"name": "idle", "base": "ss5", "duration_s": 20.0, "transient_s": 5.0},
            "axes": {"seeds": [1, 2], "controllers": ["passive"]},
        }
    )
    tasks = group_tasks(plan_runs(cfg))
    assert len(tasks) == 2
    outcomes = []
    with pytest.warns(PoolWarning, match="the forkserver of the local pool died") as caught:
        for runs, rows in ProcessBackend(workers=1).results(tasks):
            outcomes.append((runs, rows))
            if len(outcomes) == 1:  # the first task's row: its worker is about to go idle
                os.kill(fs._forkserver._forkserver_pid, signal.SIGKILL)
                time.sleep(1.0)  # its "done" and the server's death reach the pool first
    assert len([w for w in caught if issubclass(w.category, PoolWarning)]) == 1
    assert [r.key for runs, _ in outcomes for r in runs] == [r.key for t in tasks for r in t.runs]
    assert all(isinstance(rows, list) and rows[0]["status"] == "ok" for _, rows in outcomes)


# Issue 19, item 13: with --workers 0 a run that crashes the process costs that run only -----------
def _sweep_cli(cfg: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT / "tests")])}
    return subprocess.run(
        [sys.executable, "-m", "finroll.cli.main", "sweep", str(cfg), "--out", str(out), *extra],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )


def test_with_workers_0_a_segfaulting_run_costs_only_its_run(tmp_path):
    cfg = _config(tmp_path, {"segv": {"how": "segv"}})
    out = tmp_path / "out"
    first = _sweep_cli(cfg, out, "--workers", "0", "--no-progress")
    assert first.returncode == -signal.SIGSEGV  # in this process: the crash takes it down
    stored = {r["controller"]: r for r in read_results(out)}
    assert set(stored) == {"passive"} and stored["passive"]["status"] == "ok"  # kept
    second = _sweep_cli(cfg, out, "--workers", "0", "--no-progress")
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 1 and len(lines) == 1, second.stderr  # one failed run
    assert "was running in the campaign process when it died" in lines[0]
    rows = {r["controller"]: r for r in read_results(out)}
    assert rows["segv"]["status"] == "failed"
    assert (
        "WorkerDiedError: the campaign process died while running this run"
        in (rows["segv"]["error_message"])
    )
    assert rows["passive"]["status"] == rows["pid"]["status"] == "ok"
    assert rows["passive"]["worker"] == stored["passive"]["worker"]  # not run again
    third = _sweep_cli(cfg, out, "--workers", "0", "--no-progress")  # settled: no crash again
    assert third.returncode == 1 and "Traceback" not in third.stderr and not third.stderr.strip()


# Issue 19, item 13: the Dask backend enforces --run-timeout in a remote worker -------------------
def test_on_dask_the_run_timeout_stops_a_sleeping_and_a_stuck_run(tmp_path):
    pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    cfg = _config(tmp_path, {"sleepy": {"how": "sleep"}, "stuck": {"how": "stuck"}})
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        start = time.monotonic()
        report = run_campaign(
            cfg, tmp_path / "out", client=client, progress=False, run_timeout=20.0
        )
        took = time.monotonic() - start
    rows = _by_controller(read_table(report.results))
    assert report.backend == "dask" and report.ran == 4 and report.failed == 2
    for label in ("sleepy", "stuck"):  # a remote worker: its child interpreter was stopped
        message = rows[(label, 18.0)]["error_message"]
        assert "RunTimeoutError: the run took longer than 20 s" in message, message
    assert rows[("passive", 18.0)]["status"] == rows[("pid", 18.0)]["status"] == "ok"
    assert rows[("pid", 18.0)]["rms_roll_ss_deg"] > 0
    assert took < 300  # not two hours of sleep


def test_an_alarm_inside_a_shielded_block_is_raised_when_the_block_ends():
    from finroll.sweep.timelimit import RunTimeoutError, TimeLimit

    with TimeLimit(0.05) as limit:
        limit.restart()
        with pytest.raises(RunTimeoutError, match=r"longer than 0\.05 s"):
            with limit.shielded():
                time.sleep(0.3)  # the alarm comes in here: held, not raised inside
                reached_the_end_of_the_block = True
        assert reached_the_end_of_the_block and limit.fired
        limit.restart()
        assert not limit.fired  # a restart forgets it


def test_an_isolated_task_kills_the_child_of_a_run_past_its_limit(tmp_path):
    """:func:`finroll.sweep.isolated.run_isolated`, in this process (what a Dask worker runs)."""
    from finroll.sweep.isolated import run_isolated
    from finroll.sweep.plan import group_tasks

    cfg = load_sweep_config(_config(tmp_path, {"sleepy": {"how": "sleep"}}))
    (task,) = group_tasks(plan_runs(cfg))
    rows = {r["controller"]: r for r in run_isolated(task, 20.0)}
    assert set(rows) == {"passive", "sleepy", "pid"}
    assert "RunTimeoutError: the run took longer than 20 s" in rows["sleepy"]["error_message"]
    assert rows["passive"]["status"] == rows["pid"]["status"] == "ok"
    assert rows["pid"]["worker"] != rows["passive"]["worker"]  # a fresh child after the kill


def test_an_isolated_child_never_started_closes_nothing_when_dropped(monkeypatch):
    import gc
    from multiprocessing import Pipe

    from finroll.sweep.isolated import ChildContext
    from finroll.sweep.pool import serve

    raised: list[object] = []
    monkeypatch.setattr(sys, "unraisablehook", raised.append)
    here, there = Pipe()
    child = ChildContext().Process(target=serve, args=(there, os.getpid()), name="x", daemon=True)
    assert child.pid is None and child.exitcode is None and not child.is_alive()
    child.join(0.01)
    child.kill()  # nothing to kill: no error
    del child
    gc.collect()
    assert not raised
    os.fstat(0), os.fstat(1), os.fstat(2)  # no descriptor of this process was closed
    here.close()
    there.close()


def test_an_isolated_child_lives_says_ready_and_ends_like_a_process():
    from multiprocessing import Pipe
    from multiprocessing.connection import wait

    from finroll.sweep.isolated import ChildContext
    from finroll.sweep.pool import serve

    here, there = Pipe()
    child = ChildContext().Process(target=serve, args=(there, os.getpid()), name="x", daemon=True)
    child.start()
    there.close()
    assert here.poll(120) and here.recv() == ("ready",)  # the interpreter is up
    assert child.is_alive() and isinstance(child.pid, int) and child.exitcode is None
    child.join(0.01)  # still running: nothing closed
    assert child.is_alive() and child.sentinel >= 0 and not wait([child.sentinel], 0.01)
    here.send(None)  # the pool's "stop"
    assert wait([child.sentinel], 60)  # readable once it has exited
    child.join(60)
    assert not child.is_alive() and child.exitcode == 0 and child.sentinel == -1
    here.close()
    crashed = ChildContext().Process(
        target=serve, args=(Pipe()[1], os.getpid()), name="y", daemon=True
    )
    crashed.start()
    crashed.kill()
    crashed.join(60)
    assert crashed.exitcode == -signal.SIGKILL and not crashed.is_alive()


def test_an_isolated_task_whose_run_kills_its_child_fails_that_run_only(tmp_path):
    from finroll.sweep.isolated import run_isolated
    from finroll.sweep.plan import group_tasks

    cfg = load_sweep_config(_config(tmp_path, {"segv": {"how": "segv"}}))
    (task,) = group_tasks(plan_runs(cfg))
    rows = {r["controller"]: r for r in run_isolated(task, 120.0)}
    message = rows["segv"]["error_message"]
    assert "WorkerDiedError" in message and "SIGSEGV" in message and "2 times" in message
    assert rows["passive"]["status"] == rows["pid"]["status"] == "ok"
