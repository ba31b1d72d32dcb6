"""One stage of the real-time iteration: the prediction map and its linearisation (``nmpc-rti``)."""

from __future__ import annotations

import casadi as ca

from finroll.controllers.base import ControlProblem

__all__ = ["prediction_map", "stage_linearization"]

# rows of the stage function's output (a column of 19 per stage)
_N_OUT = 19
_ROW_A, _ROW_B, _ROW_H, _ROW_G = 3, 12, 15, 16


def prediction_map(problem: ControlProblem) -> ca.Function:
    """RTI's prediction map ``F(x, u, d)``: the exact-lag map of ``nmpc-ipopt``.

    With it the stage function has 2.3e3 instead of 4.9e3 instructions (1.5x faster
    linearisation); first moves within 2e-6 rad of the 8-substep RK4 map's on ``paper``.
    """
    return problem.model.discrete_exact_lag(problem.Ts)


def stage_linearization(problem: ControlProblem) -> ca.Function:
    """One stage's linearisation as a ``ca.Function``.

    Parameters
    ----------
    problem : ControlProblem
        Gives the prediction map ``F`` (:func:`prediction_map`) and the effective angle
        ``alpha_e``.

    Returns
    -------
    casadi.Function
        Input: ``[x_k (3), u_k, d_k, x_{k+1} (3)]`` (the linearisation point; ``d_k`` the wave
        moment [N m]). Output, a dense column of 19: ``c_k = F - A_k x_k - B_k u_k`` (3),
        ``A_k`` column-major (9), ``B_k`` (3), ``h = G x_{k+1} - alpha_e(x_{k+1})`` [rad] (1)
        and ``G = d alpha_e / d x`` at ``x_{k+1}`` (3).

    Notes
    -----
    ``[A_k B_k]`` comes from one reverse-mode Jacobian of ``F`` (3 outputs, 4 inputs: 3
    adjoint sweeps). On the paper's model the stage takes 2.3e3 instructions against 3.4e3
    with the forward mode ``ca.jacobian`` chooses by default; the values agree to rounding.
    """
    v = ca.SX.sym("v", 8)
    x, u, d, xn = v[0:3], v[3], v[4], v[5:8]
    Fx = prediction_map(problem)(x, u, d)
    # one reverse-mode pass for [A B]: fewer instructions than forward mode or two Jacobians
    J = ca.jacobian(Fx, v[0:4], {"allow_forward": False})
    A, B = J[:, 0:3], J[:, 3]
    alpha_e = problem.model.effective_angle(xn[1], xn[2])
    G = ca.jacobian(alpha_e, xn)
    out = ca.vertcat(Fx - A @ x - B @ u, ca.vec(A), B, G @ xn - alpha_e, G.T)
    # dense: structural zeros (e.g. dalpha_m+/dphi) would drop out of the nonzero buffer
    return ca.Function("rti_stage", [v], [ca.densify(out)])
