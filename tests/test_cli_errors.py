"""The command line under bad input and failing runs (issue 11, items 3, 5, 12, 13).

Usage errors: one line on stderr, exit 2, and nothing simulated (``simulate`` is replaced by a
tripwire). Failed, capsized or diverged runs: exit 1 and one line per run. JSON: standard.
"""

from __future__ import annotations

import json
import math
import os
import random
import sys

import pytest

import finroll.simulation.comparison
from finroll.cli.main import main
from finroll.controllers.base import ControllerBase, StepResult
from finroll.controllers.registry import REGISTRY, ControllerSpec
from finroll.plant.model import TRUTH_SUBSTEPS
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate
from finroll.simulation.run_size import (
    GRID_BYTES_PER_STEP,
    RUN_BYTES_PER_STEP,
    RunTooLargeError,
    check_run_size,
    memory_needed,
)

CAPSIZE = "[initial]\nroll0_deg = 90.0\nrate0_deg_s = 20.0\n"
WEEK_AT_1MS = "duration_s = 604800.0\nTs_s = 0.001\n"


def _strict(text: str):
    """Parse JSON as a strict parser does: NaN, Infinity and -Infinity are errors."""

    def refuse(name: str):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


class SimulationStarted(BaseException):
    """Raised by the tripwire (a BaseException: no handler of the CLI swallows it)."""


@pytest.fixture
def tripwire(monkeypatch):
    """Make any simulation an error: a usage error must be found before one starts."""

    def simulate_nothing(*args, **kwargs):
        raise SimulationStarted

    monkeypatch.setattr(finroll.simulation.comparison, "simulate", simulate_nothing)


def _usage_error(capsys, argv) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, (code, err)
    assert "Traceback" not in err
    return lines[0]


# Scenario files (item 12) ----------------------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "compare"])
def test_a_binary_scenario_file_is_one_line_before_anything_runs(
    tmp_path, capsys, tripwire, command
):
    path = tmp_path / "g.toml"
    path.write_bytes(random.Random(300).randbytes(300))  # like head -c 300 /dev/urandom
    argv = {
        "run": ["run", "--scenario", str(path), "--controller", "pid"],
        "compare": [
            "compare",
            "--scenario",
            str(path),
            "--controllers",
            "pid",
            "--out",
            str(tmp_path / "r"),
        ],
    }[command]
    line = _usage_error(capsys, argv)
    assert f"{path}: not UTF-8 text" in line
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"duration_s = 10.0\x00\n", "TOML syntax error"),  # UTF-8, but a NUL byte
        (b"a = " + b"[" * 5000 + b"]" * 5000, "nested too deeply"),
        (b"# " + b"x" * 1_000_001, "larger than 1000000 bytes"),
    ],
    ids=["nul byte", "deep nesting", "too large"],
)
def test_hostile_scenario_files_are_one_line(tmp_path, capsys, tripwire, content, expected):
    path = tmp_path / "s.toml"
    path.write_bytes(content)
    assert expected in _usage_error(capsys, ["run", "--scenario", str(path), "--controller", "pid"])


def test_an_unreadable_scenario_file_is_one_line(tmp_path, capsys, tripwire):
    assert "a folder, not a scenario file" in _usage_error(
        capsys, ["run", "--scenario", str(tmp_path) + "/", "--controller", "pid"]
    )
    long_name = str(tmp_path / ("x" * 5000 + ".toml"))
    assert "not a usable scenario path" in _usage_error(
        capsys, ["run", "--scenario", long_name, "--controller", "pid"]
    )


# Output paths (item 12) ------------------------------------------------------------------------
def test_out_that_is_a_file_is_refused_before_anything_runs(
    tmp_path, capsys, tripwire, monkeypatch
):
    afile = tmp_path / "afile"
    afile.write_text("keep me")
    for argv in (
        ["compare", "--scenario", "paper", "--controllers", "pid", "--out", str(afile)],
        ["compare", "--scenario", "paper", "--controllers", "pid", "--out", f"{afile}/sub"],
        ["run", "--scenario", "paper", "--controller", "pid", "--json", f"{afile}/x.json"],
        ["run", "--scenario", "paper", "--controller", "pid", "--json", str(tmp_path)],
        ["run", "--scenario", "paper", "--controller", "pid", "--plot", str(tmp_path)],
    ):
        assert "not a f" in _usage_error(capsys, argv)  # "not a folder" / "not a file"
    import finroll.studies.reproduce

    monkeypatch.setattr(finroll.studies.reproduce, "reproduce", lambda **kw: pytest.fail("ran"))
    assert "is a file, not a folder" in _usage_error(capsys, ["reproduce", "--out", str(afile)])
    assert afile.read_text() == "keep me"


