"""The cost-and-decrease LMI (36) of Theorem 1 as a cvxpy block matrix, for every LMI program.

Theorem 1 (:mod:`.theorem1`) poses it once for the nominal plant and the gain ``Y``; the
saturation-aware program (:mod:`.saturation_lmi`) poses it once per plant of its set and per
vertex (``Y`` and the auxiliary ``Z``) of the saturation's convex hull.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

__all__ = ["cost_lmi"]


def cost_lmi(
    A: np.ndarray,
    B: np.ndarray,
    W: np.ndarray,
    Qx_half: np.ndarray,
    ru_half: float,
    eps: float,
    Q: cp.Expression,
    Y: cp.Expression,
    gamma: cp.Expression,
    xi: cp.Expression,
) -> cp.Expression:
    """The 14x14 matrix of (36) (block rows 3, 3, 4, 3, 1) as a cvxpy expression.

    ``A, B, W, Qx_half, ru_half`` are the data in the coordinates of ``Q, Y`` (normalised in
    :func:`~.theorem1.theorem1_constraints`); the inequality is ``cost_lmi(...) >> 0``.
    """
    a = np.sqrt(1.0 + eps)
    b = np.sqrt(1.0 + 1.0 / eps)
    AQBY = a * (A @ Q + B @ Y)
    WZ = b * (W @ cp.vstack([Q, Y]))
    QxQ = Qx_half @ Q
    RY = ru_half * Y
    z = np.zeros
    g1 = cp.reshape(gamma, (1, 1), order="C")
    return cp.bmat(
        [
            [Q, AQBY.T, WZ.T, QxQ.T, RY.T],
            [AQBY, Q, z((3, 4)), z((3, 3)), z((3, 1))],
            [WZ, z((4, 3)), xi * np.eye(4), z((4, 3)), z((4, 1))],
            [QxQ, z((3, 3)), z((3, 4)), gamma * np.eye(3), z((3, 1))],
            [RY, z((1, 3)), z((1, 4)), z((1, 3)), g1],
        ]
    )
