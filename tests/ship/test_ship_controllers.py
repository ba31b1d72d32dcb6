"""The container ship's controllers: the conformance check on every preset they apply to, the
plant families kept apart, and each formulation against an independent computation."""

from __future__ import annotations

import control
import numpy as np
import pytest

from finroll.controllers.base import ControlProblem, StepResult
from finroll.controllers.registry import REGISTRY, make_controller, names_for, spec
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.checker import check_ship_controller
from finroll.controllers.ship4.common import nomoto, pid_gains
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.errors import FinrollError, ParameterError
from finroll.plant.params import preset
from finroll.plant.son_nomoto import SHIP_PRESETS, ship_preset

SHIP = names_for("ship4")
NEEDS_FINS = {"fins-lq", "rrd-fins-mpc"}


@pytest.fixture(scope="module")
def problems() -> dict[str, ShipControlProblem]:
    return {name: ShipControlProblem(ship_preset(name), Ts=0.5) for name in SHIP_PRESETS}


def test_the_families_are_registered_apart() -> None:
    formulations = {"heading-pid", "heading-lq", "rrd-lq", "fins-lq", "rrd-mpc", "rrd-fins-mpc"}
    formulations |= {"rrd-nmpc", "rrd-nmpc-rti"}
    formulations |= {"rrd-rmpc-offline"}
    assert set(SHIP) == formulations
    assert not set(SHIP) & set(names_for("roll"))
    for name in REGISTRY:  # the spec's family is the class's
        assert getattr(spec(name).load(), "plant", "roll") == spec(name).plant


@pytest.mark.parametrize("preset_name", sorted(SHIP_PRESETS))
@pytest.mark.parametrize("name", sorted(SHIP))
def test_every_ship_controller_conforms(name, preset_name, problems) -> None:
    problem = problems[preset_name]
    if name in NEEDS_FINS and not problem.params.has_fins:
        with pytest.raises(ParameterError, match="a ship with fins"):
            make_controller(name, problem)
        return
    check_ship_controller(make_controller(name, problem), problem, n_steps=10, seed=1)


def test_a_controller_of_one_family_is_refused_on_the_other(problems) -> None:
    with pytest.raises(FinrollError, match=r"is for the 1-DOF fin-roll plant .* heading-pid"):
        make_controller("lqr", problems["son-nomoto"])
    with pytest.raises(FinrollError, match="is for the 4-DOF container ship"):
        make_controller("rrd-lq", ControlProblem(preset("paper-consistent")))


def test_the_checker_catches_a_controller_past_the_rudder_limit(problems) -> None:
    problem = problems["son-nomoto"]

    class TooMuch(ShipControllerBase):
        name = "probe"

        def step(self, x, t):  # past the base class's clip
            return StepResult(problem.command(problem.limits.rudder_max + 1e-6))

    with pytest.raises(AssertionError, match="exceeds"):
        check_ship_controller(TooMuch(problem), problem)


def test_heading_pid_is_placed_on_the_nomoto_model(problems) -> None:
    problem = problems["son-nomoto"]
    ctrl = make_controller("heading-pid", problem, omega=0.04, zeta=0.9, lowpass=None)
    assert ctrl.gains == pid_gains(*nomoto(problem), 0.04, 0.9)
    x = problem.operating_point[0].copy()
    x[problem.model.index("psi")] = 0.01  # 0.57 deg to starboard: rudder to port
    ctrl.reset(x)
    kp = ctrl.gains[0]  # first step: no integral yet, no yaw rate
    assert ctrl.step(x, 0.0).u[0] == pytest.approx(-kp * 0.01, rel=1e-12)


def _lq_gain(problem, states, inputs, q, r):
    A, B, _ = problem.lateral.select(states, inputs)
    K, _, _ = control.dlqr(A, B, np.diag(q), np.diag(r))
    return K


def test_rrd_lq_without_filters_is_the_dlqr_gain(problems) -> None:
    problem = problems["son-nomoto-rrd"]
    states = ("v", "r", "psi", "p", "phi", "delta")
    ctrl = make_controller("rrd-lq", problem, lowpass=None, highpass=None, rho=2.0)
    K = _lq_gain(problem, states, ("delta_c",), [0, 1000, 1, 1000, 10, 0], [10.0])
    np.testing.assert_allclose(ctrl.K, K, rtol=1e-9)
    x = problem.operating_point[0].copy()
    x[problem.model.index("p")] = 1e-3
    ctrl.reset(x)
    dx = problem.lateral_state(x)[[problem.lateral.index(k) for k in states]]
    assert ctrl.step(x, 0.0).u[0] == pytest.approx(-float(K[0] @ dx), rel=1e-12)


