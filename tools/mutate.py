"""Mutation testing of finroll's core modules against each module's own tests.

One change per mutant, made on the module's syntax tree:

* ``compare``: a comparison negated (``<`` -> ``>=``, ``==`` -> ``!=``, ``in`` -> ``not in``)
  and, for ``< <= > >=``, moved across its boundary (``<`` -> ``<=``);
* ``constant``: a number times 1.1 (an integer plus 1, a zero made 1);
* ``operator``: ``+ -`` swapped, ``* /`` swapped, ``**`` and ``//`` made ``*``, ``and`` and
  ``or`` swapped (also in augmented assignments);
* ``unary``: a unary minus or a ``not`` dropped;
* ``assign``: an assignment inside a function dropped (replaced by ``pass``).

Each mutant is compiled into the module through an import hook in a forked child of this
process (numpy, scipy and CasADi are imported once, here), which runs the module's own test
files with pytest and a timeout. A mutant is killed when the tests fail, error or time out.
Surviving mutants listed in ``mutation_equivalents.toml`` (beside this file, each with the
reason it cannot change behaviour) are equivalent; the score is killed / (total - equivalent).

Usage (from the repository root; see docs/mutation-testing.md)::

    python tools/mutate.py                   # every module, one after the other
    python tools/mutate.py lift actuator     # some modules
    python tools/mutate.py --survivors waves # only last run's survivors (and timeouts)
    python tools/mutate.py --list model      # print the mutants, run nothing
    python tools/mutate.py --summary         # the table of the saved results

Results go to ``.mutation/<module>.json`` (ignored by git). Linux only (it forks).
"""

from __future__ import annotations

import argparse
import ast
import copy
import hashlib
import importlib
import importlib.abc
import importlib.util
import json
import os
import signal
import sys
import time
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = Path(__file__).resolve().parent / "mutation_equivalents.toml"
RESULTS = ROOT / ".mutation"

#: module short name -> (dotted module name, its own test files)
MODULES: dict[str, tuple[str, tuple[str, ...]]] = {
    "lift": ("finroll.plant.lift", ("tests/plant/test_lift.py",)),
    "actuator": ("finroll.plant.actuator", ("tests/plant/test_actuator.py",)),
    "waves": (
        "finroll.plant.waves",
        ("tests/plant/test_waves.py", "tests/plant/test_sea_protocol.py"),
    ),
    "spectra": ("finroll.plant.spectra", ("tests/plant/test_waves.py",)),
    "derivations": (
        "finroll.plant.derivations",
        ("tests/plant/test_derivations.py", "tests/plant/test_params.py"),
    ),
    "params": ("finroll.plant.params", ("tests/plant/test_params.py",)),
    "model": ("finroll.plant.model", ("tests/plant/test_model.py",)),
    "linearize": ("finroll.plant.linearize", ("tests/plant/test_linearize.py",)),
    "lipschitz": ("finroll.plant.lipschitz", ("tests/plant/test_lipschitz.py",)),
    "metrics": ("finroll.simulation.metrics", ("tests/test_metrics.py",)),
    "baselines": ("finroll.controllers.baselines.pid", ("tests/controllers/test_baselines.py",)),
    "lqr": ("finroll.controllers.baselines.lqr", ("tests/controllers/test_baselines.py",)),
}

#: The test files of each package whose modules are mutated one by one (``GROUPS``).
_PACKAGE_TESTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "sweep": (
        "sweep",
        (
            "tests/test_store_faults.py",
            "tests/test_sweep_rows.py",
            "tests/test_sweep_reliability.py",
            "tests/test_sweep.py",
            "tests/fuzz/test_fuzz_sweep_config.py",
        ),
    ),
    "tuning": (
        "studies/tuning",
        ("tests/test_tune.py", "tests/test_equal_effort.py", "tests/test_tuned.py"),
    ),
    "estimation": (
        "estimation",
        (
            "tests/estimation/test_filters.py",
            "tests/estimation/test_sensors.py",
            "tests/estimation/test_closed_loop.py",
        ),
    ),
    "simulation": (
        "simulation",
        (
            "tests/test_harness.py",
            "tests/test_outcomes.py",
            "tests/test_runner.py",
            "tests/test_metrics.py",
            "tests/estimation/test_sensors.py",
        ),
    ),
}


