"""Fuzzing the data files of issue 19: ``--fronts`` tune JSON, ``--weights`` tuned.toml, and
the JSON of a :class:`~finroll.plant.linearize.LinearModel`.

Each example starts from a valid file and replaces one value anywhere in its tree (or a key,
or a whole subtree) with a random JSON or TOML value: booleans, huge integers, NaN and
infinities, strings, lists, objects, nesting. The reader must return (the file is still a
valid one) or raise a :class:`~finroll.errors.FinrollError` in one line, never another
exception; and what it returns must be what was checked: a front point's metrics numbers
within their ranges, a model's sample time > 0 or None. Random bytes are read as files too.
Counts per test are printed (``-s``).

Bounded for CI: ``max_examples`` below. ``FINROLL_FUZZ_EXAMPLES=5000 python -m pytest
tests/fuzz/test_fuzz_data_files.py`` runs the long version.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from finroll.errors import FinrollError

EXAMPLES = int(os.environ.get("FINROLL_FUZZ_EXAMPLES", "150"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize="FINROLL_FUZZ_EXAMPLES" not in os.environ,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
SEEN: Counter[tuple[str, str]] = Counter()

_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
JSON_VALUES = st.recursive(
    _SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=10,
)


def _paths(tree: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a node of ``tree`` (the root included)."""
    out = [prefix]
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out += _paths(v, (*prefix, i))
    return out


def _replaced(tree: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    tree = json.loads(json.dumps(tree))
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return tree


def _one_line(exc: FinrollError) -> None:
    text = str(exc)
    assert "\n" not in text and 0 < len(text) < 2000, text


def _valid_fronts() -> dict:
    def point(fin: float, rr: float) -> dict:
        rest = {"rms_fin_rate_deg_s": 1.0, "time_at_angle_limit_pct": 2.0, "stall_fraction": 0.1}
        return {"params": {"rho": 1.0}, "roll_reduction_pct": rr, "rms_fin_deg": fin, **rest}

    entry = {"front": [point(2.0, 4.0), point(8.0, 16.0)], "best": point(8.0, 16.0),
             "at_budget": None}  # fmt: skip
    return {"scenario": "paper", "authority_bound_pct": 20.0, "controllers": {"lqr": entry}}


@FUZZ
@given(data=st.data(), value=JSON_VALUES)
def test_a_tune_json_with_any_value_anywhere(data, value) -> None:
    from finroll.report.equal_effort import METRIC_RANGES, load_fronts

    good = _valid_fronts()
    path = data.draw(st.sampled_from(_paths(good)))
    tree = _replaced(good, path, value)
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "tune.json"
        file.write_text(json.dumps(tree, allow_nan=True))
        try:
            got = load_fronts(file)
        except FinrollError as exc:
            _one_line(exc)
            SEEN[("fronts", "refused")] += 1
            return
    SEEN[("fronts", "read")] += 1
    for entry in got["controllers"].values():
        fins = [p["rms_fin_deg"] for p in entry["front"]]
        assert fins == sorted(fins)
        for p in [*entry["front"], *(e for e in (entry.get("best"), entry.get("at_budget")) if e)]:
            for key, (lo, hi) in METRIC_RANGES.items():
                v = p[key]
                assert isinstance(v, float) and (math.isnan(v) or lo <= v <= hi), (key, v)


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return json.dumps(value)
    if value is None:
        return '""'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml(v)}" for k, v in value.items()) + "}"


@FUZZ
@given(
    name=st.sampled_from(["lqr", "pid", "mpc-qp", "phase-lead", "lqrr", "a:b", "", "os:system"]),
    key=st.sampled_from(["rho", "weights", "gain_scale", "roll_sat_deg", "kp", "x", ""]),
    value=JSON_VALUES,
)
def test_a_tuned_toml_with_any_option_value(name, key, value) -> None:
    from finroll.tuned import load_tuned

    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "tuned.toml"
        file.write_text(f"[controllers.{json.dumps(name)}]\n{json.dumps(key)} = {_toml(value)}\n")
        try:
            load_tuned(file)
        except FinrollError as exc:
            _one_line(exc)
            SEEN[("tuned", "refused")] += 1
            return
    SEEN[("tuned", "read")] += 1
    assert ":" not in name  # a module:Class table is never read without allow_code


@FUZZ
@given(data=st.data(), value=JSON_VALUES)
def test_a_linear_model_json_with_any_value_anywhere(data, value) -> None:
    from finroll.plant.linearize import LinearModel

    good = _LINEAR
    path = data.draw(st.sampled_from(_paths(good)))
    tree = _replaced(good, path, value)
    try:
        model = LinearModel.from_json(json.dumps(tree, allow_nan=True))
    except FinrollError as exc:
        _one_line(exc)
        SEEN[("linear", "refused")] += 1
        return
    SEEN[("linear", "read")] += 1
    assert model.Ts is None or (math.isfinite(model.Ts) and model.Ts > 0)
    for m in (model.A, model.B, model.E, model.C, model.D):
        assert m.dtype == float and bool(abs(m).max() < math.inf)
    assert len(model.state_names) == model.A.shape[0]


@FUZZ
@given(raw=st.binary(max_size=200))
def test_random_bytes_are_refused_in_one_line_by_every_reader(raw) -> None:
    from finroll.plant.linearize import LinearModel
    from finroll.report.equal_effort import load_fronts
    from finroll.tuned import load_tuned

    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "f"
        file.write_bytes(raw)
        for read in (load_fronts, load_tuned, LinearModel.from_json):
            try:
                read(file)
                SEEN[("bytes", "read")] += 1
            except FinrollError as exc:
                _one_line(exc)
                SEEN[("bytes", "refused")] += 1


def _linear() -> dict:
    from finroll.plant.linearize import linearize
    from finroll.plant.params import preset

    return linearize(preset("paper-consistent"), Ts=0.5).to_dict()


_LINEAR = _linear()


def teardown_module() -> None:
    print("\nfuzzed data files (reader, outcome): count", dict(SEEN))
