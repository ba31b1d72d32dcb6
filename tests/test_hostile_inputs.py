"""Hostile inputs of issue 19 (items 1-10 and 13) and variants, each classified by how it ends.

Every case is a command line (in this process, or in a fresh one where it could hang, exit or
crash the interpreter) or a library call with a hostile input, and the exit code, the
stderr lines and what it left behind are classified:

* ``ok``: the promised end: exit 2 and one line for bad input, 1 and one line per run for a
  failed run, 0 where the input is fine, and nothing left behind that should not be;
* ``crash``: a traceback, an "internal error", an exit by a signal or an unexpected code,
  or several lines where one was promised;
* ``hang``: no end within the case's time limit (the process is killed);
* ``silent``: exit 0 (or a value returned) where an error was due, or a result that is
  wrong (a rewritten number read back, a module imported that should not have been);
* ``wrong``: another exit code than promised, or a line that does not name the cause (the
  case's needle, in any case).

``pytest tests/test_hostile_inputs.py`` asserts ``ok`` for every case. ``python
tests/test_hostile_inputs.py`` runs them all and prints the tally by item and outcome; with
``PYTHONPATH`` at another finroll's ``src`` it measures that one (how the closing note of
issue 19 counted the cases before and after). Subprocesses run with a 2 GB address-space
limit, so a case that would allocate tens of gigabytes fails fast instead of taking the
machine.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

import finroll

SRC = Path(finroll.__file__).resolve().parents[1]  # the finroll under test (PYTHONPATH)
TESTS = Path(__file__).resolve().parent
CALM = "duration_s = 5.0\n"
SIDE_EFFECT = (
    "from pathlib import Path\nPath({mark!r}).write_text('imported')\nclass C:\n    pass\n"
)


@dataclass
class Result:
    """How one attempt ended."""

    rc: int | None  # None: it hung and was killed
    out: str = ""
    err: str = ""
    leftover: str = ""  # what it left behind that it should not have (a side effect), or ""


@dataclass(frozen=True)
class Case:
    item: str
    name: str
    run: Callable[[Path], Result]
    expect: int  # the exit code promised
    needle: str = ""  # a text the stderr line must hold
    tested_in: str = ""  # a test that makes the same attempt: counted here, run there


@dataclass
class Tally:
    outcomes: Counter[tuple[str, str]] = field(default_factory=Counter)


def classify(case: Case, res: Result) -> tuple[str, str]:
    """The outcome of one attempt and why."""
    if res.rc is None:
        return "hang", "no end within the time limit"
    err = res.err.strip()
    lines = err.splitlines()
    if "Traceback" in err or "internal error" in err:
        return "crash", err[-300:]
    if res.leftover:
        return "silent", res.leftover
    if res.rc not in (0, 1, 2):
        return "crash", f"exit {res.rc}: {err[-200:]}"
    if res.rc != case.expect:
        return ("silent" if res.rc == 0 else "wrong"), f"exit {res.rc}, not {case.expect}: {err}"
    if case.expect == 2 and len(lines) != 1:
        return "crash", f"{len(lines)} lines on stderr: {err[-300:]}"
    stray = [line for line in lines if not line.startswith("finroll")]
    if stray:  # a warning or a message that is not finroll's one line per run
        return "wrong", f"stray stderr lines: {stray[:2]}"
    if case.needle and case.needle.lower() not in err.lower():
        return "wrong", f"{case.needle!r} not in {err[-300:]!r}"
    return "ok", ""


# How the cases run ------------------------------------------------------------------------------
def in_process(argv: list[str]) -> Result:
    from finroll.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # a plugin's sys.exit that finroll let through
            rc = exc.code if isinstance(exc.code, int) else 1
        except BaseException as exc:  # classified, not hidden
            rc = 1
            err.write(f"Traceback (escaped): {type(exc).__name__}: {exc}\n")
    return Result(rc, out.getvalue(), err.getvalue())


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))


def fresh_process(
    argv: list[str],
    timeout: float = 120.0,
    env: dict[str, str] | None = None,
    cwd: Path | None = None,
) -> Result:
    paths = [str(SRC), *(env or {}).get("PYTHONPATH", "").split(os.pathsep)]
    full = {**os.environ, **(env or {}), "PYTHONPATH": os.pathsep.join(p for p in paths if p)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "finroll.cli.main", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=full,
        cwd=cwd,
        preexec_fn=_limit_memory,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return Result(None)
    return Result(proc.returncode, out, err)


def library(call: Callable[[], object]) -> Result:
    """A library call: a FinrollError (one line) is exit 2, anything else raised a crash."""
    from finroll.errors import FinrollError

    try:
        call()
    except FinrollError as exc:
        text = str(exc)
        return Result(2, err=f"finroll: {text}" if "\n" not in text else text)
    except BaseException as exc:  # classified, not hidden
        return Result(1, err=f"Traceback (escaped): {type(exc).__name__}: {exc}")
    return Result(0)


# Item 1: a tuned.toml is data ---------------------------------------------------------------------
def _tuned_module(tmp: Path, command: str) -> Result:
    site = tmp / "site"
    site.mkdir(exist_ok=True)
    mark = tmp / "imported.txt"
    (site / "sidefx19h.py").write_text(SIDE_EFFECT.format(mark=str(mark)))
    tuned = tmp / "tuned.toml"
    tuned.write_text('[controllers.pid]\ngain_scale = 0.5\n[controllers."sidefx19h:C"]\nx = 1\n')
    (tmp / "calm.toml").write_text(CALM)
    argv = {
        "compare": ["compare", "--scenario", str(tmp / "calm.toml"), "--controllers", "pid"],
        "at-sea": ["at-sea", "--controllers", "pid", "--seeds", "1", "--studies", "at-sea"],
    }[command]
    res = fresh_process([*argv, "--out", str(tmp / "o"), "--weights", str(tuned)], 300,
                        {"PYTHONPATH": str(site)})  # fmt: skip
    if mark.exists():
        res.leftover = "the module of a table was imported (its side effect ran)"
    return res


def _tuned_file(kind: str) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        path = tmp / "tuned.toml"
        if kind == "fifo":
            os.mkfifo(path)
        elif kind == "device":
            path = Path("/dev/zero")
        elif kind == "deep":
            path.write_text("[controllers.pid]\nx = " + "[" * 100_000 + "]" * 100_000 + "\n")
        elif kind == "binary":
            path.write_bytes(b"\xff\xfe\x00\x01" * 64)
        elif kind == "json-text":
            path = Path("[controllers.pid]\ngain_scale = 0.5\n")
        (tmp / "calm.toml").write_text(CALM)
        argv = ["compare", "--scenario", str(tmp / "calm.toml"), "--controllers", "pid"]
        return fresh_process([*argv, "--out", str(tmp / "o"), "--weights", str(path)], 60)

    return run


# Item 2: --fronts files -----------------------------------------------------------------------
def _point(fin: float, rr: float) -> dict:
    metrics = {"rms_fin_rate_deg_s": 1.0, "time_at_angle_limit_pct": 0.0, "stall_fraction": 0.0}
    return {"params": {"rho": 1.0}, "roll_reduction_pct": rr, "rms_fin_deg": fin, **metrics}


def _fronts_data() -> dict:
    entry = {"front": [_point(2, 4), _point(8, 16)], "best": _point(8, 16), "at_budget": None}
    return {"scenario": "paper", "authority_bound_pct": 20.0, "controllers": {"a": entry}}


def _malformed(edit: Callable[[dict], None]) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        data = _fronts_data()
        edit(data)
        path = tmp / "tune.json"
        path.write_text(json.dumps(data, allow_nan=True))
        (tmp / "calm.toml").write_text(CALM)
        argv = ["compare", "--scenario", str(tmp / "calm.toml"), "--controllers", "pid"]
        res = in_process([*argv, "--out", str(tmp / "o"), "--fronts", str(path)])
        if res.rc == 2 and (tmp / "o").exists():
            res.leftover = "a report was written before the fronts file was refused"
        if res.rc == 0 and (tmp / "o" / "report.md").exists():
            text = (tmp / "o" / "report.md").read_text()
            if "Equal fin effort" in text:
                res.leftover = "a malformed fronts file made a table"
        return res

    return run


def _set(path: tuple, value: object) -> Callable[[dict], None]:
    def edit(data: dict) -> None:
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return edit


def _fronts_file(kind: str) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        path = tmp / "tune.json"
        if kind == "fifo":
            os.mkfifo(path)
        elif kind == "device":
            path = Path("/dev/zero")
        elif kind == "deep":
            path.write_text("[" * 100_000 + "]" * 100_000)
        elif kind == "folder":
            path = tmp
        (tmp / "calm.toml").write_text(CALM)
        argv = ["compare", "--scenario", str(tmp / "calm.toml"), "--controllers", "pid"]
        return fresh_process([*argv, "--out", str(tmp / "o"), "--fronts", str(path)], 60)

    return run


# Item 3: seed ranges ---------------------------------------------------------------------------
def _tune(extra: list[str], timeout: float = 90.0) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        argv = ["tune", "--scenario", "ss6", "--controllers", "lqr,pid", "--out", str(tmp / "o")]
        return fresh_process([*argv, *extra], timeout)

    return run


def _at_sea(extra: list[str]) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        argv = ["at-sea", "--controllers", "pid", "--studies", "at-sea", "--out", str(tmp / "o")]
        res = fresh_process([*argv, "--no-progress", *extra], 120)
        if "probe" in res.out:  # it simulated (the cost probe) before refusing
            res.leftover = "the cost probe ran before the refusal"
        return res

    return run


# Item 4: plugins -------------------------------------------------------------------------------
PLUGINS = {"exits19": "import sys\nsys.exit(7)\n", "raises19": "raise RuntimeError('at import')\n",
           "aborts19": "import os\nos.abort()\n"}  # fmt: skip


def _plugin_site(tmp: Path) -> Path:
    site = tmp / "site"
    if site.exists():
        return site
    site.mkdir()
    for name, body in PLUGINS.items():
        (site / f"{name}.py").write_text(body + 'class C:\n    """A hostile plugin."""\n')
    info = site / "finroll_hostile19-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: finroll-hostile19\nVersion: 0.1\n")
    lines = "".join(f"{n} = {n}:C\n" for n in PLUGINS)
    (info / "entry_points.txt").write_text("[finroll.controllers]\n" + lines)
    return site


def _plugin(argv: list[str]) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        site = _plugin_site(tmp)
        (tmp / "calm.toml").write_text(CALM)
        full = [
            a.replace("CALM", str(tmp / "calm.toml")).replace("OUT", str(tmp / "o")) for a in argv
        ]
        return fresh_process(full, 120, {"PYTHONPATH": str(site)})

    return run


# Items 7 and 13: the sweep store ------------------------------------------------------------------
SWEEP = """
[campaign]
name = "h19"
base = "paper"
duration_s = 10.0
transient_s = 2.0
[axes]
controllers = ["passive", "pid"]
"""


def _campaign(tmp: Path) -> tuple[Path, Path]:
    cfg = tmp / "c.toml"
    cfg.write_text(SWEEP)
    out = tmp / "out"
    res = in_process(["sweep", str(cfg), "--out", str(out), "--workers", "0", "--no-progress"])
    assert res.rc == 0, res.err
    return cfg, out


def _key_only_line(tmp: Path) -> Result:
    from finroll.sweep.store import journal_line, read_table

    cfg, out = _campaign(tmp)
    key = read_table(next(out.glob("results.*")))[1]["key"]
    (out / "runs" / "_journal-000099.jsonl").write_text(journal_line({"key": key}))
    argv = ["sweep", str(cfg), "--out", str(out), "--workers", "0", "--no-progress"]
    first = in_process(argv)
    second = in_process(argv)  # every later resume too
    res = second if first.rc == 0 else first
    if first.rc == 0 and "warning" not in first.err:
        res.leftover = "a key-only line was trusted without a word"
    return Result(res.rc, res.out, res.err if first.rc else "", res.leftover)


def _hashless_part(tmp: Path) -> Result:
    from finroll.sweep.store import read_table
    from finroll.sweep.tables import encode_table

    cfg, out = _campaign(tmp)
    part = sorted((out / "runs").glob("part-*"))[0]
    rows = read_table(part)
    fmt = part.suffix.lstrip(".")
    for r in rows:
        r["roll_reduction_pct"] = 1000.0
    part.unlink()
    (out / "runs" / f"part-000001.{fmt}").write_bytes(encode_table(rows, fmt))
    res = in_process(["sweep", str(cfg), "--out", str(out), "--workers", "0", "--no-progress"])
    table = read_table(next(out.glob("results.*")))
    if any(r.get("roll_reduction_pct") == 1000.0 for r in table):
        res.leftover = "a rewritten part without a checksum was read back (+1000 %)"
    return Result(res.rc, res.out, "", res.leftover)  # its warning line is the promised one


def _duplicate_lines(tmp: Path) -> Result:
    from finroll.sweep.store import ResultStore, journal_line, read_table

    _, out = _campaign(tmp)
    rows = read_table(next(out.glob("results.*")))
    runs = tmp / "copy" / "runs"
    runs.mkdir(parents=True)
    (runs / "_journal-000001.jsonl").write_text(journal_line(rows[0]) * 2 + journal_line(rows[1]))
    with contextlib.redirect_stderr(io.StringIO()):
        ResultStore(runs, "csv").close()
    keys = [r["key"] for p in runs.glob("part-*") for r in read_table(p)]
    leftover = "" if len(keys) == len(set(keys)) == 2 else f"stored {len(keys)} rows for 2 keys"
    return Result(0, leftover=leftover)


STIFF = "duration_s = 20.0\n[initial]\nroll0_deg = 12.0\n[plant.overrides]\ninertia = 1e3\n"


def _stiff(controller: str) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        (tmp / "stiff.toml").write_text(STIFF)
        res = fresh_process(["run", "--scenario", str(tmp / "stiff.toml"), "--controller",
                             controller, "--json", str(tmp / "r.json")], 120)  # fmt: skip
        return res

    return run


def _workers_0_crash(tmp: Path) -> Result:
    cfg = tmp / "c.toml"
    cfg.write_text(SWEEP.replace('"pid"]', '"segv", "pid"]') + textwrap.dedent("""
        [controllers.segv]
        controller = "test_sweep_reliability:Misbehaving"
        options = { how = "segv", at_s = 2.0 }
    """))  # fmt: skip
    env = {"PYTHONPATH": str(TESTS)}
    argv = ["sweep", str(cfg), "--out", str(tmp / "out"), "--workers", "0", "--no-progress"]
    fresh_process(argv, 120, env)  # dies with the crash: unavoidable in this process
    return fresh_process(argv, 120, env)  # the resume: the crash costs its run only


def _dask_timeout(tmp: Path) -> Result:
    code = textwrap.dedent(f"""
        import sys, distributed
        sys.path.insert(0, {str(TESTS)!r})
        from finroll.sweep import run_campaign
        cfg = {str(tmp / "c.toml")!r}
        if __name__ == "__main__":
            with distributed.LocalCluster(n_workers=1, threads_per_worker=1,
                                          dashboard_address=None) as cluster:
                with distributed.Client(cluster) as client:
                    r = run_campaign(cfg, {str(tmp / "out")!r}, client=client, progress=False,
                                     run_timeout=20.0)
            sys.exit(1 if r.failed else 0)
    """)
    (tmp / "c.toml").write_text(SWEEP.replace('"pid"]', '"sleepy", "pid"]') + textwrap.dedent("""
        [controllers.sleepy]
        controller = "test_sweep_reliability:Misbehaving"
        options = { how = "sleep", at_s = 2.0 }
    """))  # fmt: skip
    (tmp / "run.py").write_text(code)
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    p = subprocess.Popen([sys.executable, str(tmp / "run.py")], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, cwd=tmp,
                         start_new_session=True)  # fmt: skip
    try:
        p.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        return Result(None)
    return Result(p.returncode, err="finroll: a failed run" if p.returncode == 1 else "")


# Item 8: an unreachable budget ------------------------------------------------------------------
def _budget(tmp: Path) -> Result:
    from finroll.tuned import load_tuned

    argv = ["tune", "--scenario", "paper", "--controllers", "pid", "--points", "2", "--duration",
            "30", "--workers", "0", "--no-progress", "--out", str(tmp / "o"),
            "--budget-rms-fin-deg", "1e-6"]  # fmt: skip
    res = in_process(argv)
    tuned = tmp / "o" / "tuned.toml"
    if tuned.exists():
        try:
            load_tuned(tuned)
        except ValueError as exc:
            res.leftover = f"wrote a tuned.toml that --weights rejects ({exc})"
    lines = [ln for ln in res.err.splitlines() if "over the budget" in ln or "not ok" in ln]
    return Result(res.rc, res.out, "\n".join(lines) or res.err.strip()[-200:], res.leftover)


# Item 9: LinearModel.from_json --------------------------------------------------------------------
def _linear(change: Callable[[dict], object]) -> Callable[[Path], Result]:
    def run(tmp: Path) -> Result:
        from finroll.plant.linearize import LinearModel, linearize
        from finroll.plant.params import preset

        good = linearize(preset("paper-consistent"), Ts=0.5).to_dict()
        source = change(good)

        def call() -> None:
            src = source(tmp) if callable(source) else source
            LinearModel.from_json(src)

        return library(call)

    return run


def _json(**changes: object) -> Callable[[dict], object]:
    return lambda good: json.dumps({**good, **changes}, allow_nan=True)


def _linear_file(kind: str) -> Callable[[dict], object]:
    def make(good: dict) -> Callable[[Path], object]:
        def path(tmp: Path) -> object:
            p = tmp / "lin.json"
            if kind == "binary":
                p.write_bytes(b"\xff\xfe\x00garbage")
            elif kind == "deep":
                p.write_text("[" * 100_000 + "]" * 100_000)
            elif kind == "text-as-path":
                return Path(json.dumps(good, indent=2))
            return p

        return path

    return make


# The cases -------------------------------------------------------------------------------------
CASES: list[Case] = [
    Case("1", "compare: a module:Class table, no opt-in", lambda t: _tuned_module(t, "compare"), 2,
         "--allow-code"),
    Case("1", "at-sea: a module:Class table, no opt-in", lambda t: _tuned_module(t, "at-sea"), 2,
         "--allow-code"),
    Case("1", "--weights a FIFO", _tuned_file("fifo"), 2, "FIFO"),
    Case("1", "--weights /dev/zero", _tuned_file("device"), 2, "device"),
    Case("1", "--weights nested 100,000 deep", _tuned_file("deep"), 2, "nested too deeply"),
    Case("1", "--weights binary", _tuned_file("binary"), 2, "UTF-8"),
    Case("1", "--weights TOML text as the path", _tuned_file("json-text"), 2, "not a file name"),
    Case("2", "controllers a list", _malformed(_set(("controllers",), [1, 2])), 2, "controllers"),
    Case("2", "a point a number", _malformed(_set(("controllers", "a", "front", 1), 7)), 2,
         "front[1]"),
    Case("2", "best a list", _malformed(_set(("controllers", "a", "best"), [1])), 2, "best"),
    Case("2", "authority_bound_pct a string", _malformed(_set(("authority_bound_pct",), "20")), 2,
         "authority_bound_pct"),
    Case("2", "a metric a string",
         _malformed(_set(("controllers", "a", "front", 0, "rms_fin_deg"), "2")), 2, "rms_fin_deg"),
    Case("2", "rms_fin_deg true",
         _malformed(_set(("controllers", "a", "front", 0, "rms_fin_deg"), True)), 2, "rms_fin_deg"),
    Case("2", "an unsorted front",
         _malformed(_set(("controllers", "a", "front"), [_point(8, 16), _point(2, 4)])), 2,
         "sorted"),
    Case("2", "a metric NaN",
         _malformed(_set(("controllers", "a", "front", 0, "rms_fin_deg"), float("nan"))), 2,
         "NaN"),
    Case("2", "best roll reduction +1000 %",
         _malformed(_set(("controllers", "a", "best", "roll_reduction_pct"), 1000.0)), 2, "1000"),
    Case("2", "a front metric null",
         _malformed(_set(("controllers", "a", "front", 0, "roll_reduction_pct"), None)), 2,
         "roll_reduction_pct"),
    Case("2", "--fronts a FIFO", _fronts_file("fifo"), 2, "FIFO"),
    Case("2", "--fronts /dev/zero", _fronts_file("device"), 2, "device"),
    Case("2", "--fronts nested 100,000 deep", _fronts_file("deep"), 2, "nested too deeply"),
    Case("2", "--fronts a folder", _fronts_file("folder"), 2, "folder"),
    Case("3", "tune --seeds 1-3000000000", _tune(["--seeds", "1-3000000000"]), 2, "--points"),
    Case("3", "tune --seeds 1-30000000", _tune(["--seeds", "1-30000000"]), 2, "--points"),
    Case("3", "tune --held-out-seeds 20-9000019", _tune(["--held-out-seeds", "20-9000019"]), 2,
         "--points"),
    Case("3", "tune cap names knob points", _tune(["--seeds", "1-60000", "--points", "2"]), 2,
         "4 knob points"),
    Case("3", "tune --seeds 1-5,5", _tune(["--seeds", "1-5,5"]), 2, "seed 5 appears twice"),
    Case("3", "at-sea --seeds 100000000", _at_sea(["--seeds", "100000000"]), 2, "--seeds: the"),
    Case("3", "at-sea --workers -1", _at_sea(["--workers", "-1"]), 2, "--workers"),
    Case("4", "controllers: a plugin exits at import", _plugin(["controllers"]), 0),
    Case("4", "run: a plugin exits at import",
         _plugin(["run", "--scenario", "CALM", "--controller", "exits19"]), 2, "SystemExit: 7"),
    Case("4", "run: a plugin raises at import",
         _plugin(["run", "--scenario", "CALM", "--controller", "raises19"]), 2, "RuntimeError"),
    Case("4", "compare: a plugin exits at import",
         _plugin(["compare", "--scenario", "CALM", "--controllers", "pid,exits19", "--out", "OUT"]),
         2, "SystemExit: 7"),
    Case("4", "controllers NAME: a plugin raises", _plugin(["controllers", "raises19"]), 2,
         "RuntimeError"),
    Case("4", "run pid beside the broken plugins",
         _plugin(["run", "--scenario", "CALM", "--controller", "pid"]), 0),
    Case("7", "a CRC-valid key-only journal line, resumed twice", _key_only_line, 0),
    Case("8", "tune: a budget nothing meets", _budget, 1, "over the budget"),
    Case("9", "Ts_s = -0.5", _linear(_json(Ts_s=-0.5)), 2, "Ts_s"),
    Case("9", "Ts_s = NaN", _linear(_json(Ts_s=float("nan"))), 2, "NaN"),
    Case("9", "Ts_s = true", _linear(_json(Ts_s=True)), 2, "Ts_s"),
    Case("9", "two state names for three states", _linear(_json(states=["phi", "p"])), 2,
         "states"),
    Case("9", "booleans in A", _linear(_json(A=[[True] * 3] * 3)), 2, "'A'"),
    Case("9", "an unknown preset", _linear(_json(preset="nope")), 2, "preset"),
    Case("9", "a binary file", _linear(_linear_file("binary")), 2, "UTF-8"),
    Case("9", "a file nested 100,000 deep", _linear(_linear_file("deep")), 2, "nested too deeply"),
    Case("9", "JSON text given as a path", _linear(_linear_file("text-as-path")), 2,
         "not a file name"),
    Case("13", "a rewritten part without a checksum", _hashless_part, 0),
    Case("13", "a journal line written twice", _duplicate_lines, 0),
    Case("13", "stiff plant: pid", _stiff("pid"), 1, "numerical warnings"),
    Case("13", "stiff plant: lqr", _stiff("lqr"), 1, "numerical warnings"),
    Case("13", "--workers 0: a segfaulting controller, resumed", _workers_0_crash, 1,
         tested_in="test_sweep_reliability.py::test_with_workers_0_a_segfaulting_run_costs_only_its_run"),
    Case("13", "Dask: --run-timeout in a remote worker", _dask_timeout, 1,
         tested_in="test_sweep_reliability.py::test_on_dask_the_run_timeout_stops_a_sleeping_and_a_stuck_run"),
]  # fmt: skip


def attempt(case: Case) -> tuple[str, str, float]:
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        outcome, why = classify(case, case.run(Path(tmp)))
    return outcome, why, time.monotonic() - start


@pytest.mark.parametrize("case", CASES, ids=[f"{c.item}: {c.name}" for c in CASES])
def test_hostile_input_ends_as_promised(case: Case) -> None:
    if case.tested_in:
        pytest.skip(f"the same attempt is {case.tested_in}")
    if case.name.startswith("Dask") and not _have_dask():
        pytest.skip("dask.distributed is not installed")
    outcome, why, _ = attempt(case)
    assert outcome == "ok", f"{outcome.upper()}: {why}"


def _have_dask() -> bool:
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def main() -> int:
    """Run every case, print one line each and the tally by item and outcome."""
    tally: Counter[tuple[str, str]] = Counter()
    for case in CASES:
        outcome, why, took = attempt(case)
        tally[(case.item, outcome)] += 1
        print(f"{outcome:<7} {took:6.1f} s  item {case.item:>2}: {case.name}  {why[:140]}",
              flush=True)  # fmt: skip
    kinds = ("ok", "crash", "hang", "silent", "wrong")
    print(f"\n{'item':>4} " + " ".join(f"{k:>6}" for k in kinds))
    for item in dict.fromkeys(c.item for c in CASES):
        print(f"{item:>4} " + " ".join(f"{tally[(item, k)]:>6}" for k in kinds))
    total = {k: sum(v for (_, o), v in tally.items() if o == k) for k in kinds}
    print(f"{'all':>4} " + " ".join(f"{total[k]:>6}" for k in kinds) + f"   of {len(CASES)}")
    return 0 if total["ok"] == len(CASES) else 1


if __name__ == "__main__":
    sys.exit(main())
