"""``rrd-nmpc`` as built for speed (issue 23) against the formulation it replaced: the same
NLP, so the same commands within IPOPT's stopping tolerance; its compiled constraints against
CasADi's own evaluation and differentiation."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from finroll.controllers.registry import make_controller, names_for
from finroll.controllers.ship4.nmpc_nlp import build_shooting_nlp, predicted_states
from finroll.controllers.ship4.problem import wrap_angle
from finroll.scenario import load_scenario
from finroll.simulation.harness import simulate
from finroll.studies.bench import run_bench

LATERAL = ("v", "r", "psi", "p", "phi", "delta")


@pytest.fixture(scope="module")
def loop():
    """30 s of rrd-nmpc's closed loop in the classic narrowband sea (ship with fins)."""
    resolved = load_scenario("sn-narrowband").replace(duration=30.0, transient=0.0).resolve()
    ctrl = make_controller("rrd-nmpc", resolved.problem)
    run = simulate(ctrl, resolved)
    assert run.n_steps == 60
    return resolved.problem, ctrl, run


class Reference:
    """The formulation before issue 23, written out: all 11 states, the RK4 map ``.map(N)``
    expanded in SX, CasADi's own derivatives, IPOPT's default options but for the
    Gauss-Newton Hessian, the shifted primal as the start."""

    def __init__(self, problem, ctrl, tol: float) -> None:
        model, o = problem.model, ctrl.options
        N, nx = o.horizon, model.nx
        x_op, u_op = problem.operating_point
        rows = [model.index(k) for k in LATERAL]
        self.N, self.nx, self.ipsi, self.heading = N, nx, model.index("psi"), x_op[rows[2]]
        Q = np.diag([0.0, o.q_r, o.q_psi, o.q_p, o.q_phi, 0.0])
        P = ctrl.terminal_weight
        r = o.rho * o.r_rudder
        X, U = ca.SX.sym("X", nx, N + 1), ca.SX.sym("U", 1, N)
        x0, psi_ref = ca.SX.sym("x0", nx), ca.SX.sym("psi_ref")
        inputs = ca.vertcat(U, ca.DM.ones(1, N) * u_op[1], ca.DM.zeros(len(u_op) - 2, N))
        X_next = problem.discrete.map(N)(X[:, :N], inputs, ca.DM.zeros(3, N))
        g = ca.vertcat(X[:, 0] - x0, ca.vec(X[:, 1:] - X_next), (U - X[rows[5], :N]).T)
        cost = r * ca.sumsqr(U)
        for k in range(1, N + 1):
            e = X[rows, k] - ca.DM(x_op[rows])
            e[2] = X[self.ipsi, k] - psi_ref
            cost += ca.bilin(ca.DM(P if k == N else Q), e, e)
        w, p = ca.vertcat(ca.vec(X), U.T), ca.vertcat(x0, psi_ref)
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
        H = ca.triu(ca.hessian(lam_f * cost, w)[0])  # Gauss-Newton: the cost's
        hess = ca.Function("h", [w, p, lam_f, lam_g], [H])
        opts = {"expand": True, "print_time": False, "hess_lag": hess}
        opts["ipopt"] = {"print_level": 0, "sb": "yes", "tol": tol, "max_iter": 200}
        self.solver = ca.nlpsol("ref", "ipopt", {"x": w, "p": p, "f": cost, "g": g}, opts)
        step = problem.limits.rudder_step
        self.lbx = np.r_[np.full((N + 1) * nx, -np.inf), np.full(N, -problem.limits.rudder_max)]
        self.lbg = np.r_[np.zeros((N + 1) * nx), np.full(N, -step)]
        self.w: np.ndarray | None = None

    def first_move(self, x: np.ndarray) -> float:
        N, nx = self.N, self.nx
        psi_ref = x[self.ipsi] - wrap_angle(x[self.ipsi] - self.heading)
        w0 = np.r_[np.tile(x, N + 1), np.zeros(N)] if self.w is None else self.w
        w0[:nx] = x
        sol = self.solver(
            x0=w0, p=np.r_[x, psi_ref], lbx=self.lbx, ubx=-self.lbx, lbg=self.lbg, ubg=-self.lbg
        )
        assert self.solver.stats()["return_status"] == "Solve_Succeeded"
        w = np.asarray(sol["x"]).ravel()
        X, U = w[: (N + 1) * nx].reshape(N + 1, nx), w[(N + 1) * nx :]
        self.w = np.r_[X[1:].ravel(), X[-1], U[1:], U[-1:]]
        return float(U[0])