def _read_only_folders(tmp_path):
    """Folders no one may write in: a chmod 555 folder (not for root), and /proc."""
    out = []
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        out.append(ro)
    if os.path.isdir("/proc/self"):
        out.append("/proc/self")  # read-only even for root
    return out


def test_a_read_only_out_is_refused_before_anything_runs(tmp_path, capsys, tripwire, monkeypatch):
    folders = _read_only_folders(tmp_path)
    if not folders:  # pragma: no cover - neither /proc nor an unprivileged user
        pytest.skip("no read-only folder on this machine")
    import finroll.studies.reproduce

    monkeypatch.setattr(finroll.studies.reproduce, "reproduce", lambda **kw: pytest.fail("ran"))
    for ro in folders:
        for argv in (
            ["compare", "--scenario", "paper", "--controllers", "pid", "--out", str(ro)],
            ["compare", "--scenario", "paper", "--controllers", "pid", "--out", f"{ro}/new/sub"],
            ["run", "--scenario", "paper", "--controller", "pid", "--json", f"{ro}/x.json"],
            ["reproduce", "--out", str(ro)],
        ):
            assert f"cannot write in {ro}" in _usage_error(capsys, argv)


# bench --steps (item 12) -----------------------------------------------------------------------
@pytest.mark.parametrize("steps", ["0", "-5", "2.5", "many"])
def test_bench_steps_must_be_a_positive_integer(capsys, monkeypatch, steps):
    import finroll.studies.bench

    monkeypatch.setattr(finroll.studies.bench, "run_bench", lambda *a, **k: pytest.fail("ran"))
    line = _usage_error(capsys, ["bench", "--controllers", "passive", "--steps", steps])
    assert line.startswith("finroll bench: error: argument --steps:") and ">= 1" in line


def test_run_bench_refuses_a_non_positive_step_count():
    from finroll.errors import ParameterError
    from finroll.studies.bench import run_bench

    for steps in (0, -5, 2.5, True):
        with pytest.raises(ParameterError, match="steps"):
            run_bench(["passive"], steps=steps)


# Run size (item 12) ----------------------------------------------------------------------------
def test_the_memory_estimate_and_its_limit():
    n = 604800 * 1000  # one week at Ts = 1 ms
    assert memory_needed(n) == n * (GRID_BYTES_PER_STEP + RUN_BYTES_PER_STEP)
    # per step, 2 S = 40 fine-grid points (S = 20 RK4 substeps), each a time and a wave moment
    assert GRID_BYTES_PER_STEP == 2 * (2 * TRUTH_SUBSTEPS) * 8 == 640
    assert memory_needed(n) == pytest.approx(1.006e12, rel=1e-3)
    with pytest.raises(RunTooLargeError, match=r"1\.01 TB of memory, above the limit of 4 GB"):
        check_run_size(604800.0, 1e-3)
    assert check_run_size(604800.0, 1e-3, limit_gb=2000.0) == memory_needed(n)
    assert check_run_size(604800.0, 1e-3, limit_gb=math.inf) == memory_needed(n)
    # a comparison keeps every run: passive plus two controllers is three
    assert check_run_size(200.0, 0.5, runs=3) == 400 * (GRID_BYTES_PER_STEP + 3 * 1024)


def test_simulate_refuses_a_run_above_its_memory_limit_before_allocating(tmp_path):
    path = tmp_path / "week.toml"
    path.write_text(WEEK_AT_1MS)
    sc = load_scenario(path)
    with pytest.raises(RunTooLargeError, match="604800000 steps"):
        simulate(None, sc)  # refused before the controller is even looked at


@pytest.mark.parametrize("command", ["run", "compare"])
def test_a_week_at_one_millisecond_is_refused_and_the_limit_can_be_raised(
    tmp_path, capsys, tripwire, command
):
    path = tmp_path / "week.toml"
    path.write_text(WEEK_AT_1MS)
    base = {
        "run": ["run", "--scenario", str(path), "--controller", "passive"],
        "compare": [
            "compare",
            "--scenario",
            str(path),
            "--controllers",
            "passive",
            "--out",
            str(tmp_path / "r"),
        ],
    }[command]
    line = _usage_error(capsys, base)
    assert "604800000 steps (604800 s at Ts = 0.001 s) would need about 1.01 TB" in line
    assert "--max-memory-gb" in line
    # raised, the limit lets it through to the (here forbidden) simulation
    with pytest.raises(SimulationStarted):
        main([*base, "--max-memory-gb", "2000"])


