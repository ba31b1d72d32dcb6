"""Checks that keep the house as docs/architecture.md describes it.

* no source file over 400 lines (a module with one job fits);
* the imports that run (at module level or inside a function, not those under
  ``TYPE_CHECKING``) go down the floors of docs/architecture.md and close no circle;
* nothing in ``simulation/``, ``estimation/``, ``controllers/`` or ``gym/`` reads the raw
  scenario: a run reads the :class:`~finroll.scenario.ResolvedScenario` (checked by reading
  the code, and by running every part of a run on a resolved scenario whose raw scenario
  refuses to be read);
* no module outside ``plant/`` names a sea class (no ``isinstance`` on a sea: the
  :class:`~finroll.plant.sea.Sea` protocol answers), but the ``[sea]`` section that builds
  them.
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
    "folders": 2,
    "csvtable": 2,
    "progress": 2,
    "fields": 2,
    "plant": 3,
    "controllers": 4,
    "paper": 4,
    "estimation": 5,
    "scenario": 6,
    "tuned": 6,
    "simulation": 7,
    "sweep": 8,
    "studies": 9,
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


def _runtime_imports(path: Path) -> list[tuple[str, int]]:
    """``(module, line)`` of every finroll import that runs: module level or in a function,
    not under ``if TYPE_CHECKING:``."""
    out: list[tuple[str, int]] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for stmt in child.orelse:
                    visit(stmt)
                continue
            if isinstance(child, ast.ImportFrom) and (child.module or "").startswith("finroll"):
                mod = str(child.module)
                subs = [f"{mod}.{a.name}" for a in child.names]
                known = [s for s in subs if _exists(s)]
                out.extend([(s, child.lineno) for s in known] or [(mod, child.lineno)])
            elif isinstance(child, ast.Import):
                names = [a.name for a in child.names if a.name.startswith("finroll")]
                out.extend((name, child.lineno) for name in names)
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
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
        for target, line in _runtime_imports(path):
            there = _floor(target)
            if there is not None and there > _floor(here):  # type: ignore[operator]
                up.append(f"{here}:{line} imports {target} (floor {there} > {_floor(here)})")
    assert not up, "\n".join(up)


def _circle(graph: dict[str, set[str]]) -> list[str] | None:
    """A circle of ``graph`` (node -> the nodes it imports) as a path, or None."""
    state: dict[str, int] = {}
    trail: list[str] = []

    def walk(node: str) -> list[str] | None:
        state[node] = 1
        trail.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in graph or nxt == "finroll":
                continue
            if state.get(nxt) == 1:
                return [*trail[trail.index(nxt) :], nxt]
            if nxt not in state and (cycle := walk(nxt)):
                return cycle
        state[node] = 2
        trail.pop()
        return None

    for node in sorted(graph):
        if node not in state and (cycle := walk(node)):
            return cycle
    return None


def test_runtime_imports_close_no_circle() -> None:
    assert _circle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]  # it finds one
    graph = {_name(p): {t for t, _ in _runtime_imports(p)} for p in _modules()}
    cycle = _circle(graph)
    assert cycle is None, "runtime import circle: " + " -> ".join(cycle or [])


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
    for name, ok in available().items():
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


def test_no_module_outside_plant_names_a_sea_class() -> None:
    """No isinstance on a sea class: only plant/ and the [sea] section that builds a sea
    name them (the Sea protocol answers every question)."""
    named = []
    for path in _modules():
        rel = path.relative_to(SRC)
        if rel.parts[0] == "plant" or str(rel) == "scenario/sections.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            ident = node.id if isinstance(node, ast.Name) else getattr(node, "attr", None)
            alias = node.name if isinstance(node, ast.alias) else None
            if ident in SEA_CLASSES or alias in SEA_CLASSES:
                named.append(f"{rel}:{getattr(node, 'lineno', '?')}")
    assert not named, named
    sections = (SRC / "scenario" / "sections.py").read_text(encoding="utf-8")
    assert "isinstance(" not in sections.split("def build(")[1].split("\ndef ")[0]
