"""The JSON Schema of scenario files: shipped, generated from the field specs, and it agrees
with the loader on every shipped scenario and on the usual mistakes."""

from __future__ import annotations

import copy
import tomllib
from importlib.resources import files

import pytest

from finroll.errors import ScenarioError
from finroll.scenario import list_scenarios
from finroll.scenario.files import scenario_from_dict
from finroll.scenario.json_schema import main, schema_text, shipped_schema

jsonschema = pytest.importorskip("jsonschema")


def _validator():
    schema = shipped_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _shipped(name):
    return tomllib.loads((files("finroll") / "scenarios" / f"{name}.toml").read_text())


def test_the_shipped_schema_is_the_generated_one(capsys):
    assert (files("finroll") / "scenarios" / "scenario.schema.json").read_text() == schema_text()
    assert main([]) == 0
    assert capsys.readouterr().out == schema_text()


@pytest.mark.parametrize("name", list_scenarios())
def test_every_shipped_scenario_validates(name):
    errors = list(_validator().iter_errors(_shipped(name)))
    assert not errors, [e.message for e in errors]


def _mutations():
    yield "a misspelt key", lambda d: d.update(duraton_s=10.0)
    yield "out of range", lambda d: d.update(Ts_s=0.0)
    yield "a bool for a number", lambda d: d.update(duration_s=True)
    yield "a key of another sea type", lambda d: d["sea"].update(period_s=12.0)
    yield "an unknown spectrum", lambda d: d["sea"].update(spectrum="pierson")
    yield "a sea state out of range", lambda d: d["sea"].update(sea_state=9)
    yield "a fractional seed", lambda d: d["sea"].update(seed=1.5)
    yield "an unknown section key", lambda d: d["plant"].update(spead_kn=18.0)


@pytest.mark.parametrize(("what", "change"), list(_mutations()), ids=[m[0] for m in _mutations()])
def test_the_schema_refuses_what_the_loader_refuses(what, change):
    data = copy.deepcopy(_shipped("ss6"))
    change(data)
    with pytest.raises(ScenarioError):
        scenario_from_dict(data)
    assert list(_validator().iter_errors(data)), what


def test_the_schema_accepts_a_regular_sea_and_calm_water():
    v = _validator()
    regular = copy.deepcopy(_shipped("paper"))
    assert regular["sea"]["type"] == "regular" and not list(v.iter_errors(regular))
    calm = {"name": "calm", "duration_s": 10.0}
    scenario_from_dict(calm)
    assert not list(v.iter_errors(calm))
