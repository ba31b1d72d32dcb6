"""Typed options: every controller has a frozen options dataclass with a doc per field, the
paper's weights are defined once, and ``finroll controllers NAME`` lists the options."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from finroll.cli.main import main
from finroll.controllers import options as opt
from finroll.controllers.base import ControlProblem
from finroll.controllers.options import Options, options_class
from finroll.controllers.registry import REGISTRY, describe, make_controller, names_for, spec
from finroll.controllers.weights import PAPER_Q, PAPER_R, resolve_weights
from finroll.errors import ParameterError, UnknownNameError
from finroll.plant.params import preset
from finroll.studies.bench import NaiveRobustMPC
from finroll.validate import POSITIVE, Interval

CLASSES = {name: spec(name).load() for name in sorted(REGISTRY)} | {"rmpc-naive": NaiveRobustMPC}


@pytest.fixture(scope="module")
def problem() -> ControlProblem:
    return ControlProblem(preset("paper-printed"))


@pytest.mark.parametrize("name", sorted(CLASSES))
def test_every_controller_declares_documented_options(name: str) -> None:
    cls = CLASSES[name]
    assert issubclass(cls.Options, Options) and cls.Options is not Options
    fields = dataclasses.fields(cls.Options)
    assert cls.Options.__dataclass_params__.frozen
    for f in fields:
        assert f.metadata["doc"].strip().endswith("."), f"{name}.{f.name}: no doc"
        assert f.metadata["allowed"], f"{name}.{f.name}: no allowed values"
        assert f.metadata["check"] is not None, f"{name}.{f.name}: not checked"
    defaults = cls.Options()  # the defaults pass their own checks
    assert [i.name for i in cls.Options.describe()] == [f.name for f in fields]
    with pytest.raises(dataclasses.FrozenInstanceError):
        defaults.__setattr__(fields[0].name if fields else "x", None)


@pytest.mark.parametrize("name", sorted(names_for("roll")))
def test_the_built_controller_exposes_its_parsed_options(name: str, problem) -> None:
    ctrl = make_controller(name, problem)
    assert isinstance(ctrl.options, type(ctrl).Options)
    names = type(ctrl).Options.names()
    typo = f"{names[0]}_" if names else "gain"
    with pytest.raises(UnknownNameError, match="did you mean" if names else "unknown option"):
        make_controller(name, problem, **{typo: 1})


def test_bryson_is_every_optimal_controllers_default_and_the_paper_set_is_kept() -> None:
    np.testing.assert_array_equal(PAPER_Q, np.diag([1.0, 0.1, 0.1]))  # the paper, Section 4
    assert PAPER_R == 0.01 and not PAPER_Q.flags.writeable
    optimal = (
        "lqr",
        "mpc-qp",
        "nmpc-ipopt",
        "nmpc-rti",
        "mpc-multistage",
        "mpc-tube",
        "rmpc-lmi",
        "rmpc-offline",
        "rmpc-sat",
    )
    plain = ControlProblem(preset("paper-printed"))  # no scenario: no default set
    bryson = resolve_weights(plain, "bryson")
    for name in optimal:
        defaults = CLASSES[name].Options()
        # None: the problem's default set, and without one Bryson's
        assert (defaults.weights, defaults.rho) == (None, 1.0), name
        w = resolve_weights(plain, defaults.weights)
        np.testing.assert_array_equal(w.Q, bryson.Q)
        assert w.R == bryson.R
    paper = resolve_weights(ControlProblem(preset("paper-printed"), default_weights="paper"), None)
    np.testing.assert_array_equal(paper.Q, PAPER_Q)
    for name in set(CLASSES) - set(optimal):
        assert "weights" not in CLASSES[name].Options.names(), name
    naive = NaiveRobustMPC(ControlProblem(preset("paper-printed")))
    np.testing.assert_array_equal(naive.Qx, PAPER_Q)
    assert naive.Ru == PAPER_R


def test_options_are_checked_once_and_read_only(problem) -> None:
    weights = {"Q": [2.0, 0.5, 0.0], "R": 0.1}
    ctrl = make_controller("mpc-qp", problem, weights=weights, N=np.int64(7))
    o = ctrl.options
    assert type(o.N) is int and o.N == 7 and ctrl.mpc.N == 7
    np.testing.assert_array_equal(o.weights["Q"], np.diag([2.0, 0.5, 0.0]))
    assert not o.weights["Q"].flags.writeable and ctrl.mpc.R == 0.1
    with pytest.raises(ParameterError, match="N = 0"):
        o.replace(N=0)
    assert o.replace(N=3).N == 3 and o.N == 7
    with pytest.raises(ParameterError) as info:
        make_controller("nmpc-rti", problem, scaling=True)
    assert info.value.field == "scaling" and info.value.allowed == "an integer >= 0"


def test_option_helpers_describe_and_check() -> None:
    @options_class
    class Probe(Options):
        gain: float = opt.real(1.5, "A gain.", unit="rad", within=POSITIVE)
        limit: float | None = opt.real(None, "A limit; None: none.", within=POSITIVE, optional=True)
        n: int = opt.integer(3, "A count.", within=Interval(1, 9))
        mode: str = opt.choice("a", "A mode.", ("a", "b"))
        on: bool = opt.flag(True, "A switch.")
        W: np.ndarray = opt.weight(np.diag([1.0, 2.0, 3.0]), "A weight.")

    rows = {i.name: i for i in Probe.describe()}
    assert (rows["gain"].default, rows["gain"].unit, rows["gain"].allowed) == ("1.5", "rad", "> 0")
    assert rows["limit"].allowed == "> 0 or None" and rows["limit"].default == "None"
    assert rows["n"].allowed == "integer >= 1 and <= 9"
    assert rows["mode"].allowed == "'a' or 'b'" and rows["mode"].default == "'a'"
    assert rows["W"].default == "diag(1, 2, 3)"
    assert Probe(limit=None).limit is None and Probe(limit=2).limit == 2.0
    for bad in ({"gain": 0.0}, {"limit": -1.0}, {"n": 10}, {"mode": "c"}, {"on": 1}, {"W": -1}):
        with pytest.raises(ParameterError) as info:
            Probe(**bad)
        assert info.value.field == next(iter(bad))
    with pytest.raises(UnknownNameError, match="did you mean 'gain'"):
        Probe.parse("probe", {"gian": 1.0})


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_describe_fits_an_80_column_terminal_and_lists_every_option(name: str) -> None:
    text = describe(name)
    lines = text.splitlines()
    assert lines[0].startswith(f"{name}: ")
    assert max(len(line) for line in lines) <= 79
    for info in CLASSES[name].Options.describe():
        assert f"  {info.name} = {info.default}" in text


def test_cli_lists_a_controllers_options(capsys) -> None:
    assert main(["controllers", "mpc-qp"]) == 0
    out = capsys.readouterr().out
    assert "  weights = None" in out and "  rho = 1" in out and "else 'bryson'" in out
    assert "  N = 20  [samples]" in out and "Allowed: integer >= 1." in out
    assert main(["controllers", "mpc-qpp"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did you mean 'mpc-qp'" in err[0]
    assert main(["controllers"]) == 0
    assert "rmpc-offline" in capsys.readouterr().out


WAVE_USERS = ("lqr", "mpc-qp", "nmpc-ipopt", "nmpc-rti")
OPTIMAL = (*WAVE_USERS, "rmpc-lmi", "rmpc-offline")


@pytest.mark.parametrize("name", OPTIMAL)
def test_the_shared_option_groups_are_declared_once(name: str) -> None:
    """weights/rho in WeightOptions, preview/wave_estimate and their check in
    WaveSourceOptions: a controller inherits them and declares neither again."""
    from finroll.controllers.options import WaveSourceOptions
    from finroll.controllers.weights import WeightOptions

    cls = CLASSES[name].Options
    own = set(vars(cls).get("__annotations__", {}))
    assert issubclass(cls, WeightOptions) and not own & {"weights", "rho"}
    if name in WAVE_USERS:
        assert issubclass(cls, WaveSourceOptions)
        assert not own & {"preview", "wave_estimate"}
        with pytest.raises(ParameterError, match=r"wave_estimate = True .*one source"):
            cls.parse(name, {"preview": True, "wave_estimate": True})
    else:  # the LMIs' feedback has no input for a wave sequence
        assert not {"preview", "wave_estimate"} & set(cls.names())