def _tests(path: str, *names: str) -> tuple[str, ...]:
    return tuple(f"{path}::{n}" for n in names)


_SWEEP, _RELIABILITY = "tests/test_sweep.py", "tests/test_sweep_reliability.py"
#: The in-process pool and timeout tests (tests that run finroll in a subprocess, or on a
#: Dask cluster, run the unmutated module there and kill nothing: they are left out).
_POOL = (
    *_tests(
        _RELIABILITY,
        "test_a_segfaulting_run_fails_alone_and_retry_does_not_spread_it",
        "test_run_timeout_stops_a_sleeping_and_a_stuck_run_and_keeps_the_rest",
        "test_run_timeout_from_the_config_in_this_process",
        "test_a_run_whose_alarm_was_caught_inside_it_is_still_timed_out",
        "test_a_tiny_run_timeout_fails_runs_never_the_campaign",
        "test_cli_failing_controller_exits_1_with_its_error_recorded",
        "test_an_alarm_inside_a_shielded_block_is_raised_when_the_block_ends",
    ),
    *_tests(
        _SWEEP,
        "test_rows_carry_keys_metrics_and_timing",
        "test_in_process_run_agrees_with_the_pool_to_rounding",
        "test_exception_mid_campaign_keeps_what_finished",
        "test_failed_run_is_recorded_and_the_campaign_goes_on",
    ),
    "tests/test_sweep_rows.py",
)
_CONFIG = (
    "tests/fuzz/test_fuzz_sweep_config.py",
    *_tests(
        _SWEEP,
        "test_example_config_plans_the_product_with_stable_unique_keys",
        "test_keys_follow_the_run_not_the_campaign_name",
        "test_grid_axes_set_hs_tp_heading_speed",
        "test_bad_config_names_the_key",
        "test_bad_campaign_section_and_base_name_the_key",
        "test_bad_controller_option_is_caught_before_any_run",
        "test_cli_config_error_exits_2_with_one_line_naming_the_key",
    ),
    *_tests(
        _RELIABILITY,
        "test_campaign_size_is_counted_not_planned",
        "test_dry_run_of_1e14_runs_is_one_line_in_bounded_memory",
        "test_bad_input_is_one_line_before_any_run",
        "test_entry_points_must_be_controller_classes_checked_before_any_call",
        "test_campaign_name_is_a_plain_file_name",
        "test_tls_address_is_passed_through_and_tcp_is_documented",
    ),
)
_STORE = (
    "tests/test_store_faults.py",
    *_tests(
        _SWEEP,
        "test_store_recovers_a_journal_left_by_a_kill",
        "test_store_refuses_a_second_writer",
        "test_a_key_only_journal_line_does_not_break_the_next_resume",
        "test_retry_failed_reruns_only_the_failed_runs",
    ),
    *_tests(
        _RELIABILITY,
        "test_journal_lines_are_standard_json",
        "test_an_output_folder_that_cannot_be_written_is_one_line",
        "test_with_workers_0_a_segfaulting_run_costs_only_its_run",
    ),
)
#: Modules of a package tested by a part of its tests (the files and tests that exercise
#: them in this process; the others add minutes per surviving mutant and kill nothing more).
_MODULE_TESTS: dict[str, tuple[str, ...]] = {
    "sweep-tables": ("tests/test_store_faults.py", "tests/test_sweep_rows.py"),
    "sweep-journal": ("tests/test_store_faults.py", "tests/test_sweep_rows.py"),
    "sweep-store": _STORE,
    "sweep-config": _CONFIG,
    "sweep-checks": _CONFIG,
    "sweep-plan": _CONFIG,
    "sweep-pool": _POOL,
    "sweep-backends": (
        *_POOL,
        *_tests(_SWEEP, "test_dask_local_cluster_gives_the_local_rows"),
        *_tests(_RELIABILITY, "test_on_dask_the_run_timeout_stops_a_sleeping_and_a_stuck_run"),
    ),
    "sweep-timelimit": _POOL,
    "sweep-worker": _POOL,
    "sweep-isolated": _tests(
        _RELIABILITY,
        "test_an_isolated_child_never_started_closes_nothing_when_dropped",
        "test_an_isolated_child_lives_says_ready_and_ends_like_a_process",
        "test_an_isolated_task_kills_the_child_of_a_run_past_its_limit",
        "test_an_isolated_task_whose_run_kills_its_child_fails_that_run_only",
    ),
    "sweep-summary": (
        *_tests(
            _SWEEP,
            "test_summary_statistics_per_controller_and_hs",
            "test_cli_runs_resumes_and_writes_the_summary",
        ),
        "tests/test_sweep_rows.py",
    ),
    "sweep-progress": _tests(
        _SWEEP,
        "test_progress_bar_is_labelled_and_silent_off_a_terminal",
        "test_progress_counts_from_its_defaults",
    ),
    "sweep-campaign": (_SWEEP, *_POOL, *_STORE[1:], *_CONFIG[1:]),
    "tuning-tune": ("tests/test_tune.py",),
}
#: group name -> its module short names (``python tools/mutate.py sweep`` runs them all).
GROUPS: dict[str, list[str]] = {}
for _group, (_folder, _tests) in _PACKAGE_TESTS.items():
    for _file in sorted((ROOT / "src" / "finroll" / _folder).glob("*.py")):
        if _file.name == "__init__.py" or (_group == "simulation" and _file.stem == "metrics"):
            continue  # simulation/metrics.py is "metrics" above, with its own tests
        _short = f"{_group}-{_file.stem}"
        _dotted = ".".join(("finroll", *Path(_folder).parts, _file.stem))
        MODULES[_short] = (_dotted, _MODULE_TESTS.get(_short, _tests))
        GROUPS.setdefault(_group, []).append(_short)