@pytest.mark.parametrize("name", ["rrd-mpc", "rrd-fins-mpc"])
def test_the_mpc_away_from_its_limits_is_the_lq_gain(name, problems) -> None:
    """With the Riccati tail and no active constraint, the first move of the finite-horizon
    QP is the infinite-horizon LQ gain's (to OSQP's tolerance, tightened to 1e-10)."""
    problem = problems["son-nomoto-fins"]
    fins = name == "rrd-fins-mpc"
    states = ("v", "r", "psi", "p", "phi", "delta") + (("alpha_m",) if fins else ())
    inputs = ("delta_c",) + (("alpha_c",) if fins else ())
    q = [0, 1000, 1, 1000, 10, 0] + ([0] if fins else [])
    K = _lq_gain(problem, states, inputs, q, [5.0] * len(inputs))
    ctrl = make_controller(name, problem, eps_abs=1e-10, eps_rel=1e-10, lowpass=None, highpass=None)
    x = problem.operating_point[0].copy()
    x[problem.model.index("p")] = 2e-4
    x[problem.model.index("psi")] = 1e-3
    ctrl.reset(x)
    dx = problem.lateral_state(x)[[problem.lateral.index(k) for k in states]]
    u = ctrl.step(x, 0.0).u
    np.testing.assert_allclose(u[[0, 2][: len(inputs)]], -K @ dx, rtol=1e-5, atol=1e-9)


def test_the_mpc_keeps_the_slow_rudder_off_its_rate_limit(problems) -> None:
    """Course-keeping rudder (5 deg/s, T_R = 1 s): |delta_c - delta| <= 5 deg, where the LQ
    gain would ask for more."""
    problem = problems["son-nomoto"]
    ctrl = make_controller("rrd-mpc", problem, lowpass=None, highpass=None)
    x = problem.operating_point[0].copy()
    x[problem.model.index("p")] = np.radians(1.0)  # a strong roll rate: a large rudder
    ctrl.reset(x)
    u = ctrl.step(x, 0.0).u
    step = problem.limits.rudder_step
    assert abs(float(-(ctrl.K @ problem.lateral_state(x)[:6])[0])) > step  # the LQ would pass it
    assert abs(u[0] - x[problem.model.index("delta")]) <= step * (1 + 1e-6)


def test_the_band_weighted_mpc_away_from_its_limits_is_the_augmented_lq_gain(problems) -> None:
    """With the band filters on (0.1 and 0.05 rad/s), the condensed QP's first move over a
    few samples is the LQ gain of the filter-augmented model (scipy's Riccati solution) on
    the augmented state, the filters run beside it here (to OSQP's tolerance, 1e-10)."""
    from scipy import linalg

    from finroll.controllers.ship4.common import BandWeighting

    problem = problems["son-nomoto-fins"]
    states = ("v", "r", "psi", "p", "phi", "delta")
    A, B, _ = problem.lateral.select(states, ("delta_c",))
    band = BandWeighting(A, B, (1000.0, 1.0, 1000.0, 10.0), 0.1, 0.05, problem.Ts)
    R = np.array([[5.0]])
    P = linalg.solve_discrete_are(band.A, band.B, band.Q, R)
    K = np.linalg.solve(R + band.B.T @ P @ band.B, band.B.T @ P @ band.A)
    ctrl = make_controller("rrd-mpc", problem, eps_abs=1e-10, eps_rel=1e-10)
    x = problem.operating_point[0].copy()
    rows = [problem.lateral.index(k) for k in states]
    ctrl.reset(x)
    rng = np.random.default_rng(3)
    for k in range(4):
        x = problem.operating_point[0].copy()
        x[problem.model.index("p")] = 2e-4 * rng.normal()
        x[problem.model.index("psi")] = 1e-3 * rng.normal()
        x[problem.model.index("phi")] = 1e-3 * rng.normal()
        want = -float(K[0] @ band.augment(problem.lateral_state(x)[rows]))
        got = ctrl.step(x, 0.5 * k).u[0]
        assert got == pytest.approx(want, rel=1e-5, abs=1e-9)


def test_the_nmpc_near_straight_running_is_the_linear_mpc(problems) -> None:
    """Small deviations (0.01 deg/s roll rate, 0.06 deg heading): the nonlinear model is its
    linearisation to second order, so rrd-nmpc's first move is rrd-mpc's without the band
    filters (the same cost) within 1 %; IPOPT at 1e-10."""
    problem = problems["son-nomoto-rrd"]
    nmpc = make_controller("rrd-nmpc", problem, tol=1e-10)
    mpc = make_controller(
        "rrd-mpc", problem, eps_abs=1e-10, eps_rel=1e-10, lowpass=None, highpass=None
    )
    x = problem.operating_point[0].copy()
    x[problem.model.index("p")] = 2e-4
    x[problem.model.index("psi")] = 1e-3
    for c in (nmpc, mpc):
        c.reset(x)
    got, want = nmpc.step(x, 0.0), mpc.step(x, 0.0)
    assert got.status.value == "ok"
    assert abs(want.u[0]) > 1e-4  # a move worth comparing
    assert got.u[0] == pytest.approx(want.u[0], rel=1e-2)


def test_the_nmpc_keeps_the_slow_rudder_off_its_rate_limit(problems) -> None:
    """Course-keeping rudder (5 deg/s, T_R = 1 s): |delta_c - delta| <= 5 deg (IPOPT's
    constraint tolerance), where the LQ gain would ask for more."""
    problem = problems["son-nomoto"]
    ctrl = make_controller("rrd-nmpc", problem)
    x = problem.operating_point[0].copy()
    x[problem.model.index("p")] = np.radians(1.0)
    ctrl.reset(x)
    u = ctrl.step(x, 0.0).u
    step = problem.limits.rudder_step
    assert abs(u[0]) > 0.9 * step
    assert abs(u[0] - x[problem.model.index("delta")]) <= step * (1 + 1e-6)
