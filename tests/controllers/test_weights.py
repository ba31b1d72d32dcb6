"""Weight sets: the paper's, Bryson's ranges, a given {Q, R}, and the effort knob rho."""

from __future__ import annotations

import math

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem
from finroll.controllers.baselines.lqr import LQR
from finroll.controllers.lmi.common import LMIOptions, lmi_data
from finroll.controllers.registry import make_controller
from finroll.controllers.weights import resolve_weights
from finroll.errors import ParameterError
from finroll.plant.params import preset


@pytest.fixture(scope="module", params=["paper-printed", "paper-consistent"])
def problem(request: pytest.FixtureRequest) -> ControlProblem:
    return ControlProblem(preset(request.param))


def test_paper_set_is_the_papers_section_4(problem: ControlProblem) -> None:
    w = resolve_weights(problem, "paper")
    np.testing.assert_array_equal(w.Q, np.diag([1.0, 0.1, 0.1]))
    assert w.R == 0.01


def test_bryson_follows_the_documented_ranges(problem: ControlProblem) -> None:
    prm = problem.params
    phi_max = math.pi / 180.0  # 1 deg
    omega_n = math.sqrt(prm.Delta * prm.c1 / prm.inertia)  # natural roll frequency
    p_max = omega_n * phi_max
    w = resolve_weights(problem, "bryson")
    np.testing.assert_allclose(w.Q, np.diag([0.0, 1.0 / p_max**2, 0.0]), rtol=1e-12)
    assert w.R == pytest.approx(1.0 / prm.alpha_sat**2, rel=1e-12)
    assert 0.40 < math.degrees(p_max) < 0.43  # 0.419 deg/s on the paper's ship (T = 15 s)


def test_the_module_docstring_holds_the_bryson_table_and_its_numbers(problem) -> None:
    """The table of ranges and the reasons (cut once by a merge) and p_max of this preset."""
    import finroll.controllers.weights as weights

    doc = weights.__doc__ or ""
    for row in ("roll phi", "rate p", "fin alpha_m", "command u", "high-pass weighted roll"):
        assert row in doc, row
    omega_n = math.sqrt(problem.params.Delta * problem.params.c1 / problem.params.inertia)
    shown = f"{math.degrees(omega_n * math.pi / 180.0):.3f} deg/s on"
    assert shown in " ".join(doc.split()), shown


@pytest.mark.parametrize("weights", ["paper", "bryson", {"Q": [2.0, 0.5, 0.0], "R": 0.3}])
def test_rho_scales_R_exactly_and_leaves_Q(problem: ControlProblem, weights) -> None:
    one = resolve_weights(problem, weights)
    for rho in (1e-3, 0.3, 7.0):
        w = resolve_weights(problem, weights, rho)
        np.testing.assert_array_equal(w.Q, one.Q)
        assert w.R == rho * one.R


def test_lmis_receive_the_set_divided_by_its_largest_state_weight(problem) -> None:
    plain = resolve_weights(problem, "bryson", 0.5)
    d = lmi_data(problem, LMIOptions(rho=0.5))
    scale = plain.Q[1, 1]
    np.testing.assert_allclose(d.Qx, plain.Q / scale, rtol=1e-12)
    assert d.Ru == pytest.approx(plain.R / scale, rel=1e-12)
    paper = lmi_data(problem, LMIOptions(weights="paper"))  # max diag 1: unchanged
    np.testing.assert_array_equal(paper.Qx, np.diag([1.0, 0.1, 0.1]))
    assert paper.Ru == 0.01


def test_rho_moves_the_lqr_gain_like_R(problem: ControlProblem) -> None:
    # K depends on Q/R only through their ratio: Q x k with rho x k gives the same gain
    a = LQR(problem, weights={"Q": [0.0, 1.0, 0.0], "R": 0.2}, rho=0.5).K
    b = LQR(problem, weights={"Q": [0.0, 1.0, 0.0], "R": 0.1}).K
    np.testing.assert_allclose(a, b, rtol=1e-9)
    assert not np.allclose(LQR(problem, rho=0.1).K, LQR(problem).K, rtol=1e-2)


@pytest.mark.parametrize(
    ("weights", "field"),
    [
        ({"Q": [1.0, 0.1], "R": 0.01}, "weights.Q"),
        ({"Q": np.ones((3, 4)), "R": 0.01}, "weights.Q"),
        ({"Q": [1.0, -0.1, 0.1], "R": 0.01}, "weights.Q"),
        ({"Q": [1.0, 0.1, 0.1], "R": -0.01}, "weights.R"),
        ({"Q": [1.0, 0.1, 0.1], "R": 0.0}, "weights.R"),
        ({"Q": [1.0, 0.1, 0.1]}, "weights"),
        ({"Q": [1.0, 0.1, 0.1], "R": 0.01, "S": 1.0}, "weights"),
        ("energy", "weights"),
        (3.0, "weights"),
    ],
)
def test_a_bad_set_names_its_field_in_one_line(problem, weights, field: str) -> None:
    for name in ("lqr", "mpc-qp", "rmpc-lmi"):
        with pytest.raises(ParameterError) as info:
            make_controller(name, problem, weights=weights)
        assert info.value.field == field and "\n" not in str(info.value)


@pytest.mark.parametrize("rho", [0.0, -1.0, math.nan, math.inf])
def test_rho_must_be_positive(problem: ControlProblem, rho: float) -> None:
    with pytest.raises(ParameterError) as info:
        LQR(problem, rho=rho)
    assert info.value.field == "rho"


def test_a_given_set_is_stored_read_only(problem: ControlProblem) -> None:
    ctrl = LQR(problem, weights={"Q": [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.0]], "R": 1})
    assert not ctrl.options.weights["Q"].flags.writeable and ctrl.options.weights["R"] == 1.0
    with pytest.raises(TypeError):
        ctrl.options.weights["R"] = 2.0  # type: ignore[index]