_NEGATE = {
    ast.Lt: ast.GtE, ast.LtE: ast.Gt, ast.Gt: ast.LtE, ast.GtE: ast.Lt, ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is, ast.In: ast.NotIn, ast.NotIn: ast.In,
}  # fmt: skip
_BOUNDARY = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt}
_BINOP = {
    ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
    ast.Pow: ast.Mult, ast.FloorDiv: ast.Mult,
}  # fmt: skip
_BOOLOP = {ast.And: ast.Or, ast.Or: ast.And}
_PREIMPORT = ("numpy", "scipy.integrate", "scipy.optimize", "scipy.signal", "scipy.stats",
              "casadi", "control", "pytest")  # fmt: skip


@dataclass(frozen=True)
class Mutant:
    """One mutation: the ``index``-th node of the module's walk, changed as ``kind`` says."""

    index: int
    kind: str
    lineno: int
    where: str  # enclosing function or class, "<module>" at the top level
    before: str
    after: str

    @property
    def key(self) -> str:
        """Identity that survives edits elsewhere in the file (line numbers do not)."""
        return f"{self.where} | {self.before} -> {self.after}"


def _nodes(tree: ast.AST) -> Iterator[tuple[ast.AST, str, bool]]:
    """Every node with its enclosing function name, skipping annotations, docstrings and
    f-strings; the flag says whether the node lies inside a function body."""

    def walk(node: ast.AST, where: str, in_def: bool) -> Iterator[tuple[ast.AST, str, bool]]:
        yield node, where, in_def
        if isinstance(node, ast.JoinedStr):
            return
        for name, value in ast.iter_fields(node):
            if name in ("annotation", "returns", "decorator_list", "type_comment"):
                continue
            children = value if isinstance(value, list) else [value]
            for i, child in enumerate(children):
                if not isinstance(child, ast.AST):
                    continue
                if _is_docstring(node, name, i, child):
                    continue
                if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                    yield from walk(child, f"{where}.{child.name}".lstrip("."), True)
                elif isinstance(child, ast.ClassDef):
                    yield from walk(child, f"{where}.{child.name}".lstrip("."), in_def)
                else:
                    yield from walk(child, where, in_def)

    yield from walk(tree, "", False)


