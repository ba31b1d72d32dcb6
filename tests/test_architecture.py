"""Checks that keep the house as docs/architecture.md describes it.

* no source file over 400 lines (a module with one job fits);
* the imports that run (at module level or inside a function, not those under
  ``TYPE_CHECKING``) go down the floors of docs/architecture.md; those at module level close
  no circle, and the one closed by an import inside a function is named (``LAZY_CIRCLES``);
* nothing in ``simulation/``, ``estimation/``, ``controllers/`` or ``gym/`` reads the raw
  scenario: a run reads the :class:`~finroll.scenario.ResolvedScenario` (checked by reading
  the code, and by running every part of a run on a resolved scenario whose raw scenario
  refuses to be read);
* no module outside ``plant/`` tests the type of a sea (``isinstance`` on a sea class, a
  ``type(sea)`` lookup): the :class:`~finroll.plant.sea.Sea` protocol answers.
"""

from __future__ import annotations

import ast
import math
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "finroll"
#: The largest module, in lines (docs/architecture.md, "Checks that keep it so").
MAX_LINES = 400
#: The floors of docs/architecture.md: a module imports (at run time) only from its own floor
#: and the ones below. The package root is the lazy facade of the public names (exempt).
FLOORS = {
    "errors": 1,
    "units": 1,
    "validate": 2,
    "io": 2,
    "inputs": 2,
    "folders": 2,
    "csvtable": 2,
    "progress": 2,
    "fields": 2,
    "provenance": 2,
    "cache": 2,
    "statistics": 2,
    "plant": 3,
    "controllers": 4,
    "paper": 4,
    "estimation": 5,
    "scenario": 6,
    "tuned": 6,
    "variants": 6,
    "variant_runs": 6,
    "simulation": 7,
    "sweep": 8,
    "studies": 9,
    "export": 9,
    "report": 10,
    "cli": 11,
    "gym": 11,
}
#: Where a run is made: these read the resolved scenario, never the raw one.
RUN_SIDE = ("simulation", "estimation", "controllers", "gym")
SEA_CLASSES = {"RegularWave", "IrregularSea"}


def _modules() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def _name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _floor(module: str) -> int | None:
    parts = module.split(".")
    return None if len(parts) < 2 else FLOORS[parts[1]]


def _exists(module: str) -> bool:
    base = SRC.parent / module.replace(".", "/")
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def _runtime_imports(path: Path) -> list[tuple[str, int, bool]]:
    """``(module, line, lazy)`` of every finroll import that runs: at module level, or
    inside a function (``lazy``); not those under ``if TYPE_CHECKING:``."""
    out: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, lazy: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for stmt in child.orelse:
                    visit(stmt, lazy)
                continue
            if isinstance(child, ast.ImportFrom) and (child.module or "").startswith("finroll"):
                mod = str(child.module)
                subs = [f"{mod}.{a.name}" for a in child.names]
                known = [s for s in subs if _exists(s)] or [mod]
                out.extend((s, child.lineno, lazy) for s in known)
            elif isinstance(child, ast.Import):
                names = [a.name for a in child.names if a.name.startswith("finroll")]
                out.extend((name, child.lineno, lazy) for name in names)
            inner = isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            visit(child, lazy or inner)

    visit(ast.parse(path.read_text(encoding="utf-8")), False)
    return out


def test_the_source_tree_is_found() -> None:
    assert len(_modules()) > 100  # the checks below cannot pass on an empty glob


