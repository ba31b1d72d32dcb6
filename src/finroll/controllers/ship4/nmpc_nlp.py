"""The NLP of ``rrd-nmpc``: multiple shooting on the 4-DOF RK4 map, its constraints compiled.

Variables ``w = [s_0 .. s_N, delta_c,0 .. delta_c,N-1]`` (``(N + 1) ns + N``, ``s`` the
``ns`` predicted states: all but the position), parameters ``p = [s(k), psi_ref]``; constraint
rows ``g = [s_0 - s(k), s_1 - F(s_0, delta_c,0), ..,
s_N - F(s_{N-1}, delta_c,N-1), delta_c,k - delta_k (k < N)]``, the first ``(N + 1) ns`` equal
to zero, the last ``N`` within the servo's step ``T_R delta'_max``; the rudder magnitude limit
is a bound on ``w``. The cost is in :mod:`.nmpc`'s docstring.

Where the time of a step goes: before issue 23 most of it was the Jacobian of the
constraints, the RK4 map (4 substeps, 16 evaluations of the 4-DOF model) differentiated at the
``N`` nodes in CasADi's virtual machine, then the constraints themselves. So both are generated
as C (one shooting node's map and its Jacobian, looped over the nodes) and compiled once per
problem (:func:`finroll.controllers.mpc.jit.jit_compile`, cached in the user cache folder);
IPOPT calls them through CasADi (the library's ``jac_`` function is ``g``'s derivative). The
compiled code rounds as the virtual machine does (no floating-point contraction). The cost and
its Hessian stay in the virtual machine (a few hundred instructions). The position ``x, y`` is
not predicted (:func:`predicted_states`). ``pytest benchmarks/test_ship_step_time.py -k ratio``
reports the shares of the step now (``extra_info``: the function evaluations, the Jacobian,
the rest of IPOPT, Python).

The Lagrangian Hessian is the Gauss-Newton one
(:func:`~finroll.controllers.mpc.nmpc.gauss_newton_hessian`: the cost's, constant; the
dynamics' curvature dropped, the rate rows are linear). It shapes IPOPT's steps, not the
solution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from finroll.cache import content_key
from finroll.controllers.mpc.jit import jit_compile
from finroll.controllers.mpc.nmpc import _LEAN_OPTIONS, _WARM_OPTIONS, gauss_newton_hessian
from finroll.controllers.ship4.problem import ShipControlProblem

__all__ = ["NLP_NAME", "ShootingNLP", "build_shooting_nlp", "predicted_states"]

#: Name of the compiled constraint function (its Jacobian is ``jac_`` + this).
NLP_NAME = "rrd_nmpc_g"
#: The states the NLP does not predict (see :func:`predicted_states`).
_POSITION = ("x", "y")


@dataclass(frozen=True, eq=False)
class ShootingNLP:
    """The solver of one problem and what it was built from.

    Attributes
    ----------
    solver : casadi.Function
        IPOPT's ``nlpsol`` (inputs ``x0, p, lbx, ubx, lbg, ubg, lam_x0, lam_g0``).
    constraints : casadi.Function
        ``(w, p) -> g`` (compiled or not).
    compiler : str or None
        The C compiler of :attr:`constraints`; None when the virtual machine evaluates it.
    rti : casadi.Function or None
        With ``rti``: one SQP step of the same NLP (CasADi's ``sqpmethod``, ``max_iter = 1``,
        full step, the Gauss-Newton Hessian, the QP solved by ``qrqp``: an active-set method
        on the sparse QP), the real-time iteration of ``rrd-nmpc-rti``.
    """

    solver: ca.Function
    constraints: ca.Function
    compiler: str | None
    rti: ca.Function | None = None


#: Solvers kept per process (a sweep builds a controller per run on the same ship).
_NLPS: dict[str, ShootingNLP] = {}
_NLPS_KEPT = 8


def build_shooting_nlp(
    problem: ShipControlProblem,
    *,
    horizon: int,
    Q: np.ndarray,
    P: np.ndarray,
    r: float,
    rows: list[int],
    ipopt: dict[str, Any],
    jit: bool,
    rti: bool = False,
) -> ShootingNLP:
    """The NLP solver of ``rrd-nmpc`` (module docstring), built once per process and problem.

    Parameters
    ----------
    problem : ShipControlProblem
    horizon : int
        ``N`` [samples].
    Q, P : ndarray
        Stage and terminal weights of the lateral deviation ``[v, r, psi, p, phi, delta]``.
    r : float [1/rad^2]
        Weight on the rudder command.
    rows : list of int
        Positions of the lateral states in the full state.
    ipopt : dict
        IPOPT's ``tol`` and ``max_iter`` (the warm-start and lean options are added).
    jit : bool
        Compile the constraints and their Jacobian (a warning and the virtual machine when
        there is no C compiler).
    rti : bool
        Build the one-SQP-step solver too (:attr:`ShootingNLP.rti`).
    """
    key = content_key(
        [
            repr(problem.params),
            repr((problem.Ts, problem.rpm, problem.heading, horizon, r, rows, jit, rti)),
            repr(sorted(ipopt.items())),
            np.asarray(Q, dtype=float).tobytes(),
            np.asarray(P, dtype=float).tobytes(),
        ]
    )
    if key not in _NLPS:
        _NLPS[key] = _make(problem, horizon, Q, P, r, rows, ipopt, jit, rti)
        while len(_NLPS) > _NLPS_KEPT:
            _NLPS.pop(next(iter(_NLPS)))
    return _NLPS[key]


def predicted_states(problem: ShipControlProblem) -> list[int]:
    """Positions of the states the NLP predicts: all but the position ``x, y``, on which no
    force, moment or other rate depends (checked in :func:`_stage`) and which the cost does not
    weigh, so leaving them out changes none of the other variables' solution."""
    names = problem.model.state_names
    return [i for i, k in enumerate(names) if k not in _POSITION]