def _is_docstring(parent: ast.AST, field: str, i: int, child: ast.AST) -> bool:
    return (
        field == "body"
        and i == 0
        and isinstance(parent, ast.Module | ast.ClassDef | ast.FunctionDef)
        and isinstance(child, ast.Expr)
        and isinstance(child.value, ast.Constant)
        and isinstance(child.value.value, str)
    )


def _mutations(node: ast.AST, in_def: bool) -> Iterator[tuple[str, ast.AST]]:
    """(kind, replacement node) for each mutation of ``node``; the replacement is a copy."""
    if isinstance(node, ast.Compare):
        for j, op in enumerate(node.ops):
            for kind, table in (("compare", _NEGATE), ("boundary", _BOUNDARY)):
                if type(op) in table:
                    new = copy.deepcopy(node)
                    new.ops[j] = table[type(op)]()
                    yield kind, new
    elif isinstance(node, ast.BinOp | ast.AugAssign) and type(node.op) in _BINOP:
        new = copy.deepcopy(node)
        new.op = _BINOP[type(node.op)]()
        yield "operator", new
    elif isinstance(node, ast.BoolOp):
        new = copy.deepcopy(node)
        new.op = _BOOLOP[type(node.op)]()
        yield "operator", new
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.Not):
        yield "unary", copy.deepcopy(node.operand)
    elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
        v = node.value
        if isinstance(v, int):
            new_value: float = v + 1
        else:
            new_value = v * 1.1 if v != 0 else 1.0
        yield "constant", ast.Constant(new_value)
    if in_def and isinstance(node, ast.Assign | ast.AugAssign | ast.AnnAssign):
        if getattr(node, "value", None) is not None:
            yield "assign", ast.Pass()


def list_mutants(source: str) -> list[Mutant]:
    """All mutants of a module's source."""
    out = []
    for index, (node, where, in_def) in enumerate(_nodes(ast.parse(source))):
        for kind, new in _mutations(node, in_def):
            before = ast.unparse(node).splitlines()[0]
            after = ast.unparse(new).splitlines()[0] if not isinstance(new, ast.Pass) else "pass"
            out.append(Mutant(index, kind, node.lineno, where or "<module>", before, after))
    return out


def mutated_code(source: str, path: str, mutant: Mutant) -> object:
    """The module compiled with ``mutant`` applied."""
    tree = ast.parse(source)
    for index, (node, _where, in_def) in enumerate(_nodes(tree)):
        if index != mutant.index:
            continue
        for kind, new in _mutations(node, in_def):
            after = ast.unparse(new).splitlines()[0] if not isinstance(new, ast.Pass) else "pass"
            if kind == mutant.kind and after == mutant.after:
                _replace(tree, node, new)
                return compile(ast.fix_missing_locations(tree), path, "exec")
    raise LookupError(f"mutant not found: {mutant}")


def _replace(tree: ast.AST, old: ast.AST, new: ast.AST) -> None:
    ast.copy_location(new, old)
    for parent in ast.walk(tree):
        for name, value in ast.iter_fields(parent):
            if value is old:
                setattr(parent, name, new)
                return
            if isinstance(value, list) and any(v is old for v in value):
                value[[id(v) for v in value].index(id(old))] = new
                return
    raise LookupError("node has no parent")


class _MutantFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Serves one module's mutated code object in place of its file."""

    def __init__(self, name: str, path: str, code: object) -> None:
        self.name, self.path, self.code = name, path, code

    def find_spec(self, fullname, path, target=None):
        if fullname != self.name:
            return None
        return importlib.util.spec_from_file_location(fullname, self.path, loader=self)

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        exec(self.code, module.__dict__)


