"""Pieces shared by the model predictive controllers (``mpc-qp``, ``nmpc-ipopt``, ``nmpc-rti``).

All three optimise the same problem over ``N`` samples from the measured state ``x_0``::

    min  sum_{k<N} x_k' Q x_k + R u_k^2  +  x_N' P x_N  +  sum_{k=1..N} (w1 s_k + w2 s_k^2)
    s.t. x_{k+1} = F(x_k, u_k, d_k)                  (linear: A x_k + B u_k + E d_k)
         |u_k| <= alpha_sat,  |u_k - u_{k-1}| <= slew Ts,  u_{-1} = the last applied command
         |alpha_m,k| <= alpha_sat                       (k = 1..N, a hard state bound)
         |alpha_e(x_k)| <= alpha_stall + s_k,  s_k >= 0   (k = 1..N, soft: exact L1 penalty)

``P`` solves the discrete algebraic Riccati equation of the linearisation at the origin, so
without active constraints the first move is the LQR move ``-K x_0`` for every ``N``. The
slack makes every problem feasible; with ``w1`` larger than the stall constraint's multiplier
the penalty is exact (the slack is zero whenever the hard problem is feasible), and the small
quadratic ``w2`` only regularises the solver. ``d_k`` is the wave moment preview [N m] when the
controller was asked for it and the problem offers it, else zero.

Variables are stacked stage-wise, ``z = [x_0, ..., x_N, u_0, ..., u_{N-1}, s_1, ..., s_N]``,
so a warm start is a gather with :func:`shift_index`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import solve_discrete_are

from finroll.controllers.base import ControlProblem, Limits, Status, check_options
from finroll.errors import ParameterError

__all__ = [
    "COMMON_DEFAULTS",
    "DEFAULT_N",
    "DEFAULT_Q",
    "DEFAULT_R",
    "OSQP_DEFAULTS",
    "MPCSettings",
    "Plan",
    "clip_command",
    "osqp_settings",
    "osqp_status",
    "parse_options",
    "preview_moment",
    "shift_index",
    "terminal_cost",
]

#: The paper's state weight on ``[phi, p, alpha_m]`` [1/rad^2, s^2/rad^2, 1/rad^2].
DEFAULT_Q = np.diag([1.0, 0.1, 0.1])
#: The paper's input weight on ``alpha_c`` [1/rad^2].
DEFAULT_R = 0.01
#: Default horizon [samples]: 10 s at Ts = 0.5 s.
DEFAULT_N = 20

#: Options every MPC accepts, with their defaults.
COMMON_DEFAULTS: dict[str, Any] = {
    "N": DEFAULT_N,
    "Q": DEFAULT_Q,
    "R": DEFAULT_R,
    "preview": False,
    "warm_start": True,
    "slack_weight": 10.0,
    "slack_quadratic": 1.0,
}


@dataclass(frozen=True)
class MPCSettings:
    """Validated common MPC options.

    Attributes
    ----------
    N : int
        Horizon [samples], >= 1.
    Q : ndarray, shape (3, 3)
        State weight, symmetric positive semidefinite.
    R : float
        Input weight [1/rad^2], > 0.
    preview : bool
        Use ``problem.preview`` as the wave moment over the horizon.
    warm_start : bool
        Start each solve from the shifted previous primal and dual solution.
    slack_weight : float
        L1 (exact) penalty weight on the stall slack [1/rad], > 0.
    slack_quadratic : float
        Quadratic regularisation of the stall slack [1/rad^2], >= 0.
    P : ndarray, shape (3, 3)
        Terminal weight from the discrete Riccati equation.
    K : ndarray, shape (3,)
        The matching LQR gain, ``u = -K x`` [rad per state unit].
    extra : dict
        The controller-specific options (defaults filled in).
    """

    N: int
    Q: np.ndarray
    R: float
    preview: bool
    warm_start: bool
    slack_weight: float
    slack_quadratic: float
    P: np.ndarray
    K: np.ndarray
    extra: dict[str, Any]


def parse_options(
    controller: str,
    problem: ControlProblem,
    options: dict[str, Any],
    extra_defaults: dict[str, Any],
) -> MPCSettings:
    """Check and validate MPC options; compute the terminal cost.

    Parameters
    ----------
    controller : str
        Registry name, used in error messages.
    problem : ControlProblem
        The problem (its discrete linearisation gives the terminal cost).
    options : dict
        User options; unknown names raise ``UnknownNameError``.
    extra_defaults : dict
        The controller's own options and their defaults (solver tolerances etc.).

    Returns
    -------
    MPCSettings
    """
    check_options(controller, options, [*COMMON_DEFAULTS, *extra_defaults])
    opts = {**COMMON_DEFAULTS, **extra_defaults, **options}
    N = opts["N"]
    if isinstance(N, bool) or not isinstance(N, int | np.integer) or N < 1:
        raise ParameterError("N", N, "an integer >= 1", "samples")
    Q = _weight_matrix(opts["Q"])
    R = _positive("R", opts["R"], "1/rad^2")
    w1 = _positive("slack_weight", opts["slack_weight"], "1/rad")
    w2 = _positive("slack_quadratic", opts["slack_quadratic"], "1/rad^2", allow_zero=True)
    for flag in ("preview", "warm_start"):
        if not isinstance(opts[flag], bool | np.bool_):
            raise ParameterError(flag, opts[flag], "True or False")
    lin = problem.linear
    P, K = terminal_cost(lin.A, lin.B, Q, R)
    extra = {key: opts[key] for key in extra_defaults}
    return MPCSettings(
        int(N), Q, R, bool(opts["preview"]), bool(opts["warm_start"]), w1, w2, P, K, extra
    )


def _positive(name: str, value: Any, unit: str, allow_zero: bool = False) -> float:
    try:
        v = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number > 0", unit) from None
    ok = math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        raise ParameterError(name, value, f"a finite number {'>=' if allow_zero else '>'} 0", unit)
    return v


def _weight_matrix(value: Any) -> np.ndarray:
    allowed = "a symmetric positive semidefinite 3x3 matrix or 3 diagonal entries >= 0"
    try:
        Q = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("Q", value, allowed) from None
    if Q.shape == (3,):
        Q = np.diag(Q)
    if Q.shape != (3, 3) or not np.all(np.isfinite(Q)) or not np.allclose(Q, Q.T):
        raise ParameterError("Q", value, allowed)
    if np.linalg.eigvalsh(Q).min() < -1e-12 * max(1.0, np.abs(Q).max()):
        raise ParameterError("Q", value, allowed)
    return 0.5 * (Q + Q.T)


def terminal_cost(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: float
) -> tuple[np.ndarray, np.ndarray]:
    """Terminal weight and LQR gain from the discrete algebraic Riccati equation.

    Parameters
    ----------
    A : ndarray, shape (3, 3)
        Discrete state matrix [-].
    B : ndarray, shape (3, 1)
        Discrete input matrix [state unit per rad].
    Q : ndarray, shape (3, 3)
        State weight.
    R : float
        Input weight [1/rad^2].

    Returns
    -------
    P : ndarray, shape (3, 3)
        ``P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q``.
    K : ndarray, shape (3,)
        ``K = (R + B'PB)^-1 B'PA``; the LQR law is ``u = -K x``.
    """
    Rm = np.array([[R]])
    P = solve_discrete_are(A, B, Q, Rm)
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(Rm + B.T @ P @ B, B.T @ P @ A).ravel()
    return P, K


def preview_moment(problem: ControlProblem, t: float, N: int, enabled: bool) -> np.ndarray:
    """Wave moment assumed over the horizon [N m], shape (N,).

    ``problem.preview(t, N)`` when ``enabled`` and the problem offers a preview, else zeros.
    """
    if not enabled or problem.preview is None:
        return np.zeros(N)
    d = np.asarray(problem.preview(t, N), dtype=float).reshape(-1)
    if d.shape != (N,) or not np.all(np.isfinite(d)):
        raise ValueError(f"problem.preview(t, {N}) must return {N} finite values, got {d.shape}")
    return d


def clip_command(u: float, u_prev: float, limits: Limits, Ts: float) -> float:
    """Clip a command to the magnitude limit and to the rate limit from ``u_prev`` [rad]."""
    du = limits.command_step(Ts)
    lo = max(-limits.alpha_sat, u_prev - du)
    hi = min(limits.alpha_sat, u_prev + du)
    if lo > hi:  # u_prev outside the magnitude limit: move towards it as fast as allowed
        return float(np.clip(u_prev, -limits.alpha_sat, limits.alpha_sat))
    return float(min(max(u, lo), hi))


class Plan:
    """The last successful input plan, for the failure fallback.

    On a failed solve the controller applies the next input of the last successful plan
    (shifted once per failed step), clipped to the magnitude and rate limits; with no plan left
    (or none yet) it applies 0, clipped the same way.
    """

    def __init__(self) -> None:
        self.inputs = np.zeros(0)
        self.age = 0

    def clear(self) -> None:
        """Forget the plan (on reset)."""
        self.inputs = np.zeros(0)
        self.age = 0

    def store(self, inputs: np.ndarray) -> None:
        """Remember a successful plan ``u_0, ..., u_{N-1}`` [rad]."""
        self.inputs = np.array(inputs, dtype=float, copy=True)
        self.age = 0

    def fallback(self, u_prev: float, limits: Limits, Ts: float) -> float:
        """The fallback command [rad] for a failed step."""
        self.age += 1
        u = self.inputs[self.age] if self.age < self.inputs.size else 0.0
        return clip_command(float(u), u_prev, limits, Ts)


def shift_index(blocks: list[tuple[int, int]]) -> np.ndarray:
    """Gather index that shifts stage-wise stacked blocks by one stage.

    Parameters
    ----------
    blocks : list of (n_stages, dim)
        Consecutive blocks; block ``b`` holds ``n_stages`` stages of ``dim`` entries each.

    Returns
    -------
    ndarray of int
        ``v[idx]`` moves stage ``k + 1`` of every block to stage ``k`` and repeats the last
        stage.
    """
    parts = []
    offset = 0
    for n_stages, dim in blocks:
        stages = np.minimum(np.arange(n_stages) + 1, n_stages - 1)
        parts.append(offset + (stages[:, None] * dim + np.arange(dim)[None, :]).ravel())
        offset += n_stages * dim
    return np.concatenate(parts).astype(np.intp) if parts else np.zeros(0, dtype=np.intp)


# OSQP's status_val -> Status (see https://osqp.org/docs/interfaces/status_values.html)
_OSQP_STATUS = {
    1: Status.OK,  # solved
    2: Status.INACCURATE,  # solved inaccurate
    3: Status.INFEASIBLE,  # primal infeasible
    4: Status.INFEASIBLE,  # primal infeasible inaccurate
    7: Status.INACCURATE,  # max iterations: the iterate is used, clipped
    8: Status.INACCURATE,  # time limit: as above
}


def osqp_status(status_val: int, u0: float) -> Status:
    """Map OSQP's ``info.status_val`` to a :class:`Status`.

    Solved is OK; solved-inaccurate, iteration and time limit are INACCURATE (the iterate's
    first move is used, clipped to the limits); primal infeasible is INFEASIBLE; anything else
    (dual infeasible, non-convex, unsolved) or a non-finite first move is FAILED.
    """
    if not math.isfinite(u0):
        return Status.FAILED
    return _OSQP_STATUS.get(int(status_val), Status.FAILED)


def osqp_settings(extra: dict[str, Any], warm_start: bool) -> dict[str, Any]:
    """OSQP settings from the ``eps_abs``, ``eps_rel``, ``max_iter``, ``polishing`` options.

    ``adaptive_rho_interval`` is fixed (OSQP's default ties it to the measured setup time,
    which makes iteration counts, and so results, differ between runs) and the termination
    test runs every 5 iterations.
    """
    for name in ("eps_abs", "eps_rel"):
        _positive(name, extra[name], "")
    max_iter = extra["max_iter"]
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1:
        raise ParameterError("max_iter", max_iter, "an integer >= 1")
    if not isinstance(extra["polishing"], bool | np.bool_):
        raise ParameterError("polishing", extra["polishing"], "True or False")
    return {
        "eps_abs": float(extra["eps_abs"]),
        "eps_rel": float(extra["eps_rel"]),
        "max_iter": int(max_iter),
        "polishing": bool(extra["polishing"]),
        "warm_starting": bool(warm_start),
        "adaptive_rho_interval": 25,
        "check_termination": 5,
        "verbose": False,
    }


#: Defaults of the OSQP-based controllers' own options.
OSQP_DEFAULTS: dict[str, Any] = {
    "eps_abs": 1e-6,
    "eps_rel": 1e-6,
    "max_iter": 4000,
    "polishing": True,
}