def _stage(problem: ShipControlProblem) -> tuple[ca.Function, ca.Function]:
    """One shooting node on the predicted states ``s``: ``(s, delta_c) -> s+`` (shaft at the
    operating point, fins at zero, no wave) and ``(s, delta_c) -> (s+, d s+ / d[s, delta_c])``,
    the Jacobian by reverse mode (one adjoint sweep per predicted state: fewer instructions
    than CasADi's default choice here)."""
    model, kept = problem.model, predicted_states(problem)
    u_op = problem.operating_point[1]
    x, delta_c = ca.SX.sym("x", model.nx), ca.SX.sym("delta_c")
    u = ca.vertcat(delta_c, float(u_op[1]), ca.DM.zeros(len(u_op) - 2))
    x_next = problem.discrete(x, u, ca.DM.zeros(3))[kept]
    position = x[[model.index(k) for k in _POSITION]]
    if ca.depends_on(x_next, position):
        raise AssertionError("the ship's rates depend on its position")
    s = ca.SX.sym("s", len(kept))
    full = ca.SX.zeros(model.nx)
    full[kept] = s
    s_next = ca.substitute(x_next, x, full)
    step = ca.Function("rrd_nmpc_node", [s, delta_c], [s_next])
    z = ca.vertcat(s, delta_c)
    pattern = ca.jacobian_sparsity(s_next, z)
    jac = ca.project(ca.jtimes(s_next, z, ca.DM.eye(len(kept)), True).T, pattern)
    return step, ca.Function("rrd_nmpc_node_jac", [s, delta_c], [s_next, jac])


def _constraints(problem: ShipControlProblem, N: int) -> tuple[ca.Function, ca.Function]:
    """``g(w, p)`` and its Jacobian ``(w, p, g) -> (dg/dw, dg/dp)``, the nodes mapped."""
    kept = predicted_states(problem)
    nx, i_delta = len(kept), kept.index(problem.model.index("delta"))
    step, node_jac = _stage(problem)
    w, p = ca.MX.sym("w", (N + 1) * nx + N), ca.MX.sym("p", nx + 1)
    X, U = ca.reshape(w[: (N + 1) * nx], nx, N + 1), w[(N + 1) * nx :].T

    def rows(X_next: ca.MX) -> ca.MX:
        return ca.vertcat(X[:, 0] - p[:nx], ca.vec(X[:, 1:] - X_next), (U - X[i_delta, :N]).T)

    g = ca.Function(NLP_NAME, [w, p], [rows(step.map(N)(X[:, :N], U))], ["x", "p"], ["g"])
    _, J = node_jac.map(N)(X[:, :N], U)  # nx x N (nx + 1): [A_k, B_k] side by side
    eye = ca.DM.eye(nx)
    blocks: list[ca.MX] = [ca.horzcat(eye, ca.MX(nx, N * nx + N))]
    for k in range(N):
        A, B = J[:, k * (nx + 1) : k * (nx + 1) + nx], J[:, k * (nx + 1) + nx]
        column = ca.DM(ca.Sparsity.triplet(1, N, [0], [k]), 1.0)
        before, after = ca.MX(nx, k * nx), ca.MX(nx, (N - 1 - k) * nx)
        blocks.append(ca.horzcat(before, -A, eye, after, ca.mtimes(-B, column)))
    servo = ca.Sparsity.triplet(
        N, (N + 1) * nx, list(range(N)), [k * nx + i_delta for k in range(N)]
    )
    blocks.append(ca.MX(ca.horzcat(ca.DM(servo, -1.0), ca.DM.eye(N))))
    dg_dp = ca.DM(
        ca.Sparsity.triplet((N + 1) * nx + N, nx + 1, list(range(nx)), list(range(nx))), -1.0
    )
    out_g = ca.MX.sym("out_g", g.size_out(0))
    jac = ca.Function(
        f"jac_{NLP_NAME}",
        [w, p, out_g],
        [ca.vertcat(*blocks), ca.MX(dg_dp)],
        ["x", "p", "out_g"],
        ["jac_g_x", "jac_g_p"],
    )
    return g, jac