class _FastestFirst:
    """pytest plugin: runs the tests fastest first (times from the unmutated run), and records
    each test's time when asked, so that a killed mutant usually dies within a second."""

    def __init__(self, durations: dict[str, float], record_to: str | None = None) -> None:
        self.durations, self.record_to, self.seen = durations, record_to, {}

    def pytest_collection_modifyitems(self, items: list) -> None:
        items.sort(key=lambda item: self.durations.get(item.nodeid, 0.0))

    def pytest_runtest_logreport(self, report) -> None:
        self.seen[report.nodeid] = self.seen.get(report.nodeid, 0.0) + report.duration

    def pytest_sessionfinish(self) -> None:
        if self.record_to is not None:
            Path(self.record_to).write_text(json.dumps(self.seen))


def run_tests(tests: tuple[str, ...], timeout: float, hook: _MutantFinder | None,
              order: _FastestFirst) -> str:  # fmt: skip
    """Run ``tests`` in a forked child (with the mutant's hook): passed, failed or timeout."""
    pid = os.fork()
    if pid == 0:  # child
        try:
            signal.setitimer(signal.ITIMER_REAL, timeout)  # SIGALRM ends a hung child
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            if hook is not None:
                sys.meta_path.insert(0, hook)
            import pytest

            args = [*tests, "-x", "-q", "-p", "no:cacheprovider"]
            os._exit(int(pytest.main(args, plugins=[order])))
        except BaseException:  # any failure in the child kills the mutant
            os._exit(3)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        return "timeout" if os.WTERMSIG(status) == signal.SIGALRM else "failed"
    return "passed" if os.WEXITSTATUS(status) == 0 else "failed"


def load_equivalents() -> dict[str, dict[str, str]]:
    """``module short name -> {mutant key: reason}`` from mutation_equivalents.toml."""
    data = tomllib.loads(EQUIVALENTS.read_text(encoding="utf-8")) if EQUIVALENTS.exists() else {}
    return {m: {e["key"]: e["reason"] for e in entries} for m, entries in data.items()}