# Failed runs: exit 1 (items 3 and 5) -----------------------------------------------------------
class _RaisesAt10(ControllerBase):
    name = "exploding"
    exc: BaseException = RuntimeError("solver exploded")

    def __init__(self, problem, **options):
        super().__init__(problem)
        self.k = 0

    def reset(self, x0, t0=0.0):
        super().reset(x0, t0)
        self.k = 0

    def _step(self, x, t):
        self.k += 1
        if self.k > 10:
            raise self.exc
        return StepResult(u=0.0)


class _ExitsAt10(_RaisesAt10):
    name = "exits"
    exc = SystemExit(0)


@pytest.fixture
def failing(monkeypatch):
    for name, cls in (("exploding", "_RaisesAt10"), ("exits", "_ExitsAt10")):
        spec = ControllerSpec(name, f"{__name__}:{cls}", "fails at step 10")
        monkeypatch.setitem(REGISTRY, name, spec)


def test_run_of_a_failing_controller_exits_1_with_null_metrics(tmp_path, capsys, failing):
    out = tmp_path / "run.json"
    argv = ["run", "--scenario", "paper", "--controller", "exploding", "--json", str(out)]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "finroll run: exploding: RuntimeError at step 10 (t = 5 s): solver exploded" in err
    data = _strict(out.read_text())
    assert (data["outcome"], data["event_time_s"]) == ("failed", 5.0)
    assert data["metrics"]["roll_reduction_pct"] is None  # main: an 85 % look-alike
    assert data["metrics"]["n_steps"] == 10.0 and data["metrics"]["duration_s"] == 5.0
    assert data["timing"]["step_wall_ms_p50"] > 0
    assert data["notes"]["rms_roll_deg"].startswith("failed: RuntimeError at step 10")


def test_compare_exits_1_when_a_controller_fails_and_keeps_the_others(tmp_path, capsys, failing):
    """On main: exit 0, and SystemExit in a controller ended the whole comparison."""
    out = tmp_path / "r"
    argv = [
        "compare",
        "--scenario",
        "paper",
        "--controllers",
        "pid,exploding,exits,lqr",
        "--out",
        str(out),
    ]
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("wrote ") and f"files to {out}/" in captured.out
    problems = [ln for ln in captured.err.splitlines() if ln.startswith("finroll compare:")]
    assert problems == [
        "finroll compare: exploding: RuntimeError at step 10 (t = 5 s): solver exploded",
        "finroll compare: exits: SystemExit at step 10 (t = 5 s): 0",
    ]
    data = _strict((out / "results.json").read_text())
    rows = {c["controller"]: c for c in data["controllers"]}
    assert {n: r["outcome"] for n, r in rows.items()} == {
        "passive": "ok",
        "pid": "ok",
        "exploding": "failed",
        "exits": "failed",
        "lqr": "ok",
    }
    assert math.isfinite(rows["lqr"]["metrics"]["roll_reduction_pct"])
    assert rows["exits"]["metrics"]["rms_roll_deg"] is None
    report = (out / "report.md").read_text()
    assert "## Runs that stopped early" in report and "| exits | failed at 5 s |" in report


def test_what_a_user_sees_for_a_capsize(tmp_path, capsys):
    path = tmp_path / "capsize.toml"
    path.write_text(CAPSIZE)
    assert main(["run", "--scenario", str(path), "--controller", "pid", "--json", "-"]) == 1
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert lines == [
        "finroll run: pid: capsized at t = 3.5 s (end of step 6): |roll| = 127.7 deg passed the "
        "vanishing angle 125.6 deg of the truth plant's GZ curve",
        "finroll run: passive reference: capsized at t = 3.5 s (end of step 6): |roll| = 127.8 deg "
        "passed the vanishing angle 125.6 deg of the truth plant's GZ curve; every roll "
        "reduction is null",
    ]
    data = _strict(captured.out)
    assert (data["outcome"], data["event_time_s"]) == ("capsized", 3.5)
    assert all(data["metrics"][k] is None for k in ("max_roll_deg", "rms_roll_deg"))
    assert data["metrics"]["n_steps"] == 7.0
    out = tmp_path / "r"
    assert (
        main(
            ["compare", "--scenario", str(path), "--controllers", "passive,pid", "--out", str(out)]
        )
        == 1
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "finroll compare: passive: capsized at t = 3.5 s (end of step 6): |roll| = 127.8 deg "
        "passed the vanishing angle 125.6 deg of the truth plant's GZ curve",
        "finroll compare: pid: capsized at t = 3.5 s (end of step 6): |roll| = 127.7 deg "
        "passed the vanishing angle 125.6 deg of the truth plant's GZ curve",
    ]
    data = _strict((out / "results.json").read_text())
    assert data["reference"]["outcome"] == "capsized"
    assert "| pid | capsized at 3.5 s | – |" in (out / "report.md").read_text()