def _make(
    problem: ShipControlProblem,
    N: int,
    Q: np.ndarray,
    P: np.ndarray,
    r: float,
    rows: list[int],
    ipopt: dict[str, Any],
    jit: bool,
    rti: bool,
) -> ShootingNLP:
    kept = predicted_states(problem)
    nx, i_psi = len(kept), kept.index(problem.model.index("psi"))
    g, jac = _constraints(problem, N)
    compiler = None
    if jit:
        x_op = np.asarray(problem.operating_point[0], dtype=float)[kept]
        probe = [np.concatenate([np.tile(x_op, N + 1), np.full(N, 0.01)]), np.append(x_op, 0.0)]
        g, compiler = jit_compile(g, purpose="rrd-nmpc", probe=probe, companions=[jac])
    if compiler is None:  # the virtual machine: the rows in SX, differentiated by CasADi
        g = g.expand()
    # the cost, and its (Gauss-Newton) Hessian, in SX
    w, p = ca.SX.sym("w", (N + 1) * nx + N), ca.SX.sym("p", nx + 1)
    X, U = ca.reshape(w[: (N + 1) * nx], nx, N + 1), w[(N + 1) * nx :]
    ref = ca.DM(np.asarray(problem.operating_point[0], dtype=float)[rows])
    rows = [kept.index(i) for i in rows]
    cost = r * ca.sumsqr(U)
    for k in range(1, N + 1):
        e = X[rows, k] - ref
        e[2] = X[i_psi, k] - p[nx]
        cost += ca.bilin(ca.DM(P if k == N else Q), e, e)
    rate = U - X[kept.index(problem.model.index("delta")), :N].T
    hess = gauss_newton_hessian(
        w, p, cost, ca.vertcat(ca.SX.zeros((N + 1) * nx), rate), (N + 1) * nx
    )
    f = ca.Function("rrd_nmpc_cost", [w, p], [cost])
    wm, pm = ca.MX.sym("w", w.numel()), ca.MX.sym("p", p.numel())
    options = {"print_level": 0, "sb": "yes"} | _WARM_OPTIONS | _LEAN_OPTIONS | ipopt
    opts: dict[str, Any] = {  # casadi takes a mapping of option values
        "print_time": False,
        "record_time": True,
        "calc_lam_p": False,
        "hess_lag": hess,
        "ipopt": options,
    }
    nlp = {"x": wm, "p": pm, "f": f(wm, pm), "g": g(wm, pm)}
    solver = ca.nlpsol("rrd_nmpc", "ipopt", nlp, opts)
    if not rti:
        return ShootingNLP(solver, g, compiler)
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", (N + 1) * nx + N)
    full = ca.Function(  # sqpmethod takes the whole (symmetric) Hessian
        "nlp_hess_l",
        [w, p, lam_f, lam_g],
        [ca.hessian(lam_f * cost, w)[0]],
        ["x", "p", "lam_f", "lam_g"],
        ["hess_gamma_x_x"],
    )
    quiet = {"print_iter": False, "print_header": False, "print_info": False}
    sqp: dict[str, Any] = {  # casadi takes a mapping of option values
        "print_time": False,
        "record_time": True,
        "calc_lam_p": False,
        "hess_lag": full,
        "max_iter": 1,
        "max_iter_ls": 0,  # the full step
        "qpsol": "qrqp",
        "qpsol_options": quiet | {"error_on_fail": False},
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "error_on_fail": False,
    }
    return ShootingNLP(solver, g, compiler, ca.nlpsol("rrd_nmpc_rti", "sqpmethod", nlp, sqp))
