"""rmpc-sat: the ellipsoid is invariant for the *saturated* loop, checked on sampled states.

The certificate (finroll.controllers.lmi.saturation_lmi) says: on E = {x' Q^-1 x <= 1}, for
every plant of the set, u = sat(F x) makes V = gamma x' Q^-1 x fall by at least the stage
cost. The tests sample E (inside and on its boundary) and step each plant independently: its
linearisation (the LDI the LMIs are posed on) and its nonlinear RK4 map (whose remainder the
Lipschitz W must cover, on the states of E inside the Lipschitz region).
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.controllers.base import ControlProblem, Status
from finroll.controllers.lmi.saturation import SaturatedRobustMPC
from finroll.controllers.lmi.saturation_lmi import check_saturated
from finroll.plant.lipschitz import Region
from finroll.plant.model import RollModel
from finroll.plant.params import preset
from finroll.units import from_deg

#: Relative tolerance of a usable solution on its LMIs (the numpy check's USE_TOL: Clarabel
#: stops "almost solved" on part of the high-gain solves, which the controller reports
#: INACCURATE and still uses).
LMI_TOL = 1e-5


def _ellipsoid_samples(Q: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` states of {x' Q^-1 x <= 1}: half on the boundary, half uniform inside."""
    L = np.linalg.cholesky(Q)
    s = rng.standard_normal((n, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    radius = np.where(np.arange(n) < n // 2, 1.0, rng.random(n) ** (1 / 3))
    return (s * radius[:, None]) @ L.T


def _reachable_samples(Q: np.ndarray, u_max: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` states of the ellipsoid with ``|alpha_m| <= u_max`` (the saturated actuator's
    states): alpha_m uniform, (phi, p) on the boundary or inside the ellipse that slice cuts.

    The ellipsoid itself is far longer in alpha_m (it must hold the *unsaturated* vertex
    ``(A + B F) x`` of the hull), so uniform samples of it almost never have such a fin angle.
    """
    P = np.linalg.inv(Q)
    Pyy, Pya, Paa = P[:2, :2], P[:2, 2], P[2, 2]
    a_lim = min(u_max, 1.0 / np.sqrt(Paa - Pya @ np.linalg.solve(Pyy, Pya)))
    a = rng.uniform(-a_lim, a_lim, n)
    centre = -np.outer(a, np.linalg.solve(Pyy, Pya))
    rad2 = 1.0 - a**2 * (Paa - Pya @ np.linalg.solve(Pyy, Pya))
    s = rng.standard_normal((n, 2))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    r = np.sqrt(rad2) * np.where(np.arange(n) < n // 2, 1.0, np.sqrt(rng.random(n)))
    L = np.linalg.cholesky(Pyy)  # y' Pyy y = |L' y|^2
    y = centre + np.linalg.solve(L.T, (s * r[:, None]).T).T
    return np.column_stack([y, a])


#: (plant set, half width, least share of the reachable states where F x saturates): the
#: +-20 % box has no common quadratic Lyapunov function (the LMIs are infeasible there,
#: docs/robust.md); 5 % is inside what they certify, with a gentler F.
CASES = [("nominal", 0.2, 0.1), ("extremes", 0.05, 0.05)]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}-{c[1]:g}")
def solved(request) -> tuple[SaturatedRobustMPC, np.ndarray, float]:
    plants, half_width, share = request.param
    problem = ControlProblem(preset("paper-consistent-fins4"))
    ctrl = SaturatedRobustMPC(
        problem, plants=plants, half_width=half_width, weights="bryson", rho=0.01
    )
    x = from_deg(np.array([6.0, 2.0, 0.0]))
    return ctrl, x, share


def test_the_saturated_feedback_decreases_V_on_every_plant_of_the_set(solved) -> None:
    ctrl, x, least = solved
    sol = ctrl.solve(x)
    assert sol.status in (Status.OK, Status.INACCURATE)
    assert sol.Q is not None and sol.F is not None
    assert sol.gamma is not None
    u_max = ctrl.data.base.u_max
    rng = np.random.default_rng(0)
    reachable = _reachable_samples(sol.Q, u_max, 4000, rng)
    X = np.vstack([_ellipsoid_samples(sol.Q, 4000, rng), reachable])
    v = X @ sol.F.ravel()
    u = np.clip(v, -u_max, u_max)
    share = np.mean(np.abs(reachable @ sol.F.ravel()) > u_max)
    assert share > least, share  # the fin saturates inside the set
    Qi = np.linalg.inv(sol.Q)
    V = sol.gamma * np.einsum("ni,ij,nj->n", X, Qi, X)
    stage = np.einsum("ni,ij,nj->n", X, ctrl.data.base.Qx, X) + ctrl.data.base.Ru * u**2
    for A, B in ctrl.data.plants:
        Xn = X @ A.T + np.outer(u, B[:, 0])
        Vn = sol.gamma * np.einsum("ni,ij,nj->n", Xn, Qi, Xn)
        assert np.all(Vn - V <= -stage + LMI_TOL * sol.gamma), "V must fall by the stage cost"
        assert np.all(np.einsum("ni,ij,nj->n", Xn, Qi, Xn) <= 1.0 + LMI_TOL)


def test_the_ellipsoid_is_invariant_for_the_nonlinear_plants_inside_the_region(solved) -> None:
    """The RK4 map of every plant of the set, on sampled states the actuator can reach inside
    the Lipschitz region (where W bounds the remainder): V does not grow (so the next state
    stays in the ellipsoid)."""
    ctrl, x, _ = solved
    sol = ctrl.solve(x)
    assert sol.Q is not None and sol.F is not None
    u_max = ctrl.data.base.u_max
    X = _reachable_samples(sol.Q, u_max, 2000, np.random.default_rng(1))
    region = Region()
    inside = np.all(np.abs(X) <= region.upper[:3], axis=1)
    assert inside.mean() > 0.9  # the test is about the region's states: most of them
    X = X[inside]
    u = np.clip(X @ sol.F.ravel(), -u_max, u_max)
    Qi = np.linalg.inv(sol.Q)
    from finroll.plant.uncertainty import perturbed

    for change in ctrl.changes:
        step = RollModel(perturbed(ctrl.problem.params, change)).discrete(0.5).map(X.shape[0])
        Xn = np.asarray(step(X.T, u[None, :], np.zeros((1, X.shape[0])))).T
        ell = np.einsum("ni,ij,nj->n", Xn, Qi, Xn)
        ell0 = np.einsum("ni,ij,nj->n", X, Qi, X)
        assert np.all(ell <= np.maximum(ell0, 1e-12) * (1 + LMI_TOL) + LMI_TOL), change


def test_the_rate_bound_keeps_the_nonlinear_effective_angle_below_stall(solved) -> None:
    """|p| <= p_stall on E and |alpha_m| <= u_max (the saturated actuator) => no stall."""
    ctrl, x, _ = solved
    sol = ctrl.solve(x)
    assert sol.Q is not None
    u_max = ctrl.data.base.u_max
    X = _reachable_samples(sol.Q, u_max, 4000, np.random.default_rng(2))
    assert np.max(np.abs(X[:, 1])) <= ctrl.data.rate_max * (1 + LMI_TOL)
    worst = X.copy()
    worst[:, 2] = -np.sign(X[:, 1]) * u_max  # the fin angle that adds to the flow angle
    alpha_e = RollModel(ctrl.problem.params).alpha_e_of(worst)
    assert np.max(np.abs(alpha_e)) <= ctrl.problem.limits.alpha_stall * (1 + 1e-9)


def test_the_numpy_check_agrees_with_the_solver(solved) -> None:
    ctrl, x, _ = solved
    sol = ctrl.solve(x)
    check = check_saturated(ctrl.data, x, sol)
    assert len(check.margins) == 4 + 2 * len(ctrl.data.plants)
    assert check.worst >= -LMI_TOL and check.ellipsoid <= 1 + 10 * LMI_TOL


def test_a_state_above_the_stall_rate_is_infeasible_and_falls_back() -> None:
    problem = ControlProblem(preset("paper-printed"))
    ctrl = SaturatedRobustMPC(problem)
    ctrl.reset(np.zeros(3))
    too_fast = np.array([0.0, 1.5 * ctrl.data.rate_max, 0.0])
    first = ctrl.step(too_fast, 0.0)
    assert first.status is Status.INFEASIBLE and first.info["fallback"] == "lqr"
    ok = ctrl.step(from_deg(np.array([3.0, 1.0, 0.0])), 0.5)
    assert not ok.status.is_failure and ok.info["fallback"] is None
    again = ctrl.step(too_fast, 1.0)
    assert again.info["fallback"] == "last_gain"
    F = np.array(ok.info["F"])
    sat = problem.limits.alpha_sat
    assert again.u == pytest.approx(float(np.clip(F @ too_fast, -sat, sat)), abs=1e-15)


def test_u_max_at_or_above_stall_is_refused_naming_it() -> None:
    from finroll.errors import ParameterError

    problem = ControlProblem(preset("paper-printed").replace(alpha_stall=from_deg(15.0)))
    with pytest.raises(ParameterError, match="u_max"):
        SaturatedRobustMPC(problem, W=0.0)


@pytest.mark.parametrize(("half_width", "feasible"), [(0.05, True), (0.1, True), (0.2, False)])
def test_the_20_percent_box_has_no_common_quadratic_lyapunov_function(half_width, feasible):
    """docs/robust.md: with the two extremes (roll frequency -18 % / +22 % at 0.2) the LMIs
    need one ellipsoid that every plant's saturated loop shrinks; a lightly damped roll mode
    (zeta 0.10-0.13) has none across that spread of frequency. W = 0 (no remainder) isolates
    the parameter set."""
    problem = ControlProblem(preset("paper-printed"))
    ctrl = SaturatedRobustMPC(problem, plants="extremes", half_width=half_width, W=0.0)
    sol = ctrl.solve(from_deg(np.array([6.0, 2.0, 0.0])))
    assert sol.has_solution is feasible
    assert (sol.status is Status.INFEASIBLE) is not feasible