def _digest(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _identities(mutants: list) -> list[str]:
    """Each mutant's key with its rank among mutants of the same key (``key#0``, ``key#1``):
    unlike the node index, unchanged by edits elsewhere in the module."""
    seen: dict[str, int] = {}
    out = []
    for m in mutants:
        key = m["key"] if isinstance(m, dict) else m.key
        out.append(f"{key}#{seen.get(key, 0)}")
        seen[key] = seen.get(key, 0) + 1
    return out


def run_module(short: str, *, survivors_only: bool, timeout: float | None) -> dict:
    """Mutate one module, run its tests per mutant, write and return the results."""
    name, tests = MODULES[short]
    path = ROOT / "src" / Path(*name.split(".")).with_suffix(".py")
    source = path.read_text(encoding="utf-8")
    mutants = list_mutants(source)
    out_file = RESULTS / f"{short}.json"
    previous = json.loads(out_file.read_text()) if out_file.exists() else {}
    saved = previous.get("mutants", [])
    old = dict(zip(_identities(saved), saved, strict=True))

    RESULTS.mkdir(exist_ok=True)
    times_file = RESULTS / f"{short}.times.json"
    t0 = time.perf_counter()
    if run_tests(tests, 600.0, None, _FastestFirst({}, str(times_file))) != "passed":
        raise SystemExit(f"{short}: the unmutated module fails its tests {tests}")
    baseline = time.perf_counter() - t0
    order = _FastestFirst(json.loads(times_file.read_text()))
    limit = timeout if timeout is not None else max(10.0, 4.0 * baseline)
    print(f"{short}: {len(mutants)} mutants, tests {baseline:.1f} s, timeout {limit:.0f} s")

    results = []
    for k, (m, identity) in enumerate(zip(mutants, _identities(mutants), strict=True), 1):
        prior = old.get(identity)
        if survivors_only and prior is not None and prior["result"] == "failed":
            results.append(prior)
            continue
        hook = _MutantFinder(name, str(path), mutated_code(source, str(path), m))
        result = run_tests(tests, limit, hook, order)
        results.append({**m.__dict__, "key": m.key, "result": result})
        if result == "passed":
            print(f"  [{k}/{len(mutants)}] survived  line {m.lineno}: {m.before} -> {m.after}")
    summary = summarise(short, results)
    files = dict.fromkeys(ROOT / t.split("::")[0] for t in tests)  # a node id's file
    digest = _digest([path, *files])
    out_file.write_text(json.dumps({"digest": digest, **summary, "mutants": results}, indent=1))
    return summary


def summarise(short: str, results: list[dict]) -> dict:
    """Counts and score of one module's results, with its equivalent mutants applied."""
    equivalents = load_equivalents().get(short, {})
    survived = [r for r in results if r["result"] == "passed"]
    equivalent = [r for r in survived if r["key"] in equivalents]
    stale = sorted(set(equivalents) - {r["key"] for r in survived})
    total = len(results)
    killed = total - len(survived)
    denominator = total - len(equivalent)
    return {
        "module": short,
        "total": total,
        "killed": killed,
        "equivalent": len(equivalent),
        "survived": len(survived) - len(equivalent),
        "score_pct": 100.0 * killed / denominator if denominator else 100.0,
        "stale_equivalents": stale,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help=f"short names or groups ({', '.join(GROUPS)}), default all: "
                             f"{', '.join(MODULES)}")  # fmt: skip
    parser.add_argument("--survivors", action="store_true",
                        help="re-run only the last run's survivors and timeouts")  # fmt: skip
    parser.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    parser.add_argument("--summary", action="store_true",
                        help="print the table of the saved results, run nothing")  # fmt: skip
    parser.add_argument("--timeout", type=float, help="seconds per mutant (default 4x tests)")
    args = parser.parse_args(argv)
    names = [n for m in args.modules for n in GROUPS.get(m, [m])]
    unknown = sorted(set(names) - set(MODULES))
    if unknown:
        known = ", ".join([*MODULES, *GROUPS])
        parser.error(f"unknown module {unknown[0]!r}; known: {known}")
    os.chdir(ROOT)
    sys.path.insert(0, str(ROOT / "src"))
    modules = names or list(MODULES)
    if args.list:
        for short in modules:
            name = MODULES[short][0]
            source = (ROOT / "src" / Path(*name.split(".")).with_suffix(".py")).read_text()
            for m in list_mutants(source):
                print(f"{short}:{m.lineno} [{m.kind}] {m.key}")
        return 0
    # the heavy imports once, before forking (never finroll itself: each child imports it)
    for heavy in () if args.summary else _PREIMPORT:
        importlib.import_module(heavy)

    if args.summary:
        rows = []
        for short in modules:
            if not (RESULTS / f"{short}.json").exists():
                parser.error(f"no saved results for {short!r}: run it first")
            saved = json.loads((RESULTS / f"{short}.json").read_text())
            rows.append(summarise(short, saved["mutants"]))
            for r in saved["mutants"]:
                if r["result"] == "passed" and r["key"] not in load_equivalents().get(short, {}):
                    print(f"{short}:{r['lineno']} survived: {r['key']}")
    else:
        rows = [run_module(m, survivors_only=args.survivors, timeout=args.timeout) for m in modules]
    total = [sum(r[k] for r in rows) for k in ("killed", "total", "equivalent", "survived")]
    rows.append({**summarise("all", []), "killed": total[0], "total": total[1],
                 "equivalent": total[2], "survived": total[3],
                 "score_pct": 100.0 * total[0] / (total[1] - total[2])})  # fmt: skip
    print(f"\n{'module':<12} {'killed':>6} {'total':>6} {'equiv':>6} {'left':>5} {'score':>7}")
    for r in rows:
        print(f"{r['module']:<12} {r['killed']:>6} {r['total']:>6} {r['equivalent']:>6} "
              f"{r['survived']:>5} {r['score_pct']:>6.1f}%")  # fmt: skip
        if r["stale_equivalents"]:
            print(f"  listed as equivalent but killed or gone: {r['stale_equivalents']}")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # fork-safe BLAS, one core per run
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"  # no benchmark, dask or hypothesis plugin
    sys.exit(main())
