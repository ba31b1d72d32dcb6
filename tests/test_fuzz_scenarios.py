"""Fuzz: any scenario file gives a run or exit 2 with one line, never a traceback (issue 11).

Three kinds of file: random bytes; random TOML trees (any keys, any values, any nesting); and
the schema's own keys, each given values of every type and out of range, alone and together.
Runs are of ``passive`` with ``--max-memory-gb 0.002`` (about 1200 steps), so a long valid
scenario is refused in one line instead of simulated: that path is fuzzed too.

Bounded by default (a few hundred files in all); ``FINROLL_FUZZ_EXAMPLES=N`` gives N examples
per test. The counts are printed at the end of the module (``pytest -s``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cli_fuzz import (
    ATTEMPTS,
    OUTCOMES,
    TOML_VALUES,
    TRACEBACKS,
    fuzz_settings,
    run_cli,
    toml_document,
)
from finroll.plant.params import ShipParams
from finroll.scenario import SECTIONS, Scenario
from finroll.scenario.schema import keyed_fields

MEMORY = "0.002"  # GB: about 1200 steps of one run with its reference


def _key_paths() -> list[tuple[str, ...]]:
    paths = [(f.metadata["key"],) for f in keyed_fields(Scenario)]
    for sec, cls in SECTIONS.items():
        paths += [(sec, f.metadata["key"]) for f in keyed_fields(cls)]
    paths += [("plant", "overrides", f.name) for f in dataclasses.fields(ShipParams)]
    return paths


KEY_PATHS = _key_paths()
_META = {(f.metadata["key"],): f.metadata for f in keyed_fields(Scenario)} | {
    (sec, f.metadata["key"]): f.metadata for sec, cls in SECTIONS.items() for f in keyed_fields(cls)
}


def _bounds(m) -> tuple[float, float]:
    """The key's range in file units (unbounded without one)."""
    within = m["within"]
    return (-math.inf, math.inf) if within is None else (within.lo, within.hi)


def _values_for(path: tuple[str, ...]) -> st.SearchStrategy:
    """Any TOML value, plus values near the key's range and its allowed choices."""
    near: list[st.SearchStrategy] = [TOML_VALUES]
    m = _META.get(path)
    if m is not None and m["choices"]:
        near.append(st.sampled_from(m["choices"]))
    if m is not None and m["kind"] in (float, int):
        lo, hi = _bounds(m)
        lo = -1e6 if lo == float("-inf") else lo
        hi = 1e6 if hi == float("inf") else hi
        edges = st.sampled_from([lo, hi, (lo + hi) / 2, lo - 1, hi + 1])
        inside = st.floats(lo, hi) if m["kind"] is float else st.integers(int(lo), int(hi))
        near += [edges, inside]
    if path[:2] == ("plant", "overrides"):
        near.append(st.floats(-1e12, 1e12) | st.floats(0.0, 10.0))
    return st.one_of(*near)


def _inside(path: tuple[str, ...]) -> st.SearchStrategy:
    """Values the key accepts (mostly): its choices, or numbers inside its range."""
    m = _META.get(path)
    if m is None:  # a ShipParams override: numbers of every size, most of them rejected
        return st.floats(1e-3, 1e10) | st.sampled_from([0.2, 1.0, 15.0])
    if m["choices"]:
        return st.sampled_from(m["choices"])
    if m["kind"] is bool:
        return st.booleans()
    if m["kind"] is str:
        return st.text(max_size=12)
    lo, hi = _bounds(m)
    lo, hi = max(lo, -1e6), min(hi, 1e6)
    return st.floats(lo, hi) if m["kind"] is float else st.integers(int(lo), int(hi))


def _tree(assignments: list[tuple[tuple[str, ...], object]], sea_type: str) -> dict:
    """A scenario tree: 5 s long and the given sea type unless an assignment says otherwise."""
    tree: dict = {"duration_s": 5.0, "transient_s": 0.0, "sea": {"type": sea_type}}
    for path, value in assignments:
        node = tree
        for part in path[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        node[path[-1]] = value
    return tree


def _run_file(content: bytes, test: str) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.toml"
        path.write_bytes(content)
        argv = [
            "run",
            "--scenario",
            str(path),
            "--controller",
            "passive",
            "--max-memory-gb",
            MEMORY,
            "--json",
            "-",
        ]
        code, out, err = run_cli(argv, test)
    if code in (0, 1):  # it ran: standard JSON with the outcome on stdout
        data = json.loads(out, parse_constant=pytest.fail)
        assert (data["outcome"] == "ok") == (code == 0), (content, err)
    else:
        assert err.startswith("finroll run: error: "), err
    return code


@fuzz_settings(100)
@given(st.binary(max_size=400))
def test_random_bytes(content):
    _run_file(content, "random bytes")


@fuzz_settings(100)
@given(st.dictionaries(st.text(max_size=10), TOML_VALUES, max_size=6))
def test_random_toml_trees(tree):
    _run_file(toml_document(tree).encode("utf-8"), "random TOML trees")


@pytest.mark.parametrize("path", KEY_PATHS, ids=".".join)
@fuzz_settings(4)
@given(data=st.data())
def test_every_key_takes_any_value(path, data):
    value = data.draw(_values_for(path), label=".".join(path))
    sea_type = data.draw(st.sampled_from(["none", "regular", "spectrum"]), label="sea.type")
    _run_file(toml_document(_tree([(path, value)], sea_type)).encode("utf-8"), "every key")


@fuzz_settings(40)
@given(data=st.data())
def test_many_keys_at_once(data):
    paths = data.draw(st.lists(st.sampled_from(KEY_PATHS), min_size=2, max_size=8, unique=True))
    values = [
        (
            p,
            data.draw(
                _inside(p) if data.draw(st.integers(0, 4)) else _values_for(p), label=".".join(p)
            ),
        )
        for p in paths
    ]
    sea_type = data.draw(st.sampled_from(["none", "regular", "spectrum"]), label="sea.type")
    _run_file(toml_document(_tree(values, sea_type)).encode("utf-8"), "many keys")


def test_zz_report_the_attempts():
    """Printed for the record (``pytest -s``); fails if any attempt saw a traceback."""
    names = ("random bytes", "random TOML trees", "every key", "many keys")
    for name in names:
        codes = {c: n for (t, c), n in OUTCOMES.items() if t == name}
        print(f"fuzz scenario files, {name}: {ATTEMPTS[name]} attempts, exit codes {codes}")
    seen = [text for test, text in TRACEBACKS if test in names]
    print(f"tracebacks: {len(seen)}")
    assert not seen
