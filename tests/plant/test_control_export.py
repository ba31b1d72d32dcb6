"""Issue 25 item 9: python-control users close the loop and simulate the nonlinear plant."""

from __future__ import annotations

import numpy as np
import pytest

from finroll.errors import ParameterError
from finroll.plant.control_export import to_nonlinear_iosystem
from finroll.plant.linearize import linearize
from finroll.plant.params import preset

control = pytest.importorskip("control")


@pytest.fixture(scope="module")
def ship():
    return preset("paper-consistent")


def test_feedback_of_the_state_outputs_closes_the_loop(ship):
    lin = linearize(ship, Ts=0.5)
    G = lin.to_control("fin", outputs="state")
    assert G.output_labels == ["phi", "p", "alpha_m"] and G.input_labels == ["alpha_c"]
    K, _, _ = control.dlqr(G.A, G.B, np.diag([1.0, 0.1, 0.1]), 0.01)
    closed = control.feedback(G, K)  # u = r - K x
    expected = np.linalg.eigvals(lin.A - lin.B @ K)
    np.testing.assert_allclose(
        np.sort_complex(closed.poles()), np.sort_complex(expected), rtol=1e-12, atol=1e-12
    )
    assert np.all(np.abs(closed.poles()) < 1.0)  # stable
    assert lin.to_control("fin").noutputs == 4  # the default keeps alpha_e
    with pytest.raises(ParameterError, match="outputs"):
        lin.to_control("fin", outputs="states")


def test_the_nonlinear_system_linearises_to_finrolls_model(ship):
    sys = to_nonlinear_iosystem(ship)
    assert isinstance(sys, control.NonlinearIOSystem)
    assert sys.input_labels == ["alpha_c", "tau_d"]
    assert sys.output_labels == ["phi", "p", "alpha_m", "alpha_e"]
    # python-control's finite differences against finroll's CasADi Jacobians
    ours = linearize(ship)
    theirs = control.linearize(sys, np.zeros(3), np.zeros(2))
    np.testing.assert_allclose(theirs.A, ours.A, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(theirs.B[:, :1], ours.B, rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(theirs.B[:, 1:], ours.E, rtol=1e-5, atol=1e-18)
    np.testing.assert_allclose(theirs.C, ours.C, rtol=1e-5, atol=1e-9)


def test_the_discrete_system_steps_finrolls_sampled_model(ship):
    from finroll.plant.model import RollModel

    Ts = 0.5
    sys = to_nonlinear_iosystem(ship, Ts=Ts)
    assert sys.dt == Ts
    t = np.arange(41) * Ts
    u = np.vstack([np.full(t.size, 0.1), 2e6 * np.sin(0.42 * t)])
    x0 = np.array([0.2, 0.0, 0.0])
    resp = control.input_output_response(sys, t, u, x0)
    F = RollModel(ship).discrete(Ts)
    x = x0.copy()
    for k in range(t.size - 1):  # the same map, stepped by hand
        x = np.asarray(F(x, u[0, k], u[1, k])).ravel()
    np.testing.assert_allclose(resp.states[:, -1], x, rtol=1e-12, atol=1e-15)
    # a large roll: the nonlinear GZ and damping, not the linear model
    lin = linearize(ship, Ts=Ts)
    xl = x0.copy()
    for k in range(t.size - 1):
        xl = lin.A @ xl + lin.B[:, 0] * u[0, k] + lin.E[:, 0] * u[1, k]
    assert not np.allclose(xl, x, rtol=1e-3)
