"""How large a remainder weight Theorem 1 can tolerate at all, for ``n`` states, ``m`` inputs.

Without its bounds (51)-(52) Theorem 1 is homogeneous in ``(Q, Y, gamma, xi)``, and ``gamma``
can be made as large as needed, so its feasibility at any state is that of

    [[Q, *, *], [sqrt(1+eps)(A Q + B Y), Q, *], [sqrt(1+1/eps) W Z, 0, xi I]] >= 0,
    Q - xi I >= 0,                                        Z = [Q; Y],

the robust decrease condition of ``x' Q^-1 x`` under ``u = Y Q^-1 x`` with the remainder
``|f~| <= |W z|``. With ``W = w W0`` and ``xi = 1`` (homogeneity), the congruence
``diag(I, I, I / w)`` turns the largest feasible ``w`` into one semidefinite programme::

    minimise s  over Q, Y, s
      [[Q, *, *], [sqrt(1+eps)(A Q + B Y), Q, *], [sqrt(1+1/eps) W0 Z, 0, s I]] >= 0,
      Q >= I,                                                  w_max = 1 / sqrt(s_min)

(:func:`largest_remainder_weight`). Any state, any input or state bound, can only lower it:
``w_max`` is a necessary condition for Theorem 1 with ``W = w W0`` to be feasible anywhere.
The solver's answer is checked in numpy by :func:`decrease_margin`, which is scale-free (the
largest eigenvalue of the decrease matrix in the coordinates where ``Q`` is the identity), so
a tolerance does not hide a mode that does not decrease (e.g. an uncontrollable one with
``(1+eps) lambda^2 > 1``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg

__all__ = ["LargestRemainder", "decrease_margin", "largest_remainder_weight"]

#: A verified solution has ``decrease_margin <= 1 + VERIFY_TOL``.
VERIFY_TOL = 1e-6


def decrease_margin(
    A: np.ndarray, B: np.ndarray, W: np.ndarray, eps: float, Q: np.ndarray, F: np.ndarray
) -> float:
    """Largest eigenvalue of ``Q^-1/2 [ (1+eps) Acl' P Acl + (1+1/eps) lambda_max(P)
    [I; F]' W' W [I; F] ] Q^-1/2`` with ``P = Q^-1``, ``Acl = A + B F`` [-].

    At most 1: ``x' P x`` decreases along every trajectory of ``x+ = Acl x + f~`` with
    ``|f~| <= |W [x; F x]|`` (Lemma 2 with ``eps``), the condition (36)-(37) state without
    their cost terms; above 1 it does not.
    """
    n = A.shape[0]
    F = np.asarray(F, dtype=float).reshape(B.shape[1], n)
    Q = 0.5 * (Q + Q.T)
    P = np.linalg.inv(Q)
    P = 0.5 * (P + P.T)
    Acl = A + B @ F
    IF = np.vstack([np.eye(n), F])
    D = (1 + eps) * Acl.T @ P @ Acl + (1 + 1 / eps) * np.max(np.linalg.eigvalsh(P)) * (
        IF.T @ W.T @ W @ IF
    )
    R = np.real(scipy.linalg.sqrtm(Q))
    return float(np.max(np.linalg.eigvalsh(0.5 * (R @ D @ R.T + (R @ D @ R.T).T))))


@dataclass(frozen=True)
class LargestRemainder:
    """The answer of :func:`largest_remainder_weight`.

    Attributes
    ----------
    status : str
        cvxpy's status (``"solver_error: ..."`` when it raised).
    w_max : float or None
        Largest multiple of ``W0`` [-] (None without a solution).
    F : ndarray (m, n) or None
        The gain of the solution.
    margin : float or None
        :func:`decrease_margin` of the solution at ``0.999 w_max W0`` (<= 1: verified).
    """

    status: str
    w_max: float | None
    F: np.ndarray | None = None
    margin: float | None = None

    @property
    def verified(self) -> bool:
        """True when the solution passed the numpy check."""
        return self.margin is not None and self.margin <= 1.0 + VERIFY_TOL


def largest_remainder_weight(
    A: np.ndarray,
    B: np.ndarray,
    W0: np.ndarray,
    eps: float,
    state_scale: np.ndarray,
    input_scale: np.ndarray,
) -> LargestRemainder:
    """The largest ``w`` with (36)-(37) feasible for ``W = w W0`` (module docstring).

    Parameters
    ----------
    A, B : ndarray, shapes (n, n), (n, m)
    W0 : ndarray, shape (n_w, n + m)
        Shape of the remainder weight.
    eps : float
        Lemma-2 parameter, > 0.
    state_scale, input_scale : ndarray, shapes (n,), (m,)
        Diagonal scales of the states and inputs (e.g. a box's half-widths): conditioning
        only, the answer does not depend on them.
    """
    n, m = B.shape
    T, Su = np.diag(state_scale), np.diag(input_scale)
    Ti = np.linalg.inv(T)
    At, Bt = Ti @ A @ T, Ti @ B @ Su
    Wt = W0 @ scipy.linalg.block_diag(T, Su)
    n_w = Wt.shape[0]
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    s = cp.Variable()
    AQ = np.sqrt(1 + eps) * (At @ Q + Bt @ Y)
    WZ = np.sqrt(1 + 1 / eps) * (Wt @ cp.vstack([Q, Y]))
    z = np.zeros
    M = cp.bmat([[Q, AQ.T, WZ.T], [AQ, Q, z((n, n_w))], [WZ, z((n_w, n)), s * np.eye(n_w)]])
    problem = cp.Problem(cp.Minimize(s), [M >> 0, Q - Ti @ Ti.T >> 0])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the status says "inaccurate" already
            problem.solve(solver="CLARABEL")
    except cp.SolverError as err:
        return LargestRemainder(f"solver_error: {err}", None)
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or s.value is None:
        return LargestRemainder(str(problem.status), None)
    if Q.value is None or Y.value is None or not s.value > 0:
        return LargestRemainder(str(problem.status), None)
    w_max = float(1.0 / np.sqrt(s.value))
    Qs = T @ Q.value @ T.T
    F = Su @ Y.value @ np.linalg.inv(Q.value) @ Ti
    margin = decrease_margin(A, B, 0.999 * w_max * W0, eps, Qs, F)
    return LargestRemainder(str(problem.status), w_max, F, margin)
