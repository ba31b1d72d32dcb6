"""The LMIs of Theorem 1 (robust MPC of Malekizade et al. 2016), built once in cvxpy.

For the measured state ``x`` the controller solves (notes section 3)::

    minimise gamma over gamma, xi, Q = Q' (3x3), Y (1x3)
      [[1, x'], [x, Q]] >= 0                                               (35)
      [[Q, *, *, *, *],
       [sqrt(1+eps)(A Q + B Y), Q, *, *, *],
       [sqrt(1+1/eps) W Z, 0, xi I4, *, *],          Z = [Q; Y]  (4x3)
       [Qx^(1/2) Q, 0, 0, gamma I3, *],
       [Ru^(1/2) Y, 0, 0, 0, gamma]] >= 0                                  (36), 14x14
      Q - xi I >= 0                                                        (37)
      [[u_max^2, Y], [Y', Q]] >= 0                                         (51)
      c' Q c <= alpha_stall^2 (alpha_e = c' x),   Q_33 <= alpha_sat^2       (52, erratum E10)

and applies ``u = F x`` with ``F = Y Q^-1``. (The paper's proof writes ``xi = gamma mu``; it is
``xi = gamma / mu`` with ``P = gamma Q^-1 <= mu I``, which is what (36)-(37) state.)

Numerical conditioning
----------------------
Without the bounds (51)-(52) the problem is homogeneous of degree two in ``x``: the solution at
``s x`` is ``s^2`` times the one at ``x``. Near the origin gamma and Q are then tiny (3e-5 at
0.1 deg) and the solver's absolute tolerances dominate (posed in SI, the unconstrained gain
misses the LQR by 29 % at 0.01 deg on ``paper-printed``). The program is therefore posed in
normalised variables, an exact congruence of every LMI (the feasible set is unchanged)::

    Q = r^2 T Qh T',  Y = r^2 s_u Yh T',  gamma = r^2 gh,  xi = r^2 xih,   r = |T^-1 x|

with a fixed state congruence ``T`` (default :func:`riccati_scale`) and input scale ``s_u``
(default 1: the B entries of 1e-4 scale only the column of Y, and input scales from 0.01 to
10 changed neither accuracy nor iterations systematically; what matters is the shape of Q,
which T makes round). Only the right-hand sides of
(35), (51), (52) depend on ``x`` (through ``x / r`` and ``1 / r^2``): they are cvxpy
parameters, so the problem is DPP and cvxpy canonicalises it once. The solver around these
constraints is :class:`finroll.controllers.lmi.solver.Theorem1`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cvxpy as cp
import numpy as np
import scipy.linalg

from finroll import validate
from finroll.controllers.lmi.blocks import cost_lmi, cost_matrix
from finroll.errors import ParameterError
from finroll.validate import POSITIVE

__all__ = [
    "ELLIPSOID_OK_TOL",
    "ELLIPSOID_USE_TOL",
    "OK_TOL",
    "USE_TOL",
    "LMICheck",
    "LMIData",
    "Theorem1Variables",
    "check_theorem1",
    "lmi36_matrix",
    "riccati_scale",
    "theorem1_constraints",
]

#: Check tolerances (:class:`LMICheck`): relative eigenvalue margins of the matrix
#: inequalities, and ``x' Q^-1 x - 1`` (which amplifies a (35) margin by the condition of Q).
#: Within the OK ones a solution is as good as the solver's tolerances; within the USE ones it
#: is usable but reported INACCURATE; beyond them it is rejected.
OK_TOL, ELLIPSOID_OK_TOL = 1e-7, 1e-6
USE_TOL, ELLIPSOID_USE_TOL = 1e-5, 1e-4


def riccati_scale(data: LMIData) -> np.ndarray:
    """``T = (P^-1)^(1/2)``, scaled to ``det T = 1``, from the Riccati solution ``P``.

    ``P`` solves the discrete Riccati equation of ``(sqrt(1+eps) A, sqrt(1+eps) B, Qx, Ru)``:
    the unconstrained, ``W = 0`` optimum has ``Q = gamma P^-1``, so in ``T`` coordinates the
    ellipsoid is a ball and the interior-point iterations see a well-conditioned ``Qh``. The
    unit determinant keeps ``Qh`` and the ``xi``, ``gamma`` blocks of the same size. Measured
    on the paper's data against ``T = I``: 13 Clarabel iterations instead of 16, the
    unconstrained gain equal to the LQR to 2.4e-3 instead of 5.4e-2 on ``paper-consistent``
    (1.3e-4 instead of 3.3e-4 on ``paper-printed``; the fin-angle entry of F is weakly
    determined by gamma), and infeasibility still
    certified (scaling ``T`` to a largest entry of 1 instead made Clarabel stop with
    numerical errors on infeasible states). Identity when the Riccati equation has no
    stabilising solution.
    """
    a = np.sqrt(1.0 + data.eps)
    try:
        P = scipy.linalg.solve_discrete_are(a * data.A, a * data.B, data.Qx, np.array([[data.Ru]]))
        evals, evecs = np.linalg.eigh(np.linalg.inv(0.5 * (P + P.T)))
    except (np.linalg.LinAlgError, ValueError):
        return np.eye(3)
    if not np.all(np.isfinite(evals)) or np.min(evals) <= 0:
        return np.eye(3)
    evals = evals / np.prod(evals) ** (1.0 / 3.0)  # det T = prod(sqrt(evals)) = 1
    return evecs @ np.diag(np.sqrt(evals)) @ evecs.T


@dataclass(frozen=True)
class LMIData:
    """Everything Theorem 1 needs, SI units, validated.

    Attributes
    ----------
    A : ndarray, shape (3, 3)
        Discrete state matrix at ``Ts`` [-].
    B : ndarray, shape (3, 1)
        Discrete input matrix [state unit / rad].
    W : ndarray, shape (4, 4)
        Remainder bound ``|f~|^2 <= z' W' W z``, ``z = [x; u]``.
    eps : float
        Design parameter of Lemma 2, > 0 (a solution needs ``(1+eps) rho(A+BF)^2 < 1``,
        :func:`~finroll.controllers.lmi.common.eps_upper_bound`).
    Qx : ndarray, shape (3, 3)
        State weight (symmetric, positive semidefinite).
    Ru : float
        Input weight [1/rad^2], > 0.
    u_max : float
        Input bound of (51) [rad].
    c : ndarray, shape (3,)
        Row with ``alpha_e = c x`` [rad per state unit].
    alpha_sat : float
        Bound on ``alpha_m = x_3`` [rad].
    alpha_stall : float
        Bound on ``alpha_e`` [rad].
    state_scale : ndarray, shape (3,) or (3, 3), optional
        ``T`` of the normalisation (a diagonal given as its (3,) entries, or an invertible
        matrix; state units); conditioning only, the feasible set does not depend on it.
        Default (None): :func:`riccati_scale`.
    input_scale : float
        ``s_u`` of the normalisation [rad]; conditioning only.
    """

    A: np.ndarray
    B: np.ndarray
    W: np.ndarray
    eps: float
    Qx: np.ndarray
    Ru: float
    u_max: float
    c: np.ndarray
    alpha_sat: float
    alpha_stall: float
    state_scale: np.ndarray | None = None
    input_scale: float = 1.0

    def __post_init__(self) -> None:
        def arr(name: str, shape: tuple[int, ...]) -> np.ndarray:
            value = np.array(getattr(self, name), dtype=float).reshape(shape)
            if not np.all(np.isfinite(value)):
                raise ParameterError(name, getattr(self, name), f"finite, shape {shape}")
            object.__setattr__(self, name, value)
            return value

        arr("A", (3, 3))
        arr("B", (3, 1))
        arr("W", (4, 4))
        arr("c", (3,))
        Qx = arr("Qx", (3, 3))
        if not np.allclose(Qx, Qx.T) or np.min(np.linalg.eigvalsh(Qx)) < 0:
            raise ParameterError("Qx", Qx.tolist(), "symmetric positive semidefinite")
        for name in ("Ru", "u_max", "alpha_sat", "alpha_stall", "input_scale"):
            object.__setattr__(self, name, validate.real(name, getattr(self, name), POSITIVE))
        object.__setattr__(self, "eps", validate.real("eps", self.eps, POSITIVE))
        if self.state_scale is None:
            object.__setattr__(self, "state_scale", riccati_scale(self))
        scale = np.array(self.state_scale, dtype=float)
        scale = np.diag(scale) if scale.shape == (3,) else scale
        if (
            scale.shape != (3, 3)
            or not np.all(np.isfinite(scale))
            or (np.linalg.cond(scale) > 1e12)
        ):
            raise ParameterError(
                "state_scale",
                np.asarray(self.state_scale).tolist(),
                "positive (3,) or an invertible (3, 3) matrix",
            )
        object.__setattr__(self, "state_scale", scale)

    @cached_property
    def Qx_half(self) -> np.ndarray:
        """Symmetric square root of ``Qx``."""
        evals, evecs = np.linalg.eigh(self.Qx)
        return evecs @ np.diag(np.sqrt(np.clip(evals, 0.0, None))) @ evecs.T


@dataclass(frozen=True)
class Theorem1Variables:
    """The normalised decision variables (see the module docstring)."""

    Q: cp.Variable
    Y: cp.Variable
    gamma: cp.Variable
    xi: cp.Variable


def theorem1_constraints(
    data: LMIData,
    x_hat: cp.Expression | np.ndarray,
    inv_r2: cp.Expression | float,
    Q_outer: cp.Expression | np.ndarray | None = None,
) -> tuple[list[cp.Constraint], Theorem1Variables]:
    """The constraint set (35), (36), (37), (51), (52) in normalised variables.

    Parameters
    ----------
    data : LMIData
    x_hat : cvxpy expression or ndarray, shape (3,)
        ``T^-1 x / r`` (unit norm) [-].
    inv_r2 : cvxpy expression or float
        ``1 / r^2`` with ``r = |T^-1 x|`` [-].
    Q_outer : cvxpy expression or ndarray, shape (3, 3), optional
        Nesting bound ``Q <= Q_outer`` in normalised form ``T^-1 Q_outer T^-T / r^2``
        (Wan & Kothare's ellipsoid inside the previous one).

    Returns
    -------
    constraints : list of cvxpy constraints
    variables : Theorem1Variables
        Normalised ``Qh, Yh, gh, xih``: ``Q = r^2 T Qh T'``, ``Y = r^2 s_u Yh T'``,
        ``gamma = r^2 gh``, ``xi = r^2 xih``.
    """
    d = data
    T, su = d.state_scale, d.input_scale
    assert T is not None  # LMIData.__post_init__ sets it
    T_inv = np.linalg.inv(T)
    At = T_inv @ d.A @ T
    Bt = T_inv @ d.B * su
    Wt = d.W @ scipy.linalg.block_diag(T, np.atleast_2d(su))
    Qx_half = d.Qx_half @ T
    ru_half = np.sqrt(d.Ru) * su
    ct = T.T @ d.c
    t3 = T[2]  # alpha_m = t3 x_hat

    Q = cp.Variable((3, 3), symmetric=True, name="Q_hat")
    Y = cp.Variable((1, 3), name="Y_hat")
    gamma = cp.Variable(name="gamma_hat")
    xi = cp.Variable(name="xi_hat")

    lmi36 = cost_lmi(At, Bt, Wt, Qx_half, ru_half, d.eps, Q, Y, gamma, xi)
    xcol = cp.reshape(x_hat, (3, 1), order="C")
    lmi35 = cp.bmat([[np.ones((1, 1)), xcol.T], [xcol, Q]])
    ub = cp.reshape((d.u_max / su) ** 2 * inv_r2, (1, 1), order="C")
    lmi51 = cp.bmat([[ub, Y], [Y.T, Q]])
    constraints = [
        lmi35 >> 0,
        lmi36 >> 0,
        Q - xi * (T_inv @ T_inv.T) >> 0,  # (37) after the congruence with T^-1
        lmi51 >> 0,
        ct @ Q @ ct <= d.alpha_stall**2 * inv_r2,
        t3 @ Q @ t3 <= d.alpha_sat**2 * inv_r2,
    ]
    if Q_outer is not None:
        constraints.append(Q_outer - Q >> 0)
    return constraints, Theorem1Variables(Q, Y, gamma, xi)


@dataclass(frozen=True)
class LMICheck:
    """Numerical check of a Theorem-1 solution (numpy, original units).

    Attributes
    ----------
    margins : dict of str to float
        For each matrix inequality ``M >= 0``: ``lambda_min(M) / max(|M|_2, tiny)``; for each
        scalar bound ``v <= b``: ``(b - v) / b``. Keys ``"35"``, ``"36"``, ``"37"``, ``"51"``,
        ``"stall"``, ``"sat"`` and ``"nest"`` when an outer ellipsoid is given.
    ellipsoid : float
        ``x' Q^-1 x`` [-] (<= 1 for (35)).
    """

    margins: dict[str, float]
    ellipsoid: float

    @property
    def worst(self) -> float:
        """Smallest margin."""
        return min(self.margins.values())

    def ok(self, tol: float = OK_TOL, ellipsoid_tol: float = ELLIPSOID_OK_TOL) -> bool:
        """All margins >= -tol and ``x' Q^-1 x <= 1 + ellipsoid_tol``."""
        return self.worst >= -tol and self.ellipsoid <= 1.0 + ellipsoid_tol

    def grade(self) -> str:
        """``"ok"`` (:meth:`ok`), ``"inaccurate"`` (ok with the ``USE`` tolerances) or
        ``"unusable"``."""
        if self.ok():
            return "ok"
        return "inaccurate" if self.ok(USE_TOL, ELLIPSOID_USE_TOL) else "unusable"


def _rel_min_eig(M: np.ndarray) -> float:
    M = 0.5 * (M + M.T)
    eig = np.linalg.eigvalsh(M)
    return float(eig[0] / max(np.max(np.abs(eig)), 1e-300))


def lmi36_matrix(
    data: LMIData, Q: np.ndarray, Y: np.ndarray, gamma: float, xi: float
) -> np.ndarray:
    """The 14x14 matrix of (36) in SI, built in numpy (block rows 3, 3, 4, 3, 1):
    :func:`~.blocks.cost_matrix` on the data."""
    d = data
    Y = np.asarray(Y).reshape(1, 3)
    return cost_matrix(d.A, d.B, d.W, d.Qx_half, np.sqrt(d.Ru), d.eps, Q, Y, gamma, xi)


def _bordered(corner: float, row: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``[[corner, row], [row', Q]]`` (4x4)."""
    M = np.empty((4, 4))
    M[0, 0], M[0, 1:], M[1:, 0], M[1:, 1:] = corner, row, row, Q
    return M


def check_theorem1(
    data: LMIData,
    x: np.ndarray,
    Q: np.ndarray,
    Y: np.ndarray,
    gamma: float,
    xi: float,
    Q_outer: np.ndarray | None = None,
) -> LMICheck:
    """Rebuild every constraint of Theorem 1 in numpy and measure its margin.

    Parameters
    ----------
    data : LMIData
    x : ndarray, shape (3,)
        State the problem was solved at (SI).
    Q, Y, gamma, xi
        The solution in SI (:class:`~.solver.LMISolution` fields).
    Q_outer : ndarray, shape (3, 3), optional
        Outer ellipsoid of a nested solve.

    Returns
    -------
    LMICheck
    """
    d = data
    x = np.asarray(x, dtype=float).reshape(3)
    Y = np.asarray(Y).reshape(1, 3)
    margins = {
        "35": _rel_min_eig(_bordered(1.0, x, Q)),
        "36": _rel_min_eig(lmi36_matrix(d, Q, Y, gamma, xi)),
        "37": _rel_min_eig(Q - xi * np.eye(3)),
        "51": _rel_min_eig(_bordered(d.u_max**2, Y.ravel(), Q)),
        "stall": (d.alpha_stall**2 - d.c @ Q @ d.c) / d.alpha_stall**2,
        "sat": (d.alpha_sat**2 - Q[2, 2]) / d.alpha_sat**2,
    }
    if Q_outer is not None:
        margins["nest"] = _rel_min_eig(Q_outer - Q)
    ellipsoid = float(x @ np.linalg.solve(Q, x))
    return LMICheck({k: float(v) for k, v in margins.items()}, ellipsoid)
