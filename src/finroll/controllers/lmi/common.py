"""What the LMI robust MPCs (``rmpc-lmi``, ``rmpc-offline``) share: options, W, data, LQR.

Both pose Theorem 1 (:mod:`.theorem1`) on the same :class:`~.theorem1.LMIData`: the problem's
discrete linearisation, the remainder weight ``W`` (:func:`resolve_W`), the design parameter
``eps``, the weights (:mod:`..weights`, divided by their largest state weight) and the bounds.
Both fall back to the saturated discrete LQR of the same weights (:func:`lqr_gain`).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import control
import numpy as np

from finroll import validate
from finroll.controllers import options as opt
from finroll.controllers.base import ControlProblem
from finroll.controllers.lmi.theorem1 import LMIData
from finroll.controllers.options import options_class
from finroll.controllers.weights import WeightOptions, resolve_weights
from finroll.errors import ParameterError
from finroll.plant.lipschitz import Region, lipschitz_bound
from finroll.validate import NON_NEGATIVE, POSITIVE

__all__ = [
    "PAPER_W",
    "LMIOptions",
    "check_W",
    "eps_upper_bound",
    "lmi_data",
    "lqr_gain",
    "resolve_W",
    "spectral_radius",
]

#: The paper's printed W = diag(0.001, ...) extended to the 4x4 it must be (erratum E8,
#: docs/paper.md).
PAPER_W = 0.001 * np.eye(4)
PAPER_W.flags.writeable = False
_W_ALLOWED = "'paper', 'lipschitz', a number >= 0 or a 4x4 array"


def check_W(name: str, W: Any) -> str | float | np.ndarray:
    """The ``W`` option in canonical form: ``"paper"``, ``"lipschitz"``, a float or a 4x4."""
    if isinstance(W, str):
        return validate.choice(name, W, ("paper", "lipschitz"))
    if np.ndim(W) == 0:
        return validate.real(name, W, NON_NEGATIVE)
    try:
        arr = np.array(W, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, W, _W_ALLOWED) from None
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise ParameterError(name, arr.tolist(), "a finite 4x4 array (it weighs z = [x; u])")
    arr.flags.writeable = False
    return arr


def resolve_W(problem: ControlProblem | None, W: Any, region: Region | None = None) -> np.ndarray:
    """The 4x4 remainder weight from the ``W`` option.

    Parameters
    ----------
    problem : ControlProblem
        Needed for ``"lipschitz"`` only.
    W : {"paper", "lipschitz"}, float or array_like (4, 4)
        ``"paper"``: :data:`PAPER_W`. ``"lipschitz"``: the diagonal bound of
        :func:`~finroll.plant.lipschitz.lipschitz_bound` on ``region`` at ``problem.Ts``.
        A number ``w >= 0``: ``w I4``. An array: used as given (4x4; the paper's 3x3 is
        rejected because W multiplies ``z = [x; u]``).
    region : Region, optional
        Region of the Lipschitz bound (its defaults: 20 deg, 10 deg/s, 20 deg, 20 deg).
    """
    W = check_W("W", W)
    if isinstance(W, str):
        if W == "paper":
            return PAPER_W.copy()
        if problem is None:
            raise ParameterError("W", W, "a number or a 4x4 array without a problem")
        return lipschitz_bound(problem.model, region, Ts=problem.Ts).W
    if isinstance(W, float):
        return W * np.eye(4)
    return W.copy()


def _region(name: str, value: Any) -> Region | None:
    if value is not None and not isinstance(value, Region):
        raise ParameterError(name, value, "a finroll.plant.lipschitz.Region or None")
    return value


def _solver(name: str, value: Any) -> str:
    return validate.choice(name, value.upper() if isinstance(value, str) else value, _SOLVERS)


def _solver_options(name: str, value: Any) -> Mapping[str, Any] | None:
    if value is not None and not isinstance(value, Mapping):
        raise ParameterError(name, value, "a dict of solver settings or None")
    return None if value is None else MappingProxyType(dict(value))


_SOLVERS = ("CLARABEL", "SCS")


@options_class
class LMIOptions(WeightOptions):
    """The options of Theorem 1's design problem, shared by both robust MPCs."""

    eps: float = opt.real(
        0.01,
        "Lemma-2 parameter; the paper's. A solution needs (1+eps) rho(A+BF)^2 < 1 of its "
        "gain F (reported in each step's info); too large an eps is infeasible.",
        within=POSITIVE,
    )
    u_max: float | None = opt.real(
        None, "Input bound of (51); None: alpha_sat.", unit="rad", within=POSITIVE, optional=True
    )
    W: Any = opt.option(
        "paper",
        "Remainder weight: 'paper' is 0.001 I4, the paper's design value (which the model "
        "does not back); 'lipschitz' the Lipschitz bound on region; w is w I4.",
        allowed=_W_ALLOWED,
        check=check_W,
    )
    region: Region | None = opt.option(
        None,
        "Region of the 'lipschitz' bound; None: its defaults (20 deg, 10 deg/s, 20 deg).",
        allowed="a Region or None",
        check=_region,
    )
    solver: str = opt.option(
        "CLARABEL", "The conic solver.", allowed=validate.choice_text(_SOLVERS), check=_solver
    )
    solver_options: Mapping[str, Any] | None = opt.option(
        None,
        "Solver settings, passed on every solve.",
        allowed="a dict or None",
        check=_solver_options,
    )
    backend: str = opt.choice(
        "direct",
        "'direct': Clarabel on cvxpy's canonical data, updated in place; 'cvxpy': "
        "problem.solve every step.",
        ("direct", "cvxpy"),
    )


