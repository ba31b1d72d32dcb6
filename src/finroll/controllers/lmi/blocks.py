"""The cost-and-decrease LMI (36) of Theorem 1 as a block matrix, for every LMI program.

Theorem 1 (:mod:`.theorem1`) poses it once for the nominal plant and the gain ``Y``; the
saturation-aware program (:mod:`.saturation_lmi`) poses it once per plant of its set and per
vertex (``Y`` and the auxiliary ``Z``) of the saturation's convex hull; the ship's program
(:mod:`.general`) poses it for ``n`` states and ``m`` inputs. :func:`cost_lmi` is the cvxpy
expression, :func:`cost_matrix` the same matrix in numpy for a given solution (the checks).

The sizes come from the data: ``A`` (n, n), ``B`` (n, m), ``W`` (n_w, n + m), ``Qx_half``
(n_q, n) and ``Ru_half`` a number (m = 1, the 1-DOF programs) or (m, m). The block rows are
``n, n, n_w, n_q, m``: 14 = 3 + 3 + 4 + 3 + 1 on the 1-DOF plant.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

__all__ = ["cost_lmi", "cost_matrix"]


def _ru_times(ru_half: float | np.ndarray, Y: cp.Expression | np.ndarray) -> cp.Expression:
    """``Ru^(1/2) Y``: a scalar times ``Y`` (the 1-DOF form, kept bit for bit), else a product."""
    if np.ndim(ru_half) == 0:
        return float(ru_half) * Y
    return np.asarray(ru_half, dtype=float) @ Y


def cost_lmi(
    A: np.ndarray,
    B: np.ndarray,
    W: np.ndarray,
    Qx_half: np.ndarray,
    ru_half: float | np.ndarray,
    eps: float,
    Q: cp.Expression,
    Y: cp.Expression,
    gamma: cp.Expression,
    xi: cp.Expression,
) -> cp.Expression:
    """The matrix of (36) (block rows ``n, n, n_w, n_q, m``) as a cvxpy expression.

    ``A, B, W, Qx_half, ru_half`` are the data in the coordinates of ``Q, Y`` (normalised in
    :func:`~.theorem1.theorem1_constraints` and :class:`~.general.GeneralLMI`); the
    inequality is ``cost_lmi(...) >> 0``. With ``n = 3``, ``m = 1``, ``n_w = 4`` and a scalar
    ``ru_half`` it is the 14x14 matrix of the 1-DOF programs, built by the same operations.
    """
    n, m = np.shape(B)
    n_w, n_q = np.shape(W)[0], np.shape(Qx_half)[0]
    a = np.sqrt(1.0 + eps)
    b = np.sqrt(1.0 + 1.0 / eps)
    AQBY = a * (A @ Q + B @ Y)
    WZ = b * (W @ cp.vstack([Q, Y]))
    QxQ = Qx_half @ Q
    RY = _ru_times(ru_half, Y)
    z = np.zeros
    g_m = cp.reshape(gamma, (1, 1), order="C") if m == 1 else gamma * np.eye(m)
    return cp.bmat(
        [
            [Q, AQBY.T, WZ.T, QxQ.T, RY.T],
            [AQBY, Q, z((n, n_w)), z((n, n_q)), z((n, m))],
            [WZ, z((n_w, n)), xi * np.eye(n_w), z((n_w, n_q)), z((n_w, m))],
            [QxQ, z((n_q, n)), z((n_q, n_w)), gamma * np.eye(n_q), z((n_q, m))],
            [RY, z((m, n)), z((m, n_w)), z((m, n_q)), g_m],
        ]
    )


def cost_matrix(
    A: np.ndarray,
    B: np.ndarray,
    W: np.ndarray,
    Qx_half: np.ndarray,
    ru_half: float | np.ndarray,
    eps: float,
    Q: np.ndarray,
    Y: np.ndarray,
    gamma: float,
    xi: float,
) -> np.ndarray:
    """The matrix of (36) in numpy for a solution ``Q, Y, gamma, xi`` (in the data's units).

    The same blocks as :func:`cost_lmi`; the 1-DOF check
    :func:`~.theorem1.lmi36_matrix` is this with ``n = 3``, ``m = 1``.
    """
    n, m = np.shape(B)
    n_w, n_q = np.shape(W)[0], np.shape(Qx_half)[0]
    Y = np.asarray(Y, dtype=float).reshape(m, n)
    ru = np.asarray(ru_half, dtype=float)
    col = np.vstack(
        [
            np.sqrt(1 + eps) * (A @ Q + B @ Y),
            np.sqrt(1 + 1 / eps) * W @ np.vstack([Q, Y]),
            Qx_half @ Q,
            ru * Y if ru.ndim == 0 else ru @ Y,
        ]
    )
    size = 2 * n + n_w + n_q + m
    M = np.zeros((size, size))
    M[:n, :n] = M[n : 2 * n, n : 2 * n] = Q
    M[n:, :n] = col
    M[:n, n:] = col.T
    w_rows = range(2 * n, 2 * n + n_w)
    M[w_rows, w_rows] = xi
    g_rows = range(2 * n + n_w, size)
    M[g_rows, g_rows] = gamma
    return M