# Standard JSON (item 13) -----------------------------------------------------------------------
def test_every_json_output_is_standard_json(tmp_path, capsys):
    calm = tmp_path / "calm.toml"
    calm.write_text("duration_s = 10.0\n")
    assert main(["run", "--scenario", str(calm), "--controller", "pid", "--json", "-"]) == 0
    data = _strict(capsys.readouterr().out)
    assert data["metrics"]["roll_reduction_pct"] is None  # NaN on main, written as NaN
    assert data["notes"]["roll_reduction_pct"].startswith("the passive reference has no roll")
    for argv in (["linearize", "--json", "-"], ["consistency", "--json", "-"]):
        assert main(argv) == 0
        _strict(capsys.readouterr().out)
    assert (
        main(
            [
                "compare",
                "--scenario",
                str(calm),
                "--controllers",
                "passive,mpc-qp",
                "--out",
                str(tmp_path / "r"),
            ]
        )
        == 0
    )
    capsys.readouterr()
    data = _strict((tmp_path / "r" / "results.json").read_text())
    assert data["controllers"][1]["metrics"]["roll_reduction_pct"] is None


def test_sim_result_json_is_standard_even_with_nan_in_info():
    sc = load_scenario("paper").replace(duration=2.0, transient=0.0)
    from finroll.controllers.baselines import Passive

    class NaNInfo(Passive):
        def _step(self, x, t):
            return StepResult(u=0.0, info={"slack_max": math.nan, "gamma": math.inf})

    text = simulate(NaNInfo(sc.control_problem()), sc).to_json()
    data = _strict(text)
    assert data["info"][0] == {"slack_max": None, "gamma": None}
    assert data["solver_time"][0] is None  # no solver: NaN in the array, null in JSON


def test_bench_json_to_stdout_is_only_json(capsys, monkeypatch):
    import finroll.studies.bench

    monkeypatch.setattr(
        finroll.studies.bench, "time_passive_hour", lambda: 2e4
    )  # its own test's job
    assert main(["bench", "--controllers", "passive,pid", "--steps", "5", "--json", "-"]) == 0
    captured = capsys.readouterr()
    data = _strict(captured.out)  # nothing else on stdout
    rows = {r["controller"]: r for r in data["rows"]}
    assert set(rows) == {"passive", "pid"}
    assert rows["passive"]["solver_p50_ms"] is None  # no solver: NaN, written as null
    assert "p50_ms" in captured.err and "target" in captured.err  # the table went to stderr


def test_argparse_errors_are_one_line(capsys):
    for argv in (["run", "--scenario"], ["bogus"], ["run", "--nope", "1"], []):
        line = _usage_error(capsys, argv)
        assert line.startswith("finroll") and "usage:" not in line
    # found by the long fuzz: a line break inside an argument split the message
    line = _usage_error(capsys, ["consistency", "--nope", "a\rb\u2028c"])
    assert "a\\rb\\u2028c" in line
    line = _usage_error(capsys, ["run", "--scenario", "x\ny.toml", "--controller", "pid"])
    assert "x\\ny.toml: no such scenario file" in line


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))


def test_a_sample_time_so_small_the_step_count_overflows_is_one_line(tmp_path, capsys, tripwire):
    """Found by the long fuzz: Ts_s = 5e-324 made round(duration / Ts) raise OverflowError."""
    path = tmp_path / "tiny.toml"
    path.write_text("Ts_s = 5e-324\n")
    line = _usage_error(capsys, ["run", "--scenario", str(path), "--controller", "passive"])
    assert "Ts_s = 5e-324 is too small" in line
    path.write_text("duration_s = 5.0\nTs_s = 1e-300\n")
    line = _usage_error(capsys, ["run", "--scenario", str(path), "--controller", "passive"])
    assert "the run of 5e+300 steps (5 s at Ts = 1e-300 s)" in line
    # and a count so large that its bytes no longer fit a float
    path.write_text("Ts_s = 1.206541291626898e-306\n")
    line = _usage_error(capsys, ["run", "--scenario", str(path), "--controller", "passive"])
    assert "1.66e+308 steps" in line and "more than a million TB" in line