def eps_upper_bound(
    A: np.ndarray, B: np.ndarray | None = None, F: np.ndarray | None = None
) -> float:
    """Largest ``eps`` a gain ``F`` admits, ``1/rho(A + B F)^2 - 1`` (inf when rho = 0).

    A solution of (36) makes ``(1+eps) (A+BF)' P (A+BF) < P``, hence
    ``(1+eps) rho(A+BF)^2 < 1``: the limit on ``eps`` is the *closed loop's*. Since ``F`` is a
    decision variable there is no a-priori bound: the open loop's ``1/rho(A)^2 - 1`` (``B``,
    ``F`` omitted; 0.0636 on ``paper-printed`` at 0.5 s) is not one (``eps = 0.07`` is
    feasible there at 1 deg with ``rho(A+BF) = 0.951``). An ``eps`` too large for every
    admissible gain comes back as an infeasible program.
    """
    rho = spectral_radius(A, B, F)
    return np.inf if rho == 0 else 1.0 / rho**2 - 1.0


def spectral_radius(
    A: np.ndarray, B: np.ndarray | None = None, F: np.ndarray | None = None
) -> float:
    """``rho(A + B F)``, the closed loop's spectral radius (the open loop's without ``F``)."""
    M = A if B is None or F is None else A + np.reshape(B, (3, 1)) @ np.reshape(F, (1, 3))
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def lmi_data(problem: ControlProblem, options: LMIOptions) -> LMIData:
    """:class:`LMIData` from a problem and the options of either robust MPC."""
    lim, o = problem.limits, options
    w = resolve_weights(problem, o.weights, o.rho, normalise=True)
    return LMIData(
        A=problem.linear.A,
        B=problem.linear.B,
        W=resolve_W(problem, o.W, o.region),
        eps=o.eps,
        Qx=w.Q,
        Ru=w.R,
        u_max=lim.alpha_sat if o.u_max is None else o.u_max,
        c=problem.c_alpha_e,
        alpha_sat=lim.alpha_sat,
        alpha_stall=lim.alpha_stall,
    )


def lqr_gain(data: LMIData) -> np.ndarray:
    """Discrete LQR gain ``K`` (``u = -K x``) of ``(A, B, Qx, Ru)``, shape (1, 3)."""
    K, _, _ = control.dlqr(data.A, data.B, data.Qx, np.array([[data.Ru]]))
    return np.asarray(K, dtype=float).reshape(1, 3)