def test_the_commands_are_the_reference_formulations_within_ipopts_tolerance(loop) -> None:
    """On rrd-nmpc's closed-loop states, its commands against the reference NLP solved to
    1e-10. IPOPT stops when the max-norm of its (scaled, by at most ``s_max = 100``) optimality
    error is below ``tol``; the command weight makes the Hessian of the problem reduced to the
    ``N`` commands at least ``2 rho r_rudder`` (the dynamics only add ``Q``-weighted terms, all
    positive semidefinite), so a residual below ``tol`` in each of the ``n`` variables moves the
    commands by at most ``s_max sqrt(n) tol / (2 rho r_rudder)`` (2-norm). The bound is that of
    the two tolerances added."""
    problem, ctrl, run = loop
    o = ctrl.options
    ref = Reference(problem, ctrl, tol=1e-10)
    n = (o.horizon + 1) * problem.model.nx + o.horizon
    bound = 100.0 * math.sqrt(n) * (o.tol + 1e-10) / (2.0 * o.rho * o.r_rudder)
    gaps = [
        abs(float(u[0]) - ref.first_move(x))
        for x, u in zip(run.states_measured, run.u, strict=False)
    ]
    assert np.all(run.status == "ok")
    assert max(abs(run.u[:, 0])) > np.radians(1.0)  # the rudder works in this sea
    assert max(gaps) <= bound  # 1.6e-6 rad at tol 1e-8; measured 6.4e-11 (issue 23)


def test_the_compiled_constraints_are_casadis(loop) -> None:
    """The compiled ``g`` equals the virtual machine's (it rounds the same way), and its
    compiled Jacobian (the node Jacobians assembled) CasADi's differentiation of the expanded
    rows, at a closed-loop point with a moving rudder."""
    problem, ctrl, run = loop
    if ctrl.jit_compiler is None:
        pytest.skip("no C compiler: rrd-nmpc runs in the virtual machine")
    kept = predicted_states(problem)
    N = ctrl.options.horizon
    args = {"horizon": N, "Q": np.eye(6), "P": np.eye(6), "r": 1.0}
    args |= {"rows": [problem.model.index(k) for k in LATERAL], "ipopt": {}}
    compiled = build_shooting_nlp(problem, jit=True, **args).constraints
    plain = build_shooting_nlp(problem, jit=False, **args).constraints
    xs = run.states_measured[20 : 20 + N + 1][:, kept]
    w, p = np.r_[xs.ravel(), run.u[20 : 20 + N, 0]], np.r_[xs[0], 0.0]
    assert np.array_equal(np.asarray(compiled(w, p)), np.asarray(plain(w, p)))
    J_compiled = np.asarray(ca.densify(compiled.jacobian()(w, p, compiled(w, p))[0]))
    J_plain = np.asarray(ca.densify(plain.jacobian()(w, p, plain(w, p))[0]))
    assert np.abs(J_compiled).max() > 1.0  # the identity blocks at least
    np.testing.assert_allclose(J_compiled, J_plain, rtol=1e-12, atol=1e-14)


def test_finroll_bench_times_the_ship_controllers_on_their_full_states() -> None:
    """``finroll bench --scenario sn-narrowband``: the ship's controllers by default, each
    replayed on the full measured states of its own closed loop."""
    sc = load_scenario("sn-narrowband").replace(duration=5.0, transient=0.0)
    out = run_bench(["rrd-mpc", "rrd-nmpc"], sc, steps=3)
    assert set(out) == {"rrd-mpc", "rrd-nmpc"}
    assert all(r.wall.size == 3 and np.all(np.isfinite(r.wall)) for r in out.values())
    assert np.all(out["rrd-nmpc"].solver > 0.0)  # IPOPT's own time, reported per step
    defaults = run_bench(None, sc, steps=1)  # every registered ship controller, no 1-DOF one
    assert set(defaults) == set(names_for("ship4"))


def test_finroll_bench_on_the_ship_checks_no_1dof_target(capsys) -> None:
    """The passive one-hour target is ss6's (1-DOF plant): a ship bench does not print it."""
    from finroll.cli.main import main

    argv = ["bench", "--scenario", "sn-narrowband", "--controllers", "rrd-lq", "--steps", "2"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "rrd-lq p99 / Ts [%]" in out and "passive one-hour run" not in out


def test_the_real_time_iteration_follows_the_converged_nmpc() -> None:
    """rrd-nmpc-rti on its own closed loop (60 s, narrowband sea) against rrd-nmpc converged
    (IPOPT at 1e-10, warm-started along the same states). Its first step is IPOPT's, so the
    same command within the two tolerances; every later one is one SQP step from a start a
    sample old, whose error is second order in the problem's change over the sample: here
    below 2 % of the RMS rudder command (measured: 0.8 % at most, 0.025 % median)."""
    resolved = load_scenario("sn-narrowband").replace(duration=60.0, transient=0.0).resolve()
    run = simulate(make_controller("rrd-nmpc-rti", resolved.problem), resolved)
    assert run.n_steps == 120 and np.all(run.status == "ok")
    assert [i["method"] for i in run.info[:2]] == ["ipopt", "sqp-step"]
    converged = make_controller("rrd-nmpc", resolved.problem, tol=1e-10)
    converged.reset(run.states_measured[0])
    want = np.array([converged.step(x, 0.0).u[0] for x in run.states_measured])
    gaps = np.abs(run.u[:, 0] - want)
    rms = float(np.sqrt(np.mean(want**2)))
    assert rms > np.radians(1.0)
    assert gaps[0] <= 1e-6  # both IPOPT (bound as above, 1.6e-6 rad)
    assert gaps.max() <= 0.02 * rms
    assert gaps.max() > 1e-8  # one step is not the converged solution