def test_no_source_file_is_over_400_lines() -> None:
    too_long = {
        str(p.relative_to(SRC)): n
        for p in _modules()
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not too_long, f"over {MAX_LINES} lines (split the module): {too_long}"


def test_runtime_imports_go_down_the_floors() -> None:
    up = []
    for path in _modules():
        here = _name(path)
        if _floor(here) is None:
            continue  # the package root: the lazy facade
        for target, line, _ in _runtime_imports(path):
            there = _floor(target)
            if there is not None and there > _floor(here):  # type: ignore[operator]
                up.append(f"{here}:{line} imports {target} (floor {there} > {_floor(here)})")
    assert not up, "\n".join(up)


#: Circles closed only by an import inside a function (it runs after both modules are
#: loaded, so it works), each named in docs/architecture.md; a new one fails the test below.
LAZY_CIRCLES = [
    # the fin-sized presets: params' preset builder sizes fins on the straight-running speed
    {
        "finroll.plant.son_nomoto.params",
        "finroll.plant.son_nomoto.fins",
        "finroll.plant.son_nomoto.operating",
        "finroll.plant.son_nomoto.model",
    },
]


def _circles(graph: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of ``graph`` with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[set[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in graph.get(node, ()):
            if nxt not in graph or nxt == "finroll":
                continue
            if nxt not in index:
                connect(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            part = set()
            while True:
                top = stack.pop()
                part.add(top)
                if top == node:
                    break
            if len(part) > 1:
                out.append(part)

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return out


def test_runtime_imports_close_no_circle() -> None:
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [{"a", "b", "c"}]
    imports = {_name(p): _runtime_imports(p) for p in _modules()}
    eager = {m: {t for t, _, lazy in found if not lazy} for m, found in imports.items()}
    assert _circles(eager) == [], "module-level import circle"
    every = {m: {t for t, _, _ in found} for m, found in imports.items()}
    unnamed = [c for c in _circles(every) if c not in LAZY_CIRCLES]
    assert not unnamed, f"an import circle not named in docs/architecture.md: {unnamed}"


class _RawReads(ast.NodeVisitor):
    """``x.scenario.y`` anywhere; ``resolved.scenario`` (or ``rs.``, ``comparison.``) outside
    a property named ``scenario`` (which hands the source scenario on to the reports)."""

    BASES = ("resolved", "rs", "_base", "comparison")

    def __init__(self) -> None:
        self.found: list[str] = []
        self.functions: list[str] = []

    def visit_FunctionDef(self, node: ast.FunctionDef) -> None:
        self.functions.append(node.name)
        self.generic_visit(node)
        self.functions.pop()

    def visit_Attribute(self, node: ast.Attribute) -> None:
        chained = isinstance(node.value, ast.Attribute) and node.value.attr == "scenario"
        passing_on = self.functions[-1:] == ["scenario"]
        base = ast.unparse(node.value).split(".")[-1]
        if chained or (node.attr == "scenario" and base in self.BASES and not passing_on):
            self.found.append(f"line {node.lineno}: {ast.unparse(node)}")
        if not chained:
            self.generic_visit(node)


def _raw_scenario_reads(path: Path) -> list[str]:
    """The raw-scenario reads of a module (:class:`_RawReads`) and its imports of the
    scenario's sections (only the resolved scenario, its resolver and the sensor model)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    reads = _RawReads()
    reads.visit(tree)
    allowed = {"ResolvedScenario", "resolve_scenario", "Scenario", "SensorSpec"}
    allowed.add("ShipResolvedScenario")  # the container ship's resolved scenario
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("finroll.scenario"):
            extra = {a.name for a in node.names} - allowed
            if extra:
                reads.found.append(
                    f"line {node.lineno}: imports {sorted(extra)} from {node.module}"
                )
    return reads.found


def test_the_run_side_reads_the_resolved_scenario_only_by_reading_the_code() -> None:
    bad = {
        str(p.relative_to(SRC)): reads
        for p in _modules()
        if p.relative_to(SRC).parts[0] in RUN_SIDE and (reads := _raw_scenario_reads(p))
    }
    assert not bad, bad


def test_the_raw_scenario_check_finds_a_raw_read(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text("def f(rs):\n    return rs.scenario.sensors\n")
    assert _raw_scenario_reads(probe) == ["line 2: rs.scenario.sensors"]
    probe.write_text("from finroll.scenario.sections import SeaSpec\n")
    assert "SeaSpec" in _raw_scenario_reads(probe)[0]


class _RawScenario:
    """Stands for the raw scenario of a resolved one: only the provenance may be read."""

    def __init__(self, scenario) -> None:
        self._scenario = scenario

    def to_dict(self):
        return self._scenario.to_dict()

    def __getattr__(self, name: str):
        raise AssertionError(f"the run side read the raw scenario: .scenario.{name}")


def _sensed():
    """paper, 20 s, with [sensors], a one-sample command delay and kalman."""
    from finroll.scenario import scenario_from_dict

    text = (files("finroll") / "scenarios" / "paper.toml").read_text()
    text = text.replace("duration_s = 200.0", "duration_s = 20.0")
    text = text.replace("transient_s = 60.0", "transient_s = 0.0")
    text += '\n[sensors]\ndelay_samples = 2\n\n[estimator]\nname = "kalman"\n'
    import tomllib

    return scenario_from_dict(tomllib.loads(text)).replace(command_delay="one-sample")


def test_a_whole_run_reads_nothing_of_the_raw_scenario() -> None:
    """Every part of a run on a resolved scenario whose raw scenario refuses to be read."""
    from finroll.controllers.registry import available, make_controller
    from finroll.estimation.registry import ESTIMATORS, make_estimator
    from finroll.simulation.comparison import run_comparison
    from finroll.simulation.harness import simulate

    rs = _sensed().resolve()
    object.__setattr__(rs, "scenario", _RawScenario(rs.scenario))
    for name in ESTIMATORS:
        make_estimator(rs, name)
    for name, ok in available("roll").items():
        if ok and name not in ("rmpc-lmi", "nmpc-ipopt"):  # slow builds; same problem path
            make_controller(name, rs.problem)
    result = simulate(make_controller("lqr", rs.problem), rs)
    assert result.ok and result.estimator == "kalman"
    comparison = run_comparison(rs, ["lqr", "pid"])
    assert comparison.ok and comparison.rows()[0]["scenario"] == "paper"
    gym = pytest.importorskip("gymnasium")
    from finroll.gym import FinRollEnv

    env = FinRollEnv(rs)
    env.reset(seed=0)
    while not env.step(np.zeros(1))[3]:
        pass
    assert math.isfinite(env.result().x[-1, 0]) and gym is not None


def _sea_type_tests(tree: ast.AST) -> list[int]:
    """Lines that test the type of a sea: ``isinstance``/``issubclass`` with a sea class,
    ``type(x)`` compared with one, or a table keyed by sea classes."""

    def names_a_sea(node: ast.AST) -> bool:
        return any(
            (isinstance(n, ast.Name) and n.id in SEA_CLASSES)
            or (isinstance(n, ast.Attribute) and n.attr in SEA_CLASSES)
            for n in ast.walk(node)
        )

    lines = []
    for node in ast.walk(tree):
        call = isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
        if call and node.func.id in ("isinstance", "issubclass") and len(node.args) == 2:  # type: ignore[union-attr]
            if names_a_sea(node.args[1]):  # type: ignore[attr-defined]
                lines.append(node.lineno)  # type: ignore[attr-defined]
        if isinstance(node, ast.Compare) and names_a_sea(node):
            if "type(" in ast.unparse(node):
                lines.append(node.lineno)
        if isinstance(node, ast.Dict) and any(k is not None and names_a_sea(k) for k in node.keys):
            lines.append(node.lineno)
    return lines


def test_no_isinstance_on_a_sea_class_outside_plant() -> None:
    """The Sea protocol answers what callers asked by type (regular, peak frequency, moment
    spectrum): outside plant/ no module tests the type of a sea."""
    probe = ast.parse("isinstance(sea, RegularWave)\n{IrregularSea: 1}.get(type(sea))\n")
    assert _sea_type_tests(probe) == [1, 2]  # the check finds them
    tested = [
        f"{p.relative_to(SRC)}:{line}"
        for p in _modules()
        if p.relative_to(SRC).parts[0] != "plant"
        for line in _sea_type_tests(ast.parse(p.read_text(encoding="utf-8")))
    ]
    assert not tested, tested
